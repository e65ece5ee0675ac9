// endo path: IK along a Cartesian path (line, circle or waypoints) sampled at a rate, warm
// started point to point; a CSV of commands and predicted tips with the tracking error, and
// the four-view figure of commanded against predicted paths (docs/ik.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "commands.hpp"
#include "common.hpp"
#include "endo/core/actuation.h"
#include "endo/core/angles.h"
#include "endo/host/device_stream.hpp"
#include "endo/host/plot.hpp"
#include "exit_codes.hpp"
#include "ik_report.hpp"

namespace endo::tool {

namespace {
constexpr double kDeg = 180.0 / kPi;

struct PathArgs {
  IkArgs ik;
  std::vector<double> line, circle, normal;
  std::string waypoints;
  double speed_mm_s = 0, duration_s = 0, rate_hz = 50;
  std::string out = "out/path";
  host::DeviceLinkOptions device;  ///< device.port set: stream the path to the robot
  double late_ms = -1;
};

struct Waypoint {
  Eigen::Vector3d position_mm;
  std::optional<Eigen::Vector3d> direction;
  double time_s = -1;  // < 0: not given
};

// Waypoints CSV: x,y,z[,dx,dy,dz][,t] per line (mm, unit-free direction, s); '#' comments and
// a header line of names are skipped. Errors name file:line:col.
std::vector<Waypoint> readWaypoints(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<Waypoint> out;
  std::string line;
  int number = 0;
  size_t columns = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    if (out.empty() && columns == 0 && std::isalpha(static_cast<unsigned char>(line[0]))) continue;
    std::vector<double> values;
    size_t start = 0;
    while (start <= line.size()) {
      const size_t comma = line.find(',', start);
      const std::string field =
          line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      char* end = nullptr;
      const double v = std::strtod(field.c_str(), &end);
      const bool blank = field.find_first_not_of(" \t\r") == std::string::npos;
      if (blank || end == field.c_str() ||
          std::string(end).find_first_not_of(" \t\r") != std::string::npos || !std::isfinite(v)) {
        throw UsageError(path + ":" + std::to_string(number) + ":" + std::to_string(start + 1) +
                         ": not a number: \"" + field + "\"");
      }
      values.push_back(v);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (values.size() != 3 && values.size() != 4 && values.size() != 6 && values.size() != 7) {
      throw UsageError(path + ":" + std::to_string(number) +
                       ":1: expected x,y,z[,dx,dy,dz][,t] (3, 4, 6 or 7 values), got " +
                       std::to_string(values.size()));
    }
    if (columns != 0 && values.size() != columns) {
      throw UsageError(path + ":" + std::to_string(number) +
                       ":1: " + std::to_string(values.size()) +
                       " values where the first waypoint has " + std::to_string(columns));
    }
    columns = values.size();
    Waypoint w;
    w.position_mm = {values[0], values[1], values[2]};
    if (values.size() >= 6) w.direction = Eigen::Vector3d(values[3], values[4], values[5]);
    if (values.size() == 4 || values.size() == 7) w.time_s = values.back();
    if (w.time_s >= 0 && !out.empty() && w.time_s <= out.back().time_s) {
      throw UsageError(path + ":" + std::to_string(number) + ":1: times must increase");
    }
    out.push_back(w);
  }
  if (out.size() < 2) throw UsageError(path + ": a path needs at least 2 waypoints");
  return out;
}

// The path as a polyline of waypoints (a circle becomes 720 chords, far below a servo tick).
std::vector<Waypoint> pathWaypoints(const PathArgs& args) {
  const int given = (args.line.empty() ? 0 : 1) + (args.circle.empty() ? 0 : 1) +
                    (args.waypoints.empty() ? 0 : 1);
  if (given != 1) throw UsageError("give exactly one of --line, --circle and --waypoints");
  if (!args.line.empty()) {
    return {{Eigen::Vector3d(args.line[0], args.line[1], args.line[2]), std::nullopt, -1},
            {Eigen::Vector3d(args.line[3], args.line[4], args.line[5]), std::nullopt, -1}};
  }
  if (!args.circle.empty()) {
    const Eigen::Vector3d c(args.circle[0], args.circle[1], args.circle[2]);
    const double r = args.circle[3];
    if (!(r > 0)) throw UsageError("--circle: the radius must be positive");
    Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
    if (!args.normal.empty()) n = Eigen::Vector3d(args.normal[0], args.normal[1], args.normal[2]);
    if (!(n.norm() > 1e-9)) throw UsageError("--normal must not be zero");
    n.normalize();
    const Eigen::Vector3d u =
        (std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
            .cross(n)
            .normalized()
            .cross(n) *
        -1.0;
    const Eigen::Vector3d v = n.cross(u);
    std::vector<Waypoint> w;
    for (int k = 0; k <= 720; ++k) {
      const double a = 2 * kPi * k / 720;
      w.push_back({c + r * (std::cos(a) * u + std::sin(a) * v), std::nullopt, -1});
    }
    return w;
  }
  return readWaypoints(args.waypoints);
}

// Samples at the rate: by the waypoints' times when given, else at constant speed.
std::vector<Waypoint> samplePath(const std::vector<Waypoint>& w, const PathArgs& args) {
  if (!(args.rate_hz > 0)) throw UsageError("--rate must be positive");
  const bool timed = w.front().time_s >= 0;
  std::vector<double> s(w.size(), 0.0);  // arc length or time at each waypoint
  for (size_t k = 1; k < w.size(); ++k) {
    s[k] = timed ? w[k].time_s - w.front().time_s
                 : s[k - 1] + (w[k].position_mm - w[k - 1].position_mm).norm();
  }
  double duration = 0;
  if (timed) {
    if (args.speed_mm_s > 0 || args.duration_s > 0)
      throw UsageError("the waypoints carry times: no --speed or --duration");
    duration = s.back();
  } else if (args.duration_s > 0) {
    if (args.speed_mm_s > 0) throw UsageError("give --speed or --duration, not both");
    duration = args.duration_s;
  } else if (args.speed_mm_s > 0) {
    duration = s.back() / args.speed_mm_s;
  } else {
    throw UsageError("give --speed (mm/s) or --duration (s)");
  }
  const long points = std::max(2L, static_cast<long>(std::ceil(duration * args.rate_hz)) + 1);
  std::vector<Waypoint> out;
  size_t seg = 0;
  for (long i = 0; i < points; ++i) {
    const double t = std::min(duration, static_cast<double>(i) / args.rate_hz);
    const double at = timed ? t : (duration > 0 ? s.back() * t / duration : 0.0);
    while (seg + 2 < w.size() && s[seg + 1] < at) ++seg;
    const double span = s[seg + 1] - s[seg];
    const double f = span > 0 ? std::clamp((at - s[seg]) / span, 0.0, 1.0) : 0.0;
    Waypoint p;
    p.position_mm = (1 - f) * w[seg].position_mm + f * w[seg + 1].position_mm;
    if (w[seg].direction && w[seg + 1].direction) {
      p.direction =
          ((1 - f) * w[seg].direction->normalized() + f * w[seg + 1].direction->normalized())
              .normalized();
    }
    p.time_s = t;
    out.push_back(p);
  }
  return out;
}

/// --device: streams the solved poses at the rate, reads back, writes DIR/device.csv and
/// reports lateness, refusals and read-back against the host's prediction of the pose sent.
int streamToDevice(const PathArgs& args, const host::RobotDescription& robot,
                   const std::vector<Pose>& poses) {
  const RobotConfig& core = robot.core;
  host::ExplorationOptions predict;
  predict.mapping = parseMapping(args.ik.mapping.empty() ? robot.default_mapping : args.ik.mapping);
  // What goes on the wire (two decimals: the firmware keeps 0.01 deg) and what it means.
  std::vector<std::vector<double>> wire;
  std::vector<ServoTargets> expected;
  for (const Pose& p : poses) {
    Pose sent;
    wire.push_back(host::wirePose(core, p, sent, 2));
    expected.push_back(host::evaluatePose(robot, sent, predict).servos);
  }
  // Channel -> (segment, tendon) for the read-back comparison.
  std::vector<std::pair<int, int>> where(16, {-1, -1});
  for (int s = 0; s < core.segment_count; ++s)
    for (int k = 0; k < core.segments[s].tendon_count; ++k)
      where.at(core.segments[s].tendons[k].servo.channel) = {s, k};
  auto tick_deg = [&](int s, int k) {
    const ServoConfig& servo = core.segments[s].tendons[k].servo;
    return std::abs(ticksToServoAngle_deg(servo, core.pca9685, 2001) -
                    ticksToServoAngle_deg(servo, core.pca9685, 2000));
  };

  host::StreamOptions options;
  options.rate_hz = args.rate_hz;
  options.late_ms = args.late_ms;
  host::StreamReport report;
  std::string firmware;
  try {
    host::DeviceSession session(robot, args.device, predict.mapping, [](const std::string& line) {
      std::fprintf(stderr, "device: %s\n", line.c_str());
    });
    firmware = session.firmware();
    report =
        host::streamPoses(session, wire, options, [](long done, long all, long late, long dropped) {
          if (done % 25 == 0 || done == all)
            std::fprintf(stderr, "\r  device: %ld / %ld poses, %ld late, %ld dropped", done, all,
                         late, dropped);
          if (done == all) std::fprintf(stderr, "\n");
        });
    session.restore();
  } catch (const host::SerialError& e) {
    std::fprintf(stderr, "\nendo: path --device: %s\n", e.what());
    return exitCodeFor(e);
  } catch (const host::DeviceError& e) {
    std::fprintf(stderr, "\nendo: path --device: %s\n", e.what());
    return kExitFailed;
  }

  const std::string csv_path = args.out + "/device.csv";
  std::ofstream csv(csv_path);
  if (!csv) throw std::runtime_error(csv_path + ": cannot write");
  csv << "index,scheduled_s,sent_s,answered_s,lag_ms,late,status,move_ms,clamped,pose_deg,"
         "readback_channel,readback_angle_deg,readback_target_deg,predicted_deg,"
         "target_minus_predicted_deg\n";
  long checked = 0, mismatched = 0;
  double worst = 0;
  for (size_t i = 0; i < report.poses.size(); ++i) {
    const host::StreamedPose& p = report.poses[i];
    std::string pose_text;
    for (double v : wire[i]) pose_text += (pose_text.empty() ? "" : " ") + host::formatNumber(v, 2);
    csv << i << "," << p.scheduled_s << "," << p.sent_s << "," << p.answered_s << ","
        << 1000 * (p.sent_s - p.scheduled_s) << "," << (p.late ? 1 : 0) << ","
        << (p.ok ? "ok" : "dropped: " + p.error) << "," << p.move_ms << "," << p.clamped << ","
        << pose_text << ",";
    if (p.ok && p.readback_channel >= 0) {
      const auto [s, k] = where.at(p.readback_channel);
      const double predicted = expected[i].servo[s][k].angle_deg;
      const double diff = p.readback.target_deg - predicted;
      ++checked;
      worst = std::max(worst, std::abs(diff));
      if (std::abs(diff) > tick_deg(s, k)) ++mismatched;
      csv << p.readback_channel << "," << p.readback.angle_deg << "," << p.readback.target_deg
          << "," << predicted << "," << diff << "\n";
    } else {
      csv << ",,,,\n";
    }
  }
  if (!csv) throw std::runtime_error(csv_path + ": write failed");
  // After the last pose arrived every servo must be where the host predicts.
  long final_mismatched = 0;
  double final_worst = 0;
  for (size_t n = 0; n < report.final_servos.size(); ++n) {
    const host::ServoReading& r = report.final_servos[n];
    const auto [s, k] = where.at(r.channel);
    const double diff = r.angle_deg - expected.back().servo[s][k].angle_deg;
    final_worst = std::max(final_worst, std::abs(diff));
    if (std::abs(diff) > tick_deg(s, k)) ++final_mismatched;
  }
  std::printf("Device %s: %s\n", args.device.port.c_str(), firmware.c_str());
  std::printf("  streamed              %zu poses at %.1f Hz in %.2f s\n", report.poses.size(),
              args.rate_hz, report.seconds);
  std::printf("  late                  %ld (lag mean %.2f ms, max %.2f ms; late: > %.1f ms)\n",
              report.late, report.mean_lag_ms, report.max_lag_ms,
              args.late_ms >= 0 ? args.late_ms : 500.0 / args.rate_hz);
  std::printf("  dropped               %ld (refused by the firmware); %ld lines resent\n",
              report.dropped, report.resends);
  std::printf(
      "  read-back targets     %ld checked (after %ld of %zu poses), %ld off the host's "
      "prediction by more than a tick (max %.3f deg)\n",
      checked, report.read_back, report.poses.size(), mismatched, worst);
  std::printf("  final servos          %zu read back, %ld off the prediction (max %.3f deg)\n",
              report.final_servos.size(), final_mismatched, final_worst);
  std::printf("  device log            %s\n", csv_path.c_str());
  if (report.dropped || mismatched || final_mismatched) {
    std::fprintf(stderr, "endo: path --device: %ld dropped, %ld read-back mismatches\n",
                 report.dropped, mismatched + final_mismatched);
    return kExitFailed;
  }
  if (report.late) {
    std::fprintf(stderr, "endo: path --device: warning: %ld of %zu poses late\n", report.late,
                 report.poses.size());
  }
  return kExitOk;
}

int runPath(const PathArgs& args) {
  const host::RobotDescription robot = loadRobot(args.ik.robot_path);
  const std::vector<Waypoint> samples = samplePath(pathWaypoints(args), args);
  host::ik::IkSolver solver = makeSolverFromArgs(robot, args.ik);
  const bool configuration = !(args.ik.model == "cosserat" && args.ik.command == "tendons");
  const bool device = !args.device.port.empty();
  if (device && !configuration) {
    throw UsageError(
        "--device streams poses (theta1/theta2 per segment): the firmware has no command for "
        "tendon displacements; use --command pose");
  }
  Pose from{};
  if (fromPose(robot, args.ik, from))
    solver.setWarmStart(host::ik::bendingFromPose(robot.core, from));
  std::filesystem::create_directories(args.out);
  const std::string csv_path = args.out + "/path.csv";
  std::ofstream csv(csv_path);
  if (!csv) throw std::runtime_error(csv_path + ": cannot write");
  csv << "index,time_s,target_x_mm,target_y_mm,target_z_mm,status";
  for (int i = 0; i < robot.segmentCount(); ++i)
    csv << ",theta1_" << i + 1 << "_deg,theta2_" << i + 1 << "_deg";
  for (int i = 0; i < robot.segmentCount(); ++i)
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
      csv << ",servo_ch" << static_cast<int>(robot.core.segments[i].tendons[k].servo.channel)
          << "_deg";
  csv << ",tip_x_mm,tip_y_mm,tip_z_mm,error_mm,direction_error_deg\n";
  host::WorkspaceFigure figure;
  host::Polyline3 commanded, predicted;
  int failed = 0;
  double max_error = 0, sum_error = 0;
  std::string first_failure;
  std::vector<Pose> solved_poses;
  for (size_t i = 0; i < samples.size(); ++i) {
    const host::ik::IkResult r = solver.solve({samples[i].position_mm, samples[i].direction});
    if (r.ok()) solved_poses.push_back(r.pose);
    const Eigen::Vector3d& t = samples[i].position_mm;
    csv << i << "," << samples[i].time_s << "," << t.x() << "," << t.y() << "," << t.z() << ","
        << host::ik::ikStatusName(r.status);
    for (int s = 0; s < robot.segmentCount(); ++s) {
      if (r.ok() && configuration) {
        csv << "," << r.pose.theta1_rad[s] * kDeg << "," << r.pose.theta2_rad[s] * kDeg;
      } else {
        csv << ",,";
      }
    }
    for (int s = 0; s < robot.segmentCount(); ++s)
      for (int k = 0; k < robot.core.segments[s].tendon_count; ++k) {
        csv << ",";
        if (r.ok()) csv << r.report.servos.servo[s][k].angle_deg;
      }
    commanded.points.push_back(t);
    if (r.ok()) {
      const Eigen::Vector3d& p = r.tip.position_mm;
      csv << "," << p.x() << "," << p.y() << "," << p.z() << "," << r.position_error_mm << ","
          << r.direction_error_rad * kDeg << "\n";
      predicted.points.push_back(p);
      figure.points_mm.push_back(p);
      figure.point_values.push_back(r.position_error_mm * 1000);
      max_error = std::max(max_error, r.position_error_mm);
      sum_error += r.position_error_mm;
    } else {
      csv << ",,,,,\n";
      if (failed++ == 0) first_failure = "point " + std::to_string(i) + ": " + r.message;
    }
    if ((i + 1) % 50 == 0 || i + 1 == samples.size()) {
      std::fprintf(stderr, "\rendo path: %zu/%zu points, %d failed", i + 1, samples.size(), failed);
    }
  }
  std::fprintf(stderr, "\n");
  if (!csv) throw std::runtime_error(csv_path + ": write failed");
  commanded.rgb = {0.15, 0.35, 0.85};
  commanded.label = "commanded path";
  commanded.width_px = 4;
  predicted.rgb = {0.85, 0.25, 0.15};
  predicted.label = "predicted tip (" + args.ik.model + ")";
  figure.overlays = {commanded, predicted};
  figure.value_label = "tracking error (um)";
  figure.points_label = "predicted tips";
  figure.title = "Path of " + robot.name + ": commanded vs predicted (" + args.ik.model + " IK)";
  const int solved = static_cast<int>(samples.size()) - failed;
  char footer[200];
  std::snprintf(
      footer, sizeof footer,
      "%zu points at %.1f Hz; %d solved, %d failed; tracking error mean %.4f mm, max %.4f mm",
      samples.size(), args.rate_hz, solved, failed, solved ? sum_error / solved : 0.0, max_error);
  figure.footer = footer;
  const std::string png = args.out + "/path.png";
  host::writeWorkspaceFigure(figure, png);
  std::printf("%s\ncsv    %s\nfigure %s\n", footer, csv_path.c_str(), png.c_str());
  if (failed) {
    std::fprintf(stderr, "endo: path: %d of %zu points not solved (first: %s)%s\n", failed,
                 samples.size(), first_failure.c_str(),
                 device ? "; the path is not streamed to the device" : "");
    return kExitFailed;
  }
  if (device) return streamToDevice(args, robot, solved_poses);
  return kExitOk;
}

}  // namespace

void addPathCommand(CLI::App& app) {
  auto args = std::make_shared<PathArgs>();
  auto* cmd = app.add_subcommand(
      "path",
      "IK along a line, a circle or waypoints at a rate: CSV of commands and predicted "
      "tips with the tracking error, and the four-view figure");
  cmd->add_option("--line", args->line, "Straight line from X0 Y0 Z0 to X1 Y1 Z1 (mm)")
      ->expected(6);
  cmd->add_option("--circle", args->circle, "Circle: centre CX CY CZ and radius R (mm)")
      ->expected(4);
  cmd->add_option("--normal", args->normal, "Circle: normal of its plane (default 0 0 1)")
      ->expected(3);
  cmd->add_option("--waypoints", args->waypoints,
                  "CSV of waypoints: x,y,z[,dx,dy,dz][,t] (mm, direction, s)");
  cmd->add_option("--speed", args->speed_mm_s, "Tip speed along the path, mm/s");
  cmd->add_option("--duration", args->duration_s, "Duration of the whole path, s");
  cmd->add_option("--rate", args->rate_hz, "Points per second")->capture_default_str();
  cmd->add_option("--out", args->out, "Output folder (path.csv, path.png)")->capture_default_str();
  addIkOptions(cmd, args->ik);
  auto* device =
      cmd->add_option("--device", args->device.port,
                      "Stream the path to the robot at --rate: serial port (/dev/ttyACM0 "
                      "or the twin's pty); logs DIR/device.csv");
  cmd->add_option("--late-ms", args->late_ms,
                  "--device: a pose sent later than this after its slot is late (default: half "
                  "a period)")
      ->needs(device);
  cmd->add_option("--timeout-ms", args->device.timeout_ms,
                  "--device: longest wait for a reply line or for a move to progress")
      ->check(CLI::PositiveNumber)
      ->capture_default_str()
      ->needs(device);
  cmd->add_option("--servo-speed", args->device.speed_deg_per_s,
                  "--device: servo speed limit, deg/s (default: the servos' no-load speed)")
      ->needs(device);
  cmd->add_option("--baud", args->device.baud, "--device: baud rate")
      ->capture_default_str()
      ->needs(device);
  cmd->callback([args] {
    const int code = runPath(*args);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace endo::tool
