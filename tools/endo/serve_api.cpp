// The JSON of `endo serve` (serve_api.hpp).
#include "serve_api.hpp"

#include <cmath>

#include "common.hpp"
#include "endo/core/actuation.h"
#include "endo/core/angles.h"

namespace endo::tool {

namespace {

namespace mechanics = host::mechanics;

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json frameJson(const host::Frame& f) {
  const Eigen::Matrix3d r = f.linear();
  return {
      {"position_mm", vec(f.translation())},
      {"rotation",
       {{r(0, 0), r(0, 1), r(0, 2)}, {r(1, 0), r(1, 1), r(1, 2)}, {r(2, 0), r(2, 1), r(2, 2)}}}};
}

const char* limitName(uint8_t limit) {
  return limit == kWithinLimits ? "ok" : limit == kClampedLow ? "clamped_low" : "clamped_high";
}

// The firmware's tolerance on a bend limit: one binary-angle unit (1/65536 turn).
constexpr double kBendTolerance_deg = 360.0 / 65536.0;

double finiteNumber(const nlohmann::json& value, const std::string& what) {
  if (!value.is_number()) throw ApiError(400, what + " must be a number");
  const double v = value.get<double>();
  if (!std::isfinite(v)) throw ApiError(400, what + " must be finite");
  return v;
}

bool boolean(const nlohmann::json& request, const char* key, bool fallback) {
  if (!request.contains(key)) return fallback;
  if (!request[key].is_boolean()) throw ApiError(400, std::string(key) + " must be true or false");
  return request[key].get<bool>();
}

std::vector<double> angleList(const host::RobotDescription& robot, const nlohmann::json& request,
                              const char* key) {
  if (!request.contains(key)) throw ApiError(400, std::string("missing ") + key);
  const nlohmann::json& list = request[key];
  const size_t n = static_cast<size_t>(robot.segmentCount());
  if (!list.is_array() || list.size() != n)
    throw ApiError(400, std::string(key) + " must be a list of " + std::to_string(n) +
                            " numbers (one per segment, base first)");
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i)
    out.push_back(finiteNumber(list[i], std::string(key) + "[" + std::to_string(i) + "]"));
  return out;
}

// Tendon hole k of a segment in a disc frame at height z_mm of the disc's own frame.
Eigen::Vector3d holeAt(const TendonConfig& t, const host::Frame& disc, double z_mm) {
  return disc * Eigen::Vector3d(t.offset_mm * std::cos(t.angle_rad),
                                t.offset_mm * std::sin(t.angle_rad), z_mm);
}

}  // namespace

nlohmann::json parseBody(const std::string& body) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(body);
  } catch (const nlohmann::json::exception& e) {  // syntax, or a number out of range
    throw ApiError(400, std::string("bad JSON: ") + e.what());
  }
  if (!j.is_object()) throw ApiError(400, "the request body must be a JSON object");
  return j;
}

void requireKnownFields(const nlohmann::json& request, std::initializer_list<const char*> known) {
  for (auto it = request.begin(); it != request.end(); ++it) {
    bool ok = false;
    std::string names;
    for (const char* k : known) {
      ok |= it.key() == k;
      names += (names.empty() ? "" : ", ") + std::string(k);
    }
    if (!ok) throw ApiError(400, "unknown field \"" + it.key() + "\" (known: " + names + ")");
  }
}

nlohmann::json robotJson(const host::RobotDescription& robot) {
  nlohmann::json j;
  j["name"] = robot.name;
  j["default_mapping"] = robot.default_mapping;
  j["spine_length_mm"] = robot.spineLength_mm();
  double base_z = 0;
  for (int i = 0; i < robot.segmentCount(); ++i) {
    const SegmentConfig& s = robot.core.segments[i];
    const double diameter =
        i < static_cast<int>(robot.physics.size()) ? robot.physics[i].disc_diameter_mm : 0;
    nlohmann::json seg = {{"segment", i},
                          {"disc_count", s.disc_count},
                          {"gap_mm", s.gap_mm},
                          {"disc_height_mm", s.disc_height_mm},
                          {"length_mm", segmentLength_mm(s)},
                          {"base_z_mm", base_z},
                          {"disc_diameter_mm", diameter},
                          {"max_bend_deg", s.max_bend_rad * kDegPerRad}};
    base_z += segmentLength_mm(s);
    for (int k = 0; k < s.tendon_count; ++k) {
      const TendonConfig& t = s.tendons[k];
      seg["tendons"].push_back({{"tendon", k},
                                {"angle_deg", t.angle_rad * kDegPerRad},
                                {"offset_mm", t.offset_mm},
                                {"channel", t.servo.channel},
                                {"zero_deg", t.servo.zero_deg},
                                {"min_angle_deg", t.servo.min_angle_deg},
                                {"max_angle_deg", t.servo.max_angle_deg}});
    }
    j["segments"].push_back(seg);
  }
  const GripperConfig& g = robot.core.gripper;
  if (g.channel != kNoChannel) {
    j["gripper"] = {{"channel", g.channel}, {"open_deg", g.open_deg}, {"closed_deg", g.closed_deg}};
  } else {
    j["gripper"] = nullptr;
  }
  return j;
}

