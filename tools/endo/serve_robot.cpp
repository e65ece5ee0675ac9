// The robot behind `endo serve` (serve_robot.hpp): simulated on the host, or the device.
#include "serve_robot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>

#include "common.hpp"
#include "endo/core/actuation.h"
#include "endo/core/angles.h"

namespace endo::tool {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0, Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(t - t0).count();
}

nlohmann::json poseJson(const host::RobotDescription& robot, const std::optional<Pose>& pose) {
  if (!pose) return nullptr;
  nlohmann::json t1 = nlohmann::json::array(), t2 = nlohmann::json::array();
  for (int i = 0; i < robot.segmentCount(); ++i) {
    t1.push_back(pose->theta1_rad[i] * kDegPerRad);
    t2.push_back(pose->theta2_rad[i] * kDegPerRad);
  }
  return {{"theta1_deg", t1}, {"theta2_deg", t2}};
}

/// One servo following the firmware's move profile s(u) = 3u^2 - 2u^3 (docs/protocol.md,
/// "Motion") from where it was to its target.
struct SimServo {
  double start_deg = 0, target_deg = 0;
  Clock::time_point t0{};
  double duration_ms = 0;
  double at(Clock::time_point t) const {
    if (duration_ms <= 0) return target_deg;
    const double u = std::clamp(msSince(t0, t) / duration_ms, 0.0, 1.0);
    return start_deg + (target_deg - start_deg) * u * u * (3 - 2 * u);
  }
  double remainingMs(Clock::time_point t) const {
    return std::max(0.0, duration_ms - msSince(t0, t));
  }
};

// The firmware's first move after power-up or relax starts from the rest pose at this speed,
// so nothing jumps (docs/protocol.md, "Motion").
constexpr double kFirstMoveSpeed_deg_per_s = 20;
// The firmware's default speed limit (src/endo/core/controller.h).
constexpr double kDefaultSpeed_deg_per_s = 60;

