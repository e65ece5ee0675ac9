// endo predict: tip predictions for a CSV of commands, rows in order (warm starts and friction
// history carried from row to row, as the robot would be driven through them).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "commands.hpp"
#include "common.hpp"
#include "endo/core/angles.h"
#include "endo/host/calibration/dataset.hpp"
#include "endo/host/calibration/prediction.hpp"
#include "endo/host/mechanics/tip_predictor.hpp"

namespace endo::tool {

namespace {
namespace mechanics = host::mechanics;
namespace calibration = host::calibration;

struct PredictArgs {
  std::string robot_path;
  std::string model = "cosserat";
  std::string mapping;
  std::string in_path;
  std::string out_path;
  bool no_gravity = false;
};

void runPredict(const PredictArgs& args) {
  const host::RobotDescription robot = loadRobot(args.robot_path);
  const host::ShapeModel model = parseShapeModel(args.model);
  const Mapping mapping = parseMapping(args.mapping.empty() ? robot.default_mapping : args.mapping);
  // The calibration dataset reader, without tip columns: a recording can be fed in unchanged,
  // and a partly bad file yields no predictions (it throws before any row is predicted).
  const calibration::Dataset data =
      calibration::readDataset(args.in_path, robot, /*require_tip=*/false);

  mechanics::TipPredictorOptions options;
  if (args.no_gravity) options.cosserat.gravity_mps2.setZero();
  options.cosserat.record_samples = false;
  mechanics::TipPredictor predictor(robot, model, options);
  std::ofstream out(args.out_path);
  if (!out) throw std::runtime_error(args.out_path + ": cannot write");
  out.precision(10);
  out << "row,line,status,x_mm,y_mm,z_mm,axis_x,axis_y,axis_z,tracker_x_mm,tracker_y_mm,tracker_z_"
         "mm,residual,"
         "iterations\n";
  int failures = 0;
  for (size_t r = 0; r < data.rows.size(); ++r) {
    const calibration::Sample& row = data.rows[r];
    mechanics::TipPrediction p;
    if (data.kind == calibration::CommandKind::kPose) {
      Pose pose = straightPose();
      for (int i = 0; i < robot.segmentCount(); ++i) {
        pose.theta1_rad[i] = static_cast<float>(row.command[2 * i] * kRadPerDeg);
        pose.theta2_rad[i] = static_cast<float>(row.command[2 * i + 1] * kRadPerDeg);
      }
      p = predictor.predictFromPose(pose, mapping);
    } else {
      p = predictor.predictFromDisplacements(calibration::commandDisplacements(robot, data, row));
    }
    out << r << "," << row.line << "," << mechanics::solveStatusName(p.status);
    if (p.ok()) {
      const Eigen::Vector3d t = p.tip.translation(), z = p.tip.linear().col(2);
      const Eigen::Vector3d m = mechanics::trackerPoint(robot, p.tip);
      out << "," << t.x() << "," << t.y() << "," << t.z() << "," << z.x() << "," << z.y() << ","
          << z.z() << "," << m.x() << "," << m.y() << "," << m.z() << "," << p.residual << ","
          << p.iterations << "\n";
    } else {
      ++failures;
      std::fprintf(stderr, "endo: predict: %s:%d: %s: %s\n", args.in_path.c_str(), row.line,
                   mechanics::solveStatusName(p.status), p.message.c_str());
      out << ",,,,,,,,,,," << p.iterations << "\n";
    }
  }
  if (!out) throw std::runtime_error(args.out_path + ": write failed");
  std::fprintf(stderr, "endo: predict: %zu rows, model %s, %d failed -> %s\n", data.rows.size(),
               args.model.c_str(), failures, args.out_path.c_str());
  if (failures > 0) {
    throw std::runtime_error(std::to_string(failures) + " of " + std::to_string(data.rows.size()) +
                             " rows failed (listed above; their rows in the output are empty)");
  }
}

}  // namespace

void addPredictCommand(CLI::App& app) {
  auto args = std::make_shared<PredictArgs>();
  auto* cmd = app.add_subcommand(
      "predict",
      "Tip predictions for a CSV of commands, rows in order (warm-started, with the "
      "friction history of the sequence)");
  addRobotOption(cmd, args->robot_path);
  cmd->add_option("--model", args->model, "Shape model: cc, pcc or cosserat")
      ->check(CLI::IsMember({"cc", "pcc", "cosserat"}))
      ->capture_default_str();
  cmd->add_option("--mapping", args->mapping,
                  "For theta1/theta2 rows: tendon mapping paper or cc (default: the robot file's)")
      ->check(CLI::IsMember({"paper", "cc"}));
  cmd->add_option(
         "--in", args->in_path,
         "Commands CSV in the calibration dataset format (docs/calibration.md), tip columns "
         "optional: pull_mm_S_K for every tendon (mm, + = pulled in), servo_deg_S_K, or "
         "theta1_deg_S and theta2_deg_S for every segment (S, K from 0); other columns are "
         "ignored")
      ->required();
  cmd->add_option("--out", args->out_path, "Predictions CSV to write (columns: see README)")
      ->required();
  cmd->add_flag("--no-gravity", args->no_gravity, "Cosserat: no gravity");
  cmd->callback([args] { runPredict(*args); });
}

}  // namespace endo::tool
