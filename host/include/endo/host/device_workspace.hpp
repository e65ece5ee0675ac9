/**
 * @file device_workspace.hpp
 * @brief The paper's workspace exploration run through the robot itself (a real board on
 * /dev/ttyACM0 or the digital twin's pty), over the firmware's line protocol.
 *
 * For each motion of explorationPose() whose commanded spine stays above the base (the same
 * skip rule as the offline exploration), the runner sends `pose ...` with a sequence number and
 * a checksum (docs/protocol.md), waits for `ok move <ms> ms`, polls `status` until the robot
 * reports `state=holding move_ms=0`, then reads every tendon servo back with `servo CH`. The
 * predicted tip is the constant-curvature FK of the pose that was actually sent (the decimal
 * text on the wire, parsed back), so prediction and robot see the same numbers.
 *
 * The conversation is a strict DeviceSession (device_session.hpp): every reply must carry
 * the line's sequence number and a valid checksum, a line the firmware found damaged is sent
 * again, a corrupted reply is an error, never a silently skipped motion. Serial failures come
 * out as SerialError (kDisconnected, kSilent, kTimeout, kIo), protocol failures as DeviceError.
 */
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "endo/host/device_session.hpp"
#include "endo/host/protocol_client.hpp"
#include "endo/host/workspace.hpp"

namespace endo::host {

/// How to run the exploration on a device: the link, and how many motions.
struct DeviceWorkspaceOptions : DeviceLinkOptions {
  long limit = -1;  ///< run only the first N motions of the sequence (-1: all)
};

/// What the firmware reports for one servo (`servo CH`).
using DeviceServoState = ServoReading;

/// One motion as run on the device.
struct DeviceMotion {
  WorkspaceSample sample;    ///< prediction (CC FK of the pose sent) and the host's mapping
  std::string pose_command;  ///< the pose command as sent, without sequence and checksum
  int move_ms = 0;           ///< duration the firmware announced
  int clamped_reported = 0;  ///< `clamped n` of the firmware's reply
  int status_polls = 0;      ///< status queries until arrival
  /// Reported state of every tendon servo, segment by segment, tendon by tendon.
  std::vector<DeviceServoState> servos;
};

/// Counts and timing of a device run.
struct DeviceRunStats {
  long composed = 0;  ///< motions of the sequence considered (limit applied)
  int sent = 0;       ///< poses commanded
  int skipped_below_base = 0;
  long lines = 0;        ///< command lines exchanged
  double seconds = 0;    ///< wall time of the motions (after boot and set-up)
  std::string firmware;  ///< the `version` answer
};

/// Progress callback: (motions done, motions in total, poses sent so far).
using DeviceProgress = std::function<void(long, long, int)>;

/**
 * Runs the exploration on the device and returns the motions commanded, in order. Only the
 * constant-curvature prediction is supported (options.model must be kConstantCurvature). The
 * device's settings it changes (strict, mapping, speed, duration) are restored at the end.
 * @throws SerialError for port failures (open, disconnection, silence, timeouts)
 * @throws DeviceError for `error:` replies, bad checksums or sequence numbers, moves that stop
 *         progressing, or a firmware whose robot size differs from the robot file's
 */
std::vector<DeviceMotion> runDeviceWorkspace(const RobotDescription& robot,
                                             const ExplorationOptions& options,
                                             const DeviceWorkspaceOptions& device,
                                             DeviceRunStats* stats,
                                             const DeviceProgress& progress = {});

/**
 * Writes the device log: per motion the index, the commanded pose (deg), the announced move
 * time, the firmware's clamped count, the predicted tip (mm), and for every tendon servo the
 * reported angle, target (deg) and ticks, with the ticks the host's mapping computes.
 */
void writeDeviceLogCsv(const RobotConfig& robot, const std::vector<DeviceMotion>& motions,
                       const std::string& path);

}  // namespace endo::host