PoseRequest parsePoseRequest(const host::RobotDescription& robot, const nlohmann::json& request,
                             const std::string& default_model) {
  requireKnownFields(request, {"theta1_deg", "theta2_deg", "mapping", "model", "gravity", "move",
                               "teleop", "speed_deg_per_s"});
  PoseRequest r;
  const std::vector<double> t1 = angleList(robot, request, "theta1_deg");
  const std::vector<double> t2 = angleList(robot, request, "theta2_deg");
  for (int i = 0; i < robot.segmentCount(); ++i) {
    // The firmware's own ranges (docs/protocol.md, `pose`): refused, nothing moves.
    if (t1[i] < -360 || t1[i] > 360)
      throw ApiError(400, "theta1_deg[" + std::to_string(i) + "] = " + host::formatNumber(t1[i]) +
                              " is outside -360..360");
    const double max_deg = robot.core.segments[i].max_bend_rad * kDegPerRad;
    if (t2[i] < 0 || t2[i] > max_deg + kBendTolerance_deg)
      throw ApiError(400, "theta2_deg[" + std::to_string(i) + "] = " + host::formatNumber(t2[i]) +
                              " is outside 0.." + host::formatNumber(max_deg) +
                              " (the segment's max_bend_deg)");
  }
  r.pose = poseFromAngles(robot, t1, t2, false);
  std::string mapping = robot.default_mapping;
  if (request.contains("mapping")) {
    if (!request["mapping"].is_string()) throw ApiError(400, "mapping must be \"paper\" or \"cc\"");
    mapping = request["mapping"].get<std::string>();
  }
  if (mapping != "paper" && mapping != "cc")
    throw ApiError(400, "mapping must be \"paper\" or \"cc\", not \"" + mapping + "\"");
  r.mapping = parseMapping(mapping);
  r.model = default_model;
  if (request.contains("model")) {
    if (!request["model"].is_string()) throw ApiError(400, "model must be a string");
    r.model = request["model"].get<std::string>();
  }
  if (r.model != "cc" && r.model != "pcc" && r.model != "cosserat")
    throw ApiError(400, "model must be \"cc\", \"pcc\" or \"cosserat\", not \"" + r.model + "\"");
  r.gravity = boolean(request, "gravity", true);
  r.move = boolean(request, "move", true);
  r.teleop = boolean(request, "teleop", false);
  if (request.contains("speed_deg_per_s")) {
    r.speed_deg_per_s = finiteNumber(request["speed_deg_per_s"], "speed_deg_per_s");
    if (r.speed_deg_per_s < 0.1 || r.speed_deg_per_s > 1000)
      throw ApiError(400, "speed_deg_per_s must be in 0.1..1000");
  }
  return r;
}

