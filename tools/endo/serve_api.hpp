/**
 * @file serve_api.hpp
 * @brief The JSON of `endo serve`'s API (docs/serve.md): the robot's geometry, requests checked
 *        field by field, and the shapes a pose makes (commanded constant curvature and the
 *        chosen model's prediction) with every disc frame and tendon path.
 */
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "endo/core/mapping.h"
#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/tip_predictor.hpp"
#include "endo/host/robot_description.hpp"

namespace endo::tool {

/// A request the API refuses: HTTP status (400 for bad input) and a message for the page.
class ApiError : public std::runtime_error {
 public:
  ApiError(int status, const std::string& what) : std::runtime_error(what), status_(status) {}
  /// The HTTP status to answer with.
  int status() const { return status_; }

 private:
  int status_;
};

/**
 * Parses a request body as a JSON object.
 * @throws ApiError 400 naming the byte where the JSON broke, or when it is not an object
 */
nlohmann::json parseBody(const std::string& body);

/**
 * Refuses fields a request does not know (a typo must not be ignored silently).
 * @throws ApiError 400 naming the first unknown field and the known ones
 */
void requireKnownFields(const nlohmann::json& request, std::initializer_list<const char*> known);

/// The robot's geometry for drawing: segments, discs, tendon holes, servos, gripper.
nlohmann::json robotJson(const host::RobotDescription& robot);

/// A checked POST /api/pose.
struct PoseRequest {
  Pose pose{};
  Mapping mapping = Mapping::kPaper;
  std::string model;           ///< "cc", "pcc" or "cosserat" for the prediction
  bool gravity = true;         ///< Cosserat: gravity on (the robot file's mounting)
  bool move = true;            ///< false: compute only (preview), the robot does not move
  bool teleop = false;         ///< sent by a teleoperation loop: feeds the server's dead-man
  double speed_deg_per_s = 0;  ///< > 0: the speed limit for this and later moves
};

/**
 * Checks a POST /api/pose body: theta1_deg and theta2_deg (one per segment, finite, theta1
 * in -360..360, theta2 in 0..max_bend_deg, as the firmware refuses them), mapping, model,
 * gravity, move, teleop, speed_deg_per_s.
 * @param default_model the server's --model
 * @throws ApiError 400 naming the field and the allowed range
 */
PoseRequest parsePoseRequest(const host::RobotDescription& robot, const nlohmann::json& request,
                             const std::string& default_model);

/// Drawing data of a spine: every disc frame, the backbone, every tendon's path, the tip.
nlohmann::json shapeJson(const host::RobotDescription& robot, const host::SpineFrames& frames);

/**
 * The shapes of poses for one robot: commanded (constant curvature) and predicted (a
 * TipPredictor per model, kept so that the Cosserat solve warm-starts from the last pose as
 * the robot moves). Thread safe.
 */
class ShapeService {
 public:
  /// For a robot (kept by reference: it outlives the service).
  explicit ShapeService(const host::RobotDescription& robot) : robot_(robot) {}

  /**
   * Everything a pose means: the configuration, the mapping's pulls, servo angles, ticks and
   * clamps, the commanded shape and the model's predicted shape.
   * @throws ApiError 422 when the mapping cannot drive the robot
   */
  nlohmann::json compute(const PoseRequest& request);

 private:
  const host::RobotDescription& robot_;
  std::mutex mutex_;
  std::map<std::string, std::unique_ptr<host::mechanics::TipPredictor>> predictors_;
};

}  // namespace endo::tool