class SimulatedRobot final : public ServeRobot {
 public:
  explicit SimulatedRobot(const host::RobotDescription& robot) : robot_(robot) {
    mapping_ = parseMapping(robot.default_mapping);
    for (int i = 0; i < robot.segmentCount(); ++i)
      for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
        SimServo s;
        // At rest every tendon servo sits at its zero: the tendon just taut.
        s.start_deg = s.target_deg = robot.core.segments[i].tendons[k].servo.zero_deg;
        servos_[i][k] = s;
      }
    gripper_.start_deg = gripper_.target_deg = robot.core.gripper.open_deg;
  }

  MoveAnswer pose(const Pose& pose, Mapping mapping) override {
    TendonPulls pulls{};
    if (tendonPulls(mapping, robot_.core, pose, pulls) != MappingStatus::kOk)
      throw RobotCommandError("the mapping cannot drive this robot", false);
    ServoTargets targets{};
    pullsToServoTargets(robot_.core, pulls, targets);
    std::lock_guard<std::mutex> lock(mutex_);
    const Clock::time_point now = Clock::now();
    double travel_deg = 0;
    for (int i = 0; i < robot_.segmentCount(); ++i)
      for (int k = 0; k < robot_.core.segments[i].tendon_count; ++k)
        travel_deg =
            std::max(travel_deg, std::fabs(targets.servo[i][k].angle_deg - servos_[i][k].at(now)));
    // Duration: 1.5 x largest travel / speed (smoothstep's peak speed is 1.5 x its mean).
    const double speed = relaxed_ ? kFirstMoveSpeed_deg_per_s : speed_deg_per_s_;
    const double duration_ms = 1.5 * travel_deg / speed * 1000.0;
    for (int i = 0; i < robot_.segmentCount(); ++i)
      for (int k = 0; k < robot_.core.segments[i].tendon_count; ++k) {
        SimServo& s = servos_[i][k];
        s.start_deg = s.at(now);
        s.target_deg = targets.servo[i][k].angle_deg;
        s.t0 = now;
        s.duration_ms = duration_ms;
      }
    relaxed_ = false;
    pose_ = pose;
    mapping_ = mapping;
    clamped_ = targets.clamped_count;
    return {std::round(duration_ms), targets.clamped_count};
  }

  void stop() override {
    std::lock_guard<std::mutex> lock(mutex_);
    const Clock::time_point now = Clock::now();
    for (int i = 0; i < robot_.segmentCount(); ++i)
      for (int k = 0; k < robot_.core.segments[i].tendon_count; ++k) hold(servos_[i][k], now);
    hold(gripper_, now);
  }

  void relax() override {
    std::lock_guard<std::mutex> lock(mutex_);
    // Off: the ligaments pull the spine straight and each horn back to its zero.
    for (int i = 0; i < robot_.segmentCount(); ++i)
      for (int k = 0; k < robot_.core.segments[i].tendon_count; ++k) {
        SimServo& s = servos_[i][k];
        s.start_deg = s.target_deg = robot_.core.segments[i].tendons[k].servo.zero_deg;
        s.duration_ms = 0;
      }
    relaxed_ = true;
    pose_.reset();
  }

  MoveAnswer gripper(const std::string& argument) override {
    const GripperConfig& g = robot_.core.gripper;
    if (g.channel == kNoChannel) throw RobotCommandError("this robot has no gripper", false);
    double angle = 0;
    if (argument == "open") {
      angle = g.open_deg;
    } else if (argument == "close") {
      angle = g.closed_deg;
    } else {
      angle = std::strtod(argument.c_str(), nullptr);
      const double lo = std::min(g.open_deg, g.closed_deg), hi = std::max(g.open_deg, g.closed_deg);
      if (angle < lo || angle > hi)
        throw RobotCommandError("out of range: the gripper takes " + host::formatNumber(lo) + ".." +
                                    host::formatNumber(hi) + " deg",
                                false);
    }
    std::lock_guard<std::mutex> lock(mutex_);
    const Clock::time_point now = Clock::now();
    gripper_.start_deg = gripper_.at(now);
    gripper_.target_deg = angle;
    gripper_.t0 = now;
    gripper_.duration_ms = 1.5 * std::fabs(angle - gripper_.start_deg) / speed_deg_per_s_ * 1000;
    return {std::round(gripper_.duration_ms), 0};
  }

  void speed(double deg_per_s) override {
    std::lock_guard<std::mutex> lock(mutex_);
    speed_deg_per_s_ = deg_per_s;
  }

  void poll() override {}  // the state is computed when asked

  nlohmann::json state() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    const Clock::time_point now = Clock::now();
    nlohmann::json servos = nlohmann::json::array();
    double remaining_ms = 0;
    for (int i = 0; i < robot_.segmentCount(); ++i)
      for (int k = 0; k < robot_.core.segments[i].tendon_count; ++k) {
        const SimServo& s = servos_[i][k];
        remaining_ms = std::max(remaining_ms, s.remainingMs(now));
        servos.push_back({{"segment", i},
                          {"tendon", k},
                          {"channel", robot_.core.segments[i].tendons[k].servo.channel},
                          {"angle_deg", s.at(now)},
                          {"target_deg", s.target_deg}});
      }
    remaining_ms = std::max(remaining_ms, gripper_.remainingMs(now));
    nlohmann::json j = {{"mode", mode()},
                        {"connected", true},
                        {"state", relaxed_           ? "relaxed"
                                  : remaining_ms > 0 ? "moving"
                                                     : "holding"},
                        {"mapping", mappingName(mapping_)},
                        {"speed_deg_per_s", speed_deg_per_s_},
                        {"move_ms", std::round(remaining_ms)},
                        {"clamped", clamped_},
                        {"watchdog", "off"},
                        {"watchdog_tripped", false},
                        {"i2c_errors", 0},
                        {"pose", poseJson(robot_, pose_)},
                        {"servos", servos},
                        {"error", ""}};
    if (robot_.core.gripper.channel != kNoChannel)
      j["gripper"] = {{"angle_deg", gripper_.at(now)}, {"target_deg", gripper_.target_deg}};
    return j;
  }

  const char* mode() const override { return "simulated"; }

 private:
  static void hold(SimServo& s, Clock::time_point now) {
    s.start_deg = s.target_deg = s.at(now);
    s.duration_ms = 0;
  }

  const host::RobotDescription& robot_;
  mutable std::mutex mutex_;
  SimServo servos_[kMaxSegments][kMaxTendons];
  SimServo gripper_;
  bool relaxed_ = true;
  double speed_deg_per_s_ = kDefaultSpeed_deg_per_s;
  Mapping mapping_ = Mapping::kPaper;
  int clamped_ = 0;
  std::optional<Pose> pose_;
};