nlohmann::json shapeJson(const host::RobotDescription& robot, const host::SpineFrames& frames) {
  nlohmann::json j;
  nlohmann::json discs = nlohmann::json::array();
  nlohmann::json backbone = nlohmann::json::array({vec(Eigen::Vector3d::Zero())});
  for (size_t d = 0; d < frames.discs.size(); ++d) {
    nlohmann::json disc = frameJson(frames.discs[d]);
    disc["disc"] = d;
    disc["segment"] = frames.segment_of_disc[d];
    discs.push_back(disc);
    // Each disc is rigid: its bottom face lies disc_height below its top face, on its axis.
    const double h = robot.core.segments[frames.segment_of_disc[d]].disc_height_mm;
    backbone.push_back(vec(frames.discs[d] * Eigen::Vector3d(0, 0, -h)));
    backbone.push_back(vec(frames.discs[d].translation()));
  }
  j["discs"] = discs;
  j["backbone_mm"] = backbone;
  // A tendon runs from its hole in the base plate through the same hole of every disc up to
  // the last disc of its segment (it is tied there), straight across each gap.
  nlohmann::json tendons = nlohmann::json::array();
  for (int i = 0; i < robot.segmentCount(); ++i)
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
      const TendonConfig& t = robot.core.segments[i].tendons[k];
      nlohmann::json path = nlohmann::json::array({vec(holeAt(t, host::Frame::Identity(), 0))});
      for (size_t d = 0; d < frames.discs.size() && frames.segment_of_disc[d] <= i; ++d) {
        const double h = robot.core.segments[frames.segment_of_disc[d]].disc_height_mm;
        path.push_back(vec(holeAt(t, frames.discs[d], -h)));
        path.push_back(vec(holeAt(t, frames.discs[d], 0)));
      }
      tendons.push_back({{"segment", i}, {"tendon", k}, {"path_mm", path}});
    }
  j["tendons"] = tendons;
  j["tip"] = frameJson(frames.tip);
  return j;
}

nlohmann::json ShapeService::compute(const PoseRequest& request) {
  TendonPulls pulls{};
  if (tendonPulls(request.mapping, robot_.core, request.pose, pulls) != MappingStatus::kOk)
    throw ApiError(422, std::string("the ") + mappingName(request.mapping) +
                            " mapping cannot drive this robot");
  ServoTargets servos{};
  pullsToServoTargets(robot_.core, pulls, servos);
  nlohmann::json j;
  nlohmann::json t1 = nlohmann::json::array(), t2 = nlohmann::json::array();
  for (int i = 0; i < robot_.segmentCount(); ++i) {
    t1.push_back(request.pose.theta1_rad[i] * kDegPerRad);
    t2.push_back(request.pose.theta2_rad[i] * kDegPerRad);
  }
  j["pose"] = {{"theta1_deg", t1}, {"theta2_deg", t2}};
  j["mapping"] = mappingName(request.mapping);
  j["clamped"] = servos.clamped_count;
  for (int i = 0; i < robot_.segmentCount(); ++i) {
    nlohmann::json seg = {{"segment", i}};
    for (int k = 0; k < robot_.core.segments[i].tendon_count; ++k) {
      const ServoTarget& t = servos.servo[i][k];
      seg["tendons"].push_back({{"tendon", k},
                                {"channel", robot_.core.segments[i].tendons[k].servo.channel},
                                {"pull_mm", pulls.pull_mm[i][k]},
                                {"servo_deg", t.angle_deg},
                                {"ticks", t.ticks},
                                {"limit", limitName(t.limit)}});
    }
    j["segments"].push_back(seg);
  }
  // Commanded: the configuration itself, one arc per segment (kinematics.hpp).
  const host::SpineFrames commanded = host::forwardKinematics(robot_.core, request.pose);
  j["commanded"] = shapeJson(robot_, commanded);
  nlohmann::json smooth = nlohmann::json::array();
  for (const Eigen::Vector3d& p : host::backbonePolyline(robot_.core, request.pose, 24))
    smooth.push_back(vec(p));
  j["commanded"]["arc_mm"] = smooth;
  // Predicted: what the chosen model says the servos' pulls make (clamps included), through
  // the library's one entry point for it.
  const std::string key = request.model + (request.gravity ? "" : "/no-gravity");
  mechanics::TipPrediction prediction;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& predictor = predictors_[key];
    if (!predictor) {
      mechanics::TipPredictorOptions options;
      options.record_shape = true;
      if (!request.gravity) options.cosserat.gravity_mps2.setZero();
      predictor = std::make_unique<mechanics::TipPredictor>(robot_, parseShapeModel(request.model),
                                                            options);
    }
    prediction = predictor->predictFromPose(request.pose, request.mapping);
  }
  nlohmann::json predicted = {{"model", request.model},
                              {"gravity", request.model == "cosserat" && request.gravity},
                              {"ok", prediction.ok()},
                              {"message", prediction.message}};
  if (prediction.ok()) {
    predicted.update(shapeJson(robot_, prediction.shape));
    const Eigen::Vector3d d = prediction.tip.translation() - commanded.tip.translation();
    predicted["tip_offset_mm"] = d.norm();
  }
  j["predicted"] = predicted;
  return j;
}

}  // namespace endo::tool
