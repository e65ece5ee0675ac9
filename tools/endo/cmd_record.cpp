// endo record: drive the robot (or the twin) through a command sequence, wait for arrival at
// every row, read the servos back and write a calibration dataset (docs/calibration.md) of the
// commands, read-back angles and time stamps, ready for `endo merge` with a tracker's export.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <random>
#include <thread>

#include "commands.hpp"
#include "common.hpp"
#include "endo/core/actuation.h"
#include "endo/core/angles.h"
#include "endo/host/calibration/dataset.hpp"
#include "endo/host/device_session.hpp"

namespace endo::tool {

namespace {

namespace cal = host::calibration;
using Clock = std::chrono::steady_clock;

struct RecordArgs {
  std::string robot_path;
  host::DeviceLinkOptions link;
  std::string out_path;
  std::string commands_path;  ///< a dataset CSV of commands
  long random = 0;            ///< > 0: this many random configurations
  unsigned seed = 1;
  std::string mapping;  ///< for pose commands; empty: the robot file's
  long limit = -1;      ///< at most this many rows
  int settle_ms = 200;  ///< still time after arrival before the row is stamped
  std::string label;    ///< overrides every row's label
  std::string split;    ///< train|val|test for every row; empty: input's, else blocks
  double checkpoint_s = 2.0;
};

// Ctrl-C: finish the row under way, then stop and write what was done. A second Ctrl-C
// (default action restored) ends the program at once.
volatile sig_atomic_t g_interrupted = 0;
extern "C" void onInterrupt(int) {
  g_interrupted = 1;
  signal(SIGINT, SIG_DFL);
}

/// One row to run: what goes on the wire and the dataset row it becomes.
struct Step {
  std::vector<double> pose_deg;                   ///< pose command (deg) as sent, or empty
  std::vector<std::pair<int, double>> servo_deg;  ///< raw servo moves (channel, deg), or empty
  cal::Sample sample;                             ///< command, split and label; time and
                                                  ///< read-back filled in when run
  int clamped = 0;                                ///< servo angles clamped to a limit (host side)
};

/// Uniform in [0, 1) from a 32-bit Mersenne twister: the same sequence on every platform
/// (std::uniform_real_distribution's is the library's choice).
double unit(std::mt19937& rng) { return static_cast<double>(rng()) / 4294967296.0; }

cal::Dataset emptyRecording(const host::RobotDescription& robot, cal::CommandKind kind) {
  cal::Dataset data;
  data.kind = kind;
  data.segment_count = robot.segmentCount();
  for (int s = 0; s < robot.segmentCount(); ++s)
    data.tendon_counts.push_back(robot.core.segments[s].tendon_count);
  data.has_time = true;
  data.has_split = true;
  data.has_readback = true;
  data.has_tip = false;
  return data;
}

Step poseStep(const host::RobotDescription& robot, const Pose& planned, const char* label) {
  Step step;
  Pose sent;
  // Two decimals: the firmware keeps angles to 0.01 deg, so the row holds what it used.
  step.pose_deg = host::wirePose(robot.core, planned, sent, 2);
  step.sample.command = step.pose_deg;
  step.sample.label = label;
  return step;
}

/// The paper's motions whose commanded spine stays above the base (as `endo workspace`).
std::vector<Step> paperSteps(const host::RobotDescription& robot, Mapping mapping, int* skipped) {
  host::ExplorationOptions options;
  options.mapping = mapping;
  std::vector<Step> steps;
  const long n = host::explorationSize(robot.core, options);
  for (long i = 0; i < n; ++i) {
    const Pose pose = host::explorationPose(robot.core, options, i);
    Pose sent;
    host::wirePose(robot.core, pose, sent, 2);
    if (host::evaluatePose(robot, sent, options).below_base) {
      ++*skipped;
      continue;
    }
    steps.push_back(poseStep(robot, pose, "paper"));
  }
  return steps;
}

/// Random configurations within the bend limits, drawn again when the spine would cross the
/// base plane (the robot must never be sent there).
std::vector<Step> randomSteps(const host::RobotDescription& robot, Mapping mapping, long count,
                              unsigned seed, int* skipped) {
  host::ExplorationOptions options;
  options.mapping = mapping;
  std::mt19937 rng(seed);
  std::vector<Step> steps;
  while (static_cast<long>(steps.size()) < count) {
    Pose pose = straightPose();
    for (int s = 0; s < robot.segmentCount(); ++s) {
      pose.theta1_rad[s] = static_cast<float>(2 * kPi * unit(rng));
      pose.theta2_rad[s] = static_cast<float>(robot.core.segments[s].max_bend_rad * unit(rng));
    }
    Step step = poseStep(robot, pose, "random");
    Pose sent;
    host::wirePose(robot.core, pose, sent, 2);
    if (host::evaluatePose(robot, sent, options).below_base) {
      ++*skipped;
      if (*skipped > 1000 * (count + 1)) throw std::runtime_error("random: no pose above the base");
      continue;
    }
    steps.push_back(std::move(step));
  }
  return steps;
}

/// The rows of a dataset CSV of commands, checked against the limits the firmware enforces so
/// that a bad row is refused before anything moves (FILE:LINE: what).
std::vector<Step> csvSteps(const host::RobotDescription& robot, const cal::Dataset& in) {
  const RobotConfig& core = robot.core;
  std::vector<Step> steps;
  auto where = [&](const cal::Sample& row) { return in.source + ":" + std::to_string(row.line); };
  for (const cal::Sample& row : in.rows) {
    Step step;
    step.sample.command = row.command;
    step.sample.split = row.split;
    step.sample.label = row.label;
    step.sample.line = row.line;
    if (in.kind == cal::CommandKind::kPose) {
      for (int s = 0; s < core.segment_count; ++s) {
        const double t1 = row.command[2 * s], t2 = row.command[2 * s + 1];
        const double max_bend = core.segments[s].max_bend_rad * kDegPerRad;
        if (!(t1 >= -360 && t1 <= 360)) {
          throw UsageError(where(row) + ": segment " + std::to_string(s) + ": theta1 " +
                           host::formatNumber(t1) + " deg is outside -360..360");
        }
        if (!(t2 >= 0 && t2 <= max_bend + 1e-9)) {
          throw UsageError(where(row) + ": segment " + std::to_string(s) + ": theta2 " +
                           host::formatNumber(t2) + " deg is outside 0.." +
                           host::formatNumber(max_bend, 2));
        }
        step.pose_deg.push_back(std::round(t1 * 100) / 100);
        step.pose_deg.push_back(std::round(t2 * 100) / 100);
      }
      step.sample.command = step.pose_deg;
    } else {
      size_t n = 0;
      for (int s = 0; s < core.segment_count; ++s) {
        for (int k = 0; k < core.segments[s].tendon_count; ++k, ++n) {
          const ServoConfig& servo = core.segments[s].tendons[k].servo;
          float angle = in.kind == cal::CommandKind::kServoAngle
                            ? static_cast<float>(row.command[n])
                            : pullToServoAngle_deg(servo, static_cast<float>(row.command[n]));
          if (in.kind == cal::CommandKind::kServoAngle) {
            if (angle < servo.min_angle_deg - kLimitTolerance_deg ||
                angle > servo.max_angle_deg + kLimitTolerance_deg) {
              throw UsageError(where(row) + ": segment " + std::to_string(s) + " tendon " +
                               std::to_string(k) + ": servo angle " + host::formatNumber(angle, 2) +
                               " deg is outside its limits " +
                               host::formatNumber(servo.min_angle_deg, 2) + ".." +
                               host::formatNumber(servo.max_angle_deg, 2));
            }
          } else if (clampServoAngle(servo, angle) != kWithinLimits) {
            // A pull the pulley cannot make: clamped as a pose would be, and counted.
            ++step.clamped;
          }
          step.servo_deg.emplace_back(servo.channel, std::round(angle * 100.0) / 100.0);
        }
      }
    }
    steps.push_back(std::move(step));
  }
  return steps;
}

/// Writes the rows done as a complete dataset, atomically (a temporary file renamed over the
/// output), so the file on disk is valid at every moment of the run.
void writeRecording(cal::Dataset data, const std::string& path, bool block_split) {
  if (block_split) cal::assignBlockSplit(data);
  const std::string tmp = path + ".part";
  cal::writeDataset(data, tmp);
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw cal::DatasetError(path + ": cannot write (" + ec.message() + ")");
}

std::string formatDuration(double s) {
  char buf[32];
  const long t = static_cast<long>(std::lround(std::max(0.0, s)));
  std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  return buf;
}

int runRecord(const RecordArgs& args) {
  const host::RobotDescription robot = loadRobot(args.robot_path);
  const Mapping mapping = parseMapping(args.mapping.empty() ? robot.default_mapping : args.mapping);
  if (!args.commands_path.empty() && args.random > 0)
    throw UsageError("give --random or --commands, not both");
  std::optional<cal::Split> fixed_split;
  if (!args.split.empty()) {
    fixed_split = args.split == "train" ? cal::Split::kTrain
                  : args.split == "val" ? cal::Split::kValidation
                                        : cal::Split::kTest;
  }

  // The sequence, complete and checked, before the robot is touched.
  std::vector<Step> steps;
  int skipped = 0;
  cal::CommandKind kind = cal::CommandKind::kPose;
  bool input_split = false;
  std::string source;
  if (!args.commands_path.empty()) {
    cal::Dataset in;
    try {
      in = cal::readDataset(args.commands_path, robot, false);
    } catch (const cal::DatasetError& e) {
      std::fprintf(stderr, "endo: record: %s\n", e.what());
      return kExitFailed;
    }
    kind = in.kind;
    input_split = in.has_split;
    steps = csvSteps(robot, in);
    source = args.commands_path + " (" + cal::commandKindName(kind) + " commands)";
  } else if (args.random > 0) {
    steps = randomSteps(robot, mapping, args.random, args.seed, &skipped);
    source = std::to_string(args.random) + " random configurations (seed " +
             std::to_string(args.seed) + ", " + std::to_string(skipped) +
             " drawn below the base and drawn again)";
  } else {
    steps = paperSteps(robot, mapping, &skipped);
    source = "the paper's motions (" + std::to_string(skipped) + " below the base skipped)";
  }
  if (args.limit >= 0 && static_cast<long>(steps.size()) > args.limit)
    steps.resize(static_cast<size_t>(args.limit));
  if (steps.empty()) throw UsageError("nothing to record (no rows)");
  for (Step& s : steps) {
    if (!args.label.empty()) s.sample.label = args.label;
    if (fixed_split) s.sample.split = *fixed_split;
  }
  const bool block_split = !fixed_split && !input_split;
  const std::filesystem::path out_dir = std::filesystem::path(args.out_path).parent_path();
  if (!out_dir.empty()) std::filesystem::create_directories(out_dir);

  cal::Dataset data = emptyRecording(robot, kind);
  data.source = args.out_path;
  std::fprintf(stderr, "record: %s, %zu rows from %s, %s mapping\n", robot.name.c_str(),
               steps.size(), source.c_str(), mappingName(mapping));

  struct sigaction action {};
  action.sa_handler = onInterrupt;
  sigemptyset(&action.sa_mask);
  struct sigaction previous {};
  sigaction(SIGINT, &action, &previous);
  g_interrupted = 0;

  int code = kExitOk;
  std::string failure;
  long clamped_rows = 0, clamped_reported = 0;
  std::string firmware;
  const auto start = Clock::now();
  auto last_checkpoint = start, last_progress = start;
  try {
    host::DeviceSession session(robot, args.link, mapping, [](const std::string& line) {
      std::fprintf(stderr, "device: %s\n", line.c_str());
    });
    firmware = session.firmware();
    const auto t0 = Clock::now();
    for (size_t i = 0; i < steps.size() && !g_interrupted; ++i) {
      Step& step = steps[i];
      const std::string context = args.link.port + ": row " + std::to_string(i);
      host::DeviceMoveResult moved;
      if (!step.pose_deg.empty()) {
        const host::MoveReply reply = session.client().pose(step.pose_deg, context);
        moved.move_ms = reply.move_ms;
        clamped_reported += reply.clamped > 0;
      } else {
        moved.move_ms = session.sendServos(step.servo_deg, context);
      }
      clamped_rows += step.clamped > 0;
      session.client().waitForArrival(context);
      // Still for the tracker: the row's stamp is taken once the spine has settled.
      if (args.settle_ms > 0)
        std::this_thread::sleep_for(std::chrono::milliseconds(args.settle_ms));
      step.sample.time_s = std::chrono::duration<double>(Clock::now() - t0).count();
      moved = session.arriveAndRead(context);
      for (const host::ServoReading& r : moved.servos)
        step.sample.readback_deg.push_back(r.angle_deg);
      step.sample.line = static_cast<int>(data.rows.size()) + 2;
      data.rows.push_back(step.sample);
      const auto now = Clock::now();
      if (std::chrono::duration<double>(now - last_checkpoint).count() >= args.checkpoint_s) {
        writeRecording(data, args.out_path, block_split);
        last_checkpoint = now;
      }
      if (std::chrono::duration<double>(now - last_progress).count() >= 0.25 ||
          i + 1 == steps.size()) {
        const double elapsed = std::chrono::duration<double>(now - t0).count();
        const double rate = elapsed > 0 ? static_cast<double>(i + 1) / elapsed : 0.0;
        std::fprintf(
            stderr, "\r  record: %zu / %zu rows, %.1f rows/s, elapsed %s, left %s   ", i + 1,
            steps.size(), rate, formatDuration(elapsed).c_str(),
            formatDuration(rate > 0 ? static_cast<double>(steps.size() - i - 1) / rate : 0.0)
                .c_str());
        last_progress = now;
      }
    }
    std::fprintf(stderr, "\n");
    session.restore();
  } catch (const host::SerialError& e) {
    code = exitCodeFor(e);
    failure = e.what();
  } catch (const host::DeviceError& e) {
    code = kExitFailed;
    failure = e.what();
  }
  sigaction(SIGINT, &previous, nullptr);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();

  if (!data.rows.empty()) {
    writeRecording(data, args.out_path, block_split);
  } else {
    std::error_code ec;
    std::filesystem::remove(args.out_path + ".part", ec);
  }
  if (!failure.empty()) {
    std::fprintf(stderr, "\nendo: record: %s\n", failure.c_str());
  }
  if (!failure.empty() || g_interrupted) {
    if (g_interrupted && failure.empty()) std::fprintf(stderr, "endo: record: interrupted\n");
    if (data.rows.empty()) {
      std::fprintf(stderr, "endo: record: no row was recorded; %s not written\n",
                   args.out_path.c_str());
    } else {
      std::fprintf(stderr, "endo: record: %s holds the %zu rows done of %zu (a complete dataset)\n",
                   args.out_path.c_str(), data.rows.size(), steps.size());
    }
    return code != kExitOk ? code : kExitFailed;
  }
  std::printf("Device %s: %s\n", args.link.port.c_str(), firmware.c_str());
  std::printf("  rows recorded         %zu (%s)\n", data.rows.size(), source.c_str());
  std::printf("  clamped               %ld rows by the firmware, %ld by the host (servo limits)\n",
              clamped_reported, clamped_rows);
  std::printf("  time                  %.1f s (%.2f rows/s)\n", seconds,
              seconds > 0 ? static_cast<double>(data.rows.size()) / seconds : 0.0);
  std::printf("  dataset               %s\n", args.out_path.c_str());
  return kExitOk;
}

}  // namespace

void addRecordCommand(CLI::App& app) {
  auto args = std::make_shared<RecordArgs>();
  CLI::App* cmd = app.add_subcommand(
      "record",
      "Drive the robot (or the twin) through the paper's motions, random configurations or a "
      "CSV of commands, and write a dataset of commands, servo read-back and time stamps");
  addRobotOption(cmd, args->robot_path);
  cmd->add_option("--device", args->link.port, "Serial port (/dev/ttyACM0 or the twin's pty)")
      ->required();
  cmd->add_option("--out", args->out_path, "Recording CSV (dataset layout, no tip columns)")
      ->required();
  auto* random =
      cmd->add_option("--random", args->random, "N random configurations within the bend limits")
          ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args->seed, "Seed of --random")->capture_default_str()->needs(random);
  cmd->add_option("--commands", args->commands_path,
                  "Dataset CSV of commands (theta1_deg_S/theta2_deg_S, servo_deg_S_K or "
                  "pull_mm_S_K columns); default: the paper's 1728 motions")
      ->excludes(random);
  cmd->add_option("--mapping", args->mapping,
                  "Tendon mapping of pose commands: paper or cc (default: the robot file's)")
      ->check(CLI::IsMember({"paper", "cc"}));
  cmd->add_option("--limit", args->limit, "Record at most N rows")->check(CLI::NonNegativeNumber);
  cmd->add_option("--settle-ms", args->settle_ms,
                  "Still time after arrival before a row is stamped and read back")
      ->check(CLI::Range(0, 60000))
      ->capture_default_str();
  cmd->add_option("--label", args->label,
                  "Label of every row (default: paper, random, or the "
                  "commands file's labels)");
  cmd->add_option("--split", args->split,
                  "Split of every row: train, val or test (default: the commands file's, else "
                  "contiguous blocks 4 and 9 of 10 are test)")
      ->check(CLI::IsMember({"train", "val", "test"}));
  cmd->add_option("--speed", args->link.speed_deg_per_s,
                  "Servo speed limit, deg/s (default: the robot file's servo no-load speed)");
  cmd->add_option("--timeout-ms", args->link.timeout_ms,
                  "Longest wait for a reply line or for a move to progress")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--baud", args->link.baud, "Baud rate")->capture_default_str();
  cmd->callback([args] {
    const int code = runRecord(*args);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace endo::tool