/// The device: every line through one ProtocolClient under one mutex (one writer); poll()
/// reads `status`, every tendon servo and the gripper back into the snapshot state() returns.
class DeviceRobot final : public ServeRobot {
 public:
  DeviceRobot(const host::RobotDescription& robot, const std::string& port, int timeout_ms)
      : robot_(robot), port_name_(port), port_(host::SerialPort::open(port)) {
    port_.waitForBoot(300, 2500);
    host::ClientOptions options;
    options.timeout_ms = timeout_ms;
    client_ = std::make_unique<host::ProtocolClient>(port_, options);
    const host::Capabilities& caps = client_->capabilities();
    if (caps.segments != robot.segmentCount())
      throw host::DeviceError(port + ": the firmware drives " + std::to_string(caps.segments) +
                              " segments, the robot file has " +
                              std::to_string(robot.segmentCount()));
    firmware_ = caps.line;
    DeviceRobot::poll();  // the first state before the server answers anyone
  }

  MoveAnswer pose(const Pose& pose, Mapping mapping) override {
    std::vector<double> theta_deg;
    for (int i = 0; i < robot_.segmentCount(); ++i) {
      theta_deg.push_back(pose.theta1_rad[i] * kDegPerRad);
      theta_deg.push_back(pose.theta2_rad[i] * kDegPerRad);
    }
    return guarded([&] {
      if (mapping != device_mapping_) {
        client_->call(std::string("mapping ") + mappingName(mapping), "mapping");
        device_mapping_ = mapping;
      }
      const host::MoveReply move = client_->pose(theta_deg, "pose");
      std::lock_guard<std::mutex> lock(state_mutex_);
      pose_ = pose;
      return MoveAnswer{static_cast<double>(move.move_ms), move.clamped};
    });
  }

  void stop() override {
    guarded([&] { return client_->call("stop", "stop"); });
  }

  void relax() override {
    guarded([&] {
      std::lock_guard<std::mutex> lock(state_mutex_);
      pose_.reset();
      return client_->call("relax", "relax");
    });
  }

  MoveAnswer gripper(const std::string& argument) override {
    return guarded([&] {
      const std::string data = client_->call("gripper " + argument, "gripper");
      return MoveAnswer{std::strtod(replyField(data, "move").c_str(), nullptr), 0};
    });
  }

  void speed(double deg_per_s) override {
    guarded([&] { return client_->call("speed " + host::formatNumber(deg_per_s), "speed"); });
  }

