// endo workspace: the paper's workspace exploration in simulation: CSV, summary, figure.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "common.hpp"
#include "endo/core/angles.h"
#include "endo/host/device_workspace.hpp"
#include "endo/host/workspace.hpp"
#include "workspace_figure.hpp"

namespace endo::tool {

namespace {

struct WorkspaceArgs {
  std::string robot_path;
  std::string out_dir = "out/workspace";
  std::string mapping;
  int directions = 4;
  int bends = 3;
  bool no_figure = false;
  std::string model = "cc";
  bool no_gravity = false;
  host::DeviceWorkspaceOptions device;  ///< device.port set: run the motions on the robot
};

/// The exploration on the robot (--device): prints progress, writes DIR/device.csv, returns
/// the kept samples with their CC predictions; serial failures exit 3/4/5, protocol errors 1.
std::vector<host::WorkspaceSample> exploreOnDevice(const WorkspaceArgs& args,
                                                   const host::RobotDescription& robot,
                                                   const host::ExplorationOptions& options,
                                                   long* total, host::WorkspaceStats* counted) {
  host::DeviceRunStats run;
  std::vector<host::DeviceMotion> motions;
  try {
    motions = host::runDeviceWorkspace(
        robot, options, args.device, &run, [](long done, long all, int sent) {
          if (done % 24 == 0 || done == all)
            std::fprintf(stderr, "\r  %ld / %ld motions (%d poses sent)", done, all, sent);
          if (done == all) std::fprintf(stderr, "\n");
        });
  } catch (const host::SerialError& e) {
    std::fprintf(stderr, "\nendo: workspace --device: %s\n", e.what());
    throw CLI::RuntimeError(exitCodeFor(e));
  } catch (const host::DeviceError& e) {
    std::fprintf(stderr, "\nendo: workspace --device: %s\n", e.what());
    throw CLI::RuntimeError(kExitFailed);
  }
  *total = run.composed;
  counted->skipped_below_base = run.skipped_below_base;
  const std::string log = args.out_dir + "/device.csv";
  host::writeDeviceLogCsv(robot.core, motions, log);
  std::printf("Device %s: %s\n", args.device.port.c_str(), run.firmware.c_str());
  std::printf("  poses sent            %d of %ld motions, %ld lines, %.1f s (%.1f poses/s)\n",
              run.sent, run.composed, run.lines, run.seconds,
              run.seconds > 0 ? run.sent / run.seconds : 0.0);
  std::printf("  device log            %s\n", log.c_str());
  std::vector<host::WorkspaceSample> kept;
  kept.reserve(motions.size());
  for (const host::DeviceMotion& m : motions) kept.push_back(m.sample);
  return kept;
}

// No NaN or infinity reaches the CSV, the summary or the figure (a non-finite value is an error).
void requireFiniteResults(const std::vector<host::WorkspaceSample>& kept,
                          const host::WorkspaceStats& stats) {
  for (const host::WorkspaceSample& s : kept) {
    const std::string motion = "motion " + std::to_string(s.index);
    requireFinite(s.tip_mm, motion + " tip");
    requireFinite(s.tip_axis, motion + " tip axis");
    requireFinite(s.min_z_mm, motion + " lowest backbone point");
    for (int i = 0; i < kMaxSegments; ++i)
      for (int k = 0; k < kMaxTendons; ++k)
        requireFinite(s.servos.servo[i][k].angle_deg, motion + " servo angle");
  }
  requireFinite(stats.hull_volume_mm3, "convex hull volume");
  requireFinite(stats.mean_deviation_from_cc_mm, "mean deviation from cc");
  requireFinite(stats.max_deviation_from_cc_mm, "max deviation from cc");
}

void runWorkspace(const WorkspaceArgs& args) {
  const host::RobotDescription robot = loadRobot(args.robot_path);
  host::ExplorationOptions options;
  options.directions = args.directions;
  options.bends = args.bends;
  options.mapping = parseMapping(args.mapping.empty() ? robot.default_mapping : args.mapping);
  options.model = parseShapeModel(args.model);
  if (args.no_gravity) options.cosserat.gravity_mps2.setZero();
  std::filesystem::create_directories(args.out_dir);

  long total = host::explorationSize(robot.core, options);
  if (!args.device.port.empty() && args.device.limit >= 0)
    total = std::min(total, args.device.limit);
  const std::string model_text = describeModel(options);
  std::fprintf(
      stderr,
      "workspace: %s, %ld motions (%d directions x %d bends per segment, %d segments), %s\n",
      robot.name.c_str(), total, options.directions, options.bends, robot.segmentCount(),
      model_text.c_str());
  const auto start = std::chrono::steady_clock::now();
  host::WorkspaceStats counted;
  const auto kept = !args.device.port.empty()
                        ? exploreOnDevice(args, robot, options, &total, &counted)
                        : host::exploreWorkspace(robot, options, &counted, [](long done, long all) {
                            std::fprintf(stderr, "\r  %ld / %ld motions", done, all);
                            if (done == all) std::fprintf(stderr, "\n");
                          });
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const host::WorkspaceStats stats = host::summarize(robot, kept, total, counted);
  requireFiniteResults(kept, stats);

  const std::string csv = args.out_dir + "/workspace.csv";
  host::writeWorkspaceCsv(robot.core, kept, csv);
  std::printf("Workspace of %s (%s)\n", robot.name.c_str(), model_text.c_str());
  std::printf("  motions composed      %d (%d directions x %d bends per segment)^%d\n",
              stats.composed, options.directions, options.bends, robot.segmentCount());
  std::printf("  reached               %d\n", stats.reached);
  std::printf("  skipped below base    %d (spine would cross z = 0)\n", stats.skipped_below_base);
  if (options.model == host::ShapeModel::kCosserat) {
    std::printf("  solver failures       %d (not kept)%s%s\n", stats.failed_solves,
                stats.failed_solves ? "; first: " : "", stats.first_failure.c_str());
  }
  std::printf("  servo limit clamped   %d of the reached motions\n", stats.clamped_motions);
  std::printf("  extent x              %8.1f .. %6.1f mm\n", stats.min_mm.x(), stats.max_mm.x());
  std::printf("  extent y              %8.1f .. %6.1f mm\n", stats.min_mm.y(), stats.max_mm.y());
  std::printf("  extent z              %8.1f .. %6.1f mm\n", stats.min_mm.z(), stats.max_mm.z());
  std::printf("  reach |tip|           %8.1f .. %6.1f mm (spine %.1f mm)\n", stats.min_reach_mm,
              stats.max_reach_mm, stats.spine_length_mm);
  std::printf("  max radial reach      %8.1f mm\n", stats.max_radial_mm);
  std::printf("  convex hull volume    %8.1f cm^3 (hemisphere of the spine's length: %.1f cm^3)\n",
              stats.hull_volume_mm3 / 1000.0,
              2.0 / 3.0 * kPi * std::pow(stats.spine_length_mm, 3) / 1000.0);
  if (options.model != host::ShapeModel::kConstantCurvature) {
    std::printf("  tip vs commanded (cc) %8.1f mm mean, %.1f mm max\n",
                stats.mean_deviation_from_cc_mm, stats.max_deviation_from_cc_mm);
  }
  std::printf("  time                  %.3f s\n", seconds);
  std::printf("  csv                   %s\n", csv.c_str());
  if (!args.no_figure) {
    const std::string png = args.out_dir + "/workspace.png";
    drawWorkspaceFigure(robot, kept, stats, model_text, png);
    std::printf("  figure                %s\n", png.c_str());
  }
}

}  // namespace

void addWorkspaceCommand(CLI::App& app) {
  auto args = std::make_shared<WorkspaceArgs>();
  auto* cmd = app.add_subcommand("workspace",
                                 "The paper's workspace exploration: 1728 motions (4 directions x "
                                 "3 bends per segment, nested), CSV, summary and four-view figure");
  addRobotOption(cmd, args->robot_path);
  cmd->add_option("--out", args->out_dir, "Output folder for workspace.csv and workspace.png")
      ->capture_default_str();
  cmd->add_option("--mapping", args->mapping,
                  "Tendon mapping for the servo commands: paper or cc (default: the robot file's)")
      ->check(CLI::IsMember({"paper", "cc"}));
  cmd->add_option("--directions", args->directions,
                  "theta1 values per segment (denser sampling: more)")
      ->check(CLI::Range(1, 72))
      ->capture_default_str();
  cmd->add_option("--bends", args->bends, "theta2 values per segment (denser sampling: more)")
      ->check(CLI::Range(1, 36))
      ->capture_default_str();
  cmd->add_flag("--no-figure", args->no_figure, "Skip the PNG");
  cmd->add_option("--model", args->model,
                  "Shape model: cc (commanded arcs), pcc (an arc per disc gap) or cosserat (rod "
                  "statics driven by the servos' tendon displacements, gravity on)")
      ->check(CLI::IsMember({"cc", "pcc", "cosserat"}))
      ->capture_default_str();
  cmd->add_flag("--no-gravity", args->no_gravity, "Cosserat model without gravity");
  auto* device = cmd->add_option("--device", args->device.port,
                                 "Run the motions on the robot: serial port (/dev/ttyACM0 or the "
                                 "twin's pty); logs DIR/device.csv");
  cmd->add_option("--timeout-ms", args->device.timeout_ms,
                  "--device: longest wait for a reply line or for a move to progress")
      ->check(CLI::PositiveNumber)
      ->capture_default_str()
      ->needs(device);
  cmd->add_option("--limit", args->device.limit,
                  "--device: only the first N motions of the sequence")
      ->check(CLI::NonNegativeNumber)
      ->needs(device);
  cmd->add_option(
         "--speed", args->device.speed_deg_per_s,
         "--device: servo speed limit, deg/s (default: the robot file's servo no-load speed)")
      ->needs(device);
  cmd->add_option("--baud", args->device.baud, "--device: baud rate")
      ->capture_default_str()
      ->needs(device);
  cmd->callback([args] { runWorkspace(*args); });
}

}  // namespace endo::tool
