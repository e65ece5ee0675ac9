/**
 * @file serve_robot.hpp
 * @brief The robot behind `endo serve`: a simulated one (the firmware's motion profile, on the
 *        host) or the device over its ProtocolClient. One writer at a time, any number of
 *        readers of the latest state.
 */
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "endo/core/mapping.h"
#include "endo/host/protocol_client.hpp"
#include "endo/host/robot_description.hpp"

namespace endo::tool {

/// A command the robot refused or could not carry out (HTTP 409, or 503 when disconnected).
class RobotCommandError : public std::runtime_error {
 public:
  RobotCommandError(const std::string& what, bool disconnected)
      : std::runtime_error(what), disconnected_(disconnected) {}
  /// True when the device is gone (the server answers 503).
  bool disconnected() const { return disconnected_; }

 private:
  bool disconnected_;
};

/// What a move command answered: its duration and how many servos a limit clamped.
struct MoveAnswer {
  double move_ms = 0;
  int clamped = 0;
};

/**
 * The robot the page drives. Every method is safe to call from any thread: commands are
 * serialised (the device has one writer), state() returns a copy of the latest snapshot.
 */
class ServeRobot {
 public:
  virtual ~ServeRobot() = default;
  /// Sends a pose (degrees, base segment first) through a mapping.
  virtual MoveAnswer pose(const Pose& pose, Mapping mapping) = 0;
  /// Stops every servo where it is and holds.
  virtual void stop() = 0;
  /// Switches every output off.
  virtual void relax() = 0;
  /// Gripper: "open", "close" or an angle in degrees (as text, the firmware's argument).
  virtual MoveAnswer gripper(const std::string& argument) = 0;
  /// Speed limit of the fastest servo of later moves, deg/s.
  virtual void speed(double deg_per_s) = 0;
  /// Refreshes the state (the device: `status` and every servo's read-back).
  virtual void poll() = 0;
  /// The latest state as JSON (see docs/serve.md, GET /api/state).
  virtual nlohmann::json state() const = 0;
  /// "simulated" or "device".
  virtual const char* mode() const = 0;
};

/// A simulated robot: servos move with the firmware's smoothstep profile at the speed limit.
std::unique_ptr<ServeRobot> makeSimulatedRobot(const host::RobotDescription& robot);

/**
 * The device on a serial port (a real board or the twin's pty): opened, its boot output taken,
 * then driven through a ProtocolClient.
 * @throws host::SerialError when the port cannot be opened
 */
std::unique_ptr<ServeRobot> makeDeviceRobot(const host::RobotDescription& robot,
                                            const std::string& port, int timeout_ms);

}  // namespace endo::tool
