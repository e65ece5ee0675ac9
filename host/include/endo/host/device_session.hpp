/**
 * @file device_session.hpp
 * @brief One conversation with the robot (a board on /dev/ttyACM0 or the digital twin's pty)
 * shared by every command that drives it: `endo workspace --device`, `endo record` and
 * `endo path --device`.
 *
 * A DeviceSession opens the port, takes the boot output, talks in strict mode (sequence
 * numbers and checksums: a damaged line is resent, a corrupted reply is an error), checks that
 * the firmware drives as many segments as the robot file, saves the settings it changes
 * (mapping, speed, duration) and puts them back at the end. On top of the ProtocolClient
 * (protocol_client.hpp) it knows the moves the commands make:
 *
 * - moveAndRead(): a pose (or raw servo angles), wait for arrival (`status` until
 *   `state=holding move_ms=0`), then every tendon servo read back with `servo CH`;
 * - the decimal text the protocol carries (formatNumber, wirePose): the host predicts for
 *   the numbers on the wire, never for the unrounded plan.
 *
 * Failures: SerialError (3 disconnected, 4 silent or timeout, 5 cannot open) and DeviceError
 * (1: an `error:` reply, a bad reply, a move that stops, a firmware of another robot size).
 */
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "endo/core/mapping.h"
#include "endo/host/protocol_client.hpp"
#include "endo/host/robot_description.hpp"

namespace endo::host {

/// How to reach the device.
struct DeviceLinkOptions {
  std::string port;  ///< /dev/ttyACM0 or the twin's pty (or its --pty-link)
  int baud = 115200;
  int timeout_ms = 2000;    ///< longest wait for a reply line, and for any progress of a move
  int boot_quiet_ms = 300;  ///< the boot output is over after this much silence
  int boot_max_ms = 2500;   ///< at most this long waiting for the boot output
  /// Speed limit of the fastest servo of a move, deg/s; <= 0 uses the slowest tendon servo's
  /// no-load speed from the robot file (the fastest the firmware accepts).
  double speed_deg_per_s = 0;
};

/// A move made and read back.
struct DeviceMoveResult {
  int move_ms = 0;       ///< the duration the firmware announced (the longest, for servo moves)
  int clamped = 0;       ///< `clamped n` of a pose reply (servo moves: 0)
  int status_polls = 0;  ///< status queries until arrival
  /// Every tendon servo as read back after arrival, segment by segment, tendon by tendon.
  std::vector<ServoReading> servos;
};

/**
 * The pose in the protocol's decimals (deg, theta1 theta2 per segment, base first) and, in
 * `sent`, the pose those decimals mean, for predictions.
 * @param decimals digits after the point on the wire (the firmware keeps 0.01 deg)
 */
std::vector<double> wirePose(const RobotConfig& core, const Pose& planned, Pose& sent,
                             int decimals = 3);

/// Channels of the tendon servos, segment by segment, tendon by tendon.
std::vector<int> tendonChannels(const RobotConfig& core);

/// The device conversation (see the file comment).
class DeviceSession {
 public:
  /// Boot output lines as they are taken (e.g. printed as "device: ...").
  using BootLog = std::function<void(const std::string&)>;

  /**
   * Opens the port, takes the boot output, starts strict mode, checks the firmware against
   * the robot and reads the settings it will change; then sets mapping, speed (the option or
   * the servos' no-load speed) and duration 0.
   * @throws SerialError, DeviceError
   */
  DeviceSession(const RobotDescription& robot, const DeviceLinkOptions& link, Mapping mapping,
                const BootLog& boot_log = {});
  /// Restores the settings when restore() was not called (errors ignored: the first counts).
  ~DeviceSession();
  DeviceSession(const DeviceSession&) = delete;
  DeviceSession& operator=(const DeviceSession&) = delete;

  ProtocolClient& client() { return *client_; }
  /// The firmware's capability line.
  const std::string& firmware() const { return firmware_; }
  const std::string& port() const { return link_.port; }
  const DeviceLinkOptions& link() const { return link_; }
  /// The robot the session drives.
  const RobotDescription& robot() const { return robot_; }

  /// `duration MS`: minimum duration of later moves (0: as fast as the speed allows).
  void setDuration(int ms, const std::string& context = "set-up");

  /// `pose ...` (deg as on the wire), wait for arrival, read every tendon servo back.
  DeviceMoveResult movePose(const std::vector<double>& pose_deg, const std::string& context);
  /**
   * `servo CH A` for every (channel, deg) given, streamed within the in-flight budget so the
   * servos move together, then wait for arrival and read every tendon servo back.
   */
  DeviceMoveResult moveServos(const std::vector<std::pair<int, double>>& servo_deg,
                              const std::string& context);
  /// The `servo CH A` lines of moveServos() without waiting for arrival; the longest announced
  /// move time (ms).
  int sendServos(const std::vector<std::pair<int, double>>& servo_deg, const std::string& context);
  /// Waits for arrival and reads every tendon servo back; a servo not at its target is an error.
  DeviceMoveResult arriveAndRead(const std::string& context);
  /// `servo CH` of every tendon servo.
  std::vector<ServoReading> readTendonServos(const std::string& context);

  /// Puts the device's settings back (mapping, speed, duration, strict). Throws on failure.
  void restore();

 private:
  const RobotDescription& robot_;
  DeviceLinkOptions link_;
  std::unique_ptr<SerialPort> port_;
  std::unique_ptr<ProtocolClient> client_;
  std::string firmware_;
  std::string saved_mapping_, saved_speed_, saved_duration_;
  bool restored_ = false;
};

}  // namespace endo::host
