// endo merge: a recording of commands + a tracker export (Motive CSV) -> a dataset.
#include <cstdio>

#include "commands.hpp"
#include "common.hpp"
#include "endo/host/calibration/merge.hpp"

namespace endo::tool {

namespace {

namespace cal = host::calibration;

struct MergeArgs {
  std::string robot_path;
  std::string recording;
  std::string tracker;
  std::string body;
  std::string out_path;
  double offset_s = 0;
  bool offset_given = false;
  double max_offset_s = 10;
  double window_s = 0.05;
  int sync_frame = -1;
};

void runMerge(const MergeArgs& args) {
  const host::RobotDescription robot = loadRobot(args.robot_path);
  try {
    const cal::Dataset rec = cal::readDataset(args.recording, robot, false);
    const cal::TrackerTrack track = cal::readMotiveTrack(args.tracker, args.body);
    cal::MergeOptions options;
    options.estimate_offset = !args.offset_given;
    options.offset_s = args.offset_s;
    options.max_offset_s = args.max_offset_s;
    options.window_s = args.window_s;
    options.sync_frame = args.sync_frame;
    cal::MergeReport report;
    const cal::Dataset merged = cal::mergeTrack(rec, track, options, &report);
    std::printf("Tracker %s: body '%s', %zu frames\n", args.tracker.c_str(), track.body.c_str(),
                track.time_s.size());
    if (options.sync_frame >= 0) {
      std::printf("  by index from frame %d\n", options.sync_frame);
    } else if (options.estimate_offset) {
      std::printf(
          "  time offset %.4f s estimated (tracker speed at the rows %.2f mm/s, median over "
          "offsets %.2f mm/s)\n",
          report.offset_s, report.speed_at_rows_mm_per_s, report.median_speed_mm_per_s);
    } else {
      std::printf("  time offset %.4f s (given)\n", report.offset_s);
    }
    std::printf("  %d rows merged, %d left out without a tracked frame", report.rows_merged,
                report.rows_without_tracking);
    for (size_t i = 0; i < report.lines_without_tracking.size() && i < 10; ++i) {
      std::printf("%s%d", i ? ", " : " (lines ", report.lines_without_tracking[i]);
    }
    std::printf("%s\n", report.lines_without_tracking.empty()       ? ""
                        : report.lines_without_tracking.size() > 10 ? ", ...)"
                                                                    : ")");
    cal::writeDataset(merged, args.out_path);
    std::printf("dataset  %s\n", args.out_path.c_str());
  } catch (const cal::DatasetError& e) {
    std::fprintf(stderr, "endo: %s\n", e.what());
    throw CLI::RuntimeError(kExitFailed);
  }
}

}  // namespace

void addMergeCommand(CLI::App& app) {
  auto args = std::make_shared<MergeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "merge", "Merge a tracker export (OptiTrack Motive CSV) into a recording of commands");
  cmd->add_option("recording", args->recording,
                  "Recording CSV (dataset layout without tip columns)")
      ->required();
  cmd->add_option("tracker", args->tracker, "Motive CSV export")->required();
  cmd->add_option("--robot", args->robot_path,
                  "Robot description file (default: robots/endo.toml)");
  cmd->add_option("--body", args->body,
                  "Rigid body or marker name (default: the first rigid body)");
  cmd->add_option("--out", args->out_path, "Merged dataset CSV")->required();
  auto* offset = cmd->add_option("--offset", args->offset_s,
                                 "Tracker time minus recording time, s (default: estimated)");
  cmd->add_option("--max-offset", args->max_offset_s, "Search range of the offset estimate, s")
      ->capture_default_str();
  cmd->add_option("--window", args->window_s, "Average tracked frames within +- this of a row, s")
      ->capture_default_str();
  cmd->add_option("--sync-frame", args->sync_frame, "Merge by index: row i takes frame SYNC + i")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([args, offset] {
    args->offset_given = offset->count() > 0;
    runMerge(*args);
  });
}

}  // namespace endo::tool