  void poll() override {
    guarded([&] {
      const host::DeviceStatus status = client_->status("status");
      nlohmann::json servos = nlohmann::json::array();
      for (int i = 0; i < robot_.segmentCount(); ++i)
        for (int k = 0; k < robot_.core.segments[i].tendon_count; ++k) {
          const int channel = robot_.core.segments[i].tendons[k].servo.channel;
          const host::ServoReading r = client_->servo(channel, "servo read-back");
          servos.push_back({{"segment", i},
                            {"tendon", k},
                            {"channel", channel},
                            {"angle_deg", r.angle_deg},
                            {"target_deg", r.target_deg},
                            {"ticks", r.ticks}});
        }
      nlohmann::json gripper = nullptr;
      if (robot_.core.gripper.channel != kNoChannel) {
        const std::string data = client_->call("gripper", "gripper read-back");
        gripper = {{"angle_deg", std::strtod(replyField(data, "angle").c_str(), nullptr)},
                   {"target_deg", std::strtod(replyField(data, "target").c_str(), nullptr)}};
      }
      const std::string mapping = status.fields.count("mapping") ? status.fields.at("mapping") : "";
      device_mapping_ = mapping == "cc" ? Mapping::kConstantCurvature : Mapping::kPaper;
      std::lock_guard<std::mutex> lock(state_mutex_);
      auto field = [&](const char* key) {
        auto it = status.fields.find(key);
        return it == status.fields.end() ? std::string() : it->second;
      };
      snapshot_ = {
          {"mode", mode()},
          {"connected", true},
          {"port", port_name_},
          {"firmware", firmware_},
          {"state", status.state},
          {"mapping", mapping},
          {"speed_deg_per_s", std::strtod(field("speed").c_str(), nullptr)},
          {"move_ms", status.move_ms},
          {"clamped", std::atoi(field("clamped").c_str())},
          {"watchdog", field("watchdog")},
          {"watchdog_tripped", status.watchdog_tripped},
          {"i2c_errors", std::atol(field("i2c_errors").c_str())},
          {"pose", status.state == "relaxed" ? nlohmann::json(nullptr) : poseJson(robot_, pose_)},
          {"servos", servos},
          {"error", ""}};
      if (!gripper.is_null()) snapshot_["gripper"] = gripper;
      return 0;
    });
  }

  nlohmann::json state() const override {
    std::lock_guard<std::mutex> lock(state_mutex_);
    return snapshot_;
  }

  const char* mode() const override { return "device"; }

 private:
  static std::string replyField(const std::string& data, const char* key) {
    // "move 840 ms" has no key=value: take the number after the word.
    if (std::string(key) == "move") {
      const size_t at = data.find("move ");
      return at == std::string::npos ? "0" : data.substr(at + 5);
    }
    return host::replyField(data, key);
  }

  /// Runs one exchange under the link's mutex; a failure becomes a RobotCommandError and a
  /// lost link marks the state disconnected (every later command then fails the same way).
  template <typename F>
  auto guarded(F&& f) -> decltype(f()) {
    std::lock_guard<std::mutex> io(io_mutex_);
    if (!lost_.empty()) throw RobotCommandError(lost_, true);
    try {
      return f();
    } catch (const host::SerialError& e) {
      lost_ = e.what();
      std::lock_guard<std::mutex> lock(state_mutex_);
      snapshot_["connected"] = false;
      snapshot_["error"] = lost_;
      throw RobotCommandError(lost_, true);
    } catch (const host::DeviceError& e) {
      throw RobotCommandError(e.what(), false);
    }
  }

  const host::RobotDescription& robot_;
  std::string port_name_;
  std::string firmware_;
  host::SerialPort port_;
  std::unique_ptr<host::ProtocolClient> client_;
  std::mutex io_mutex_;  // one writer on the link
  mutable std::mutex state_mutex_;
  nlohmann::json snapshot_ = nlohmann::json::object();
  std::optional<Pose> pose_;
  Mapping device_mapping_ = Mapping::kPaper;
  std::string lost_;  // why the link is gone ("" while connected)
};

}  // namespace

std::unique_ptr<ServeRobot> makeSimulatedRobot(const host::RobotDescription& robot) {
  return std::make_unique<SimulatedRobot>(robot);
}

std::unique_ptr<ServeRobot> makeDeviceRobot(const host::RobotDescription& robot,
                                            const std::string& port, int timeout_ms) {
  return std::make_unique<DeviceRobot>(robot, port, timeout_ms);
}

}  // namespace endo::tool
