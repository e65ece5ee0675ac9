// endo evaluate: how far each model's tip predictions lie from a dataset's measured tips.
#include <cstdio>
#include <fstream>

#include "commands.hpp"
#include "common.hpp"
#include "dataset_args.hpp"
#include "endo/host/calibration/evaluation.hpp"

namespace endo::tool {

namespace {

namespace cal = host::calibration;

struct EvaluateArgs {
  std::string robot_path;
  std::string dataset;
  std::string mapping;
  std::string model = "all";
  std::string json_path;
  std::string plot_path;
  bool no_gravity = false;
  bool quiet = false;
};

void runEvaluate(const EvaluateArgs& args) {
  const host::RobotDescription robot = loadRobot(args.robot_path);
  const cal::Dataset data = loadDatasetArg(args.dataset, args.mapping, robot);
  std::vector<host::ShapeModel> models;
  if (args.model == "all") {
    models = {host::ShapeModel::kConstantCurvature, host::ShapeModel::kPiecewiseConstantCurvature,
              host::ShapeModel::kCosserat};
  } else {
    models = {parseShapeModel(args.model)};
  }
  std::printf("Dataset %s: %zu rows (%d train, %d val, %d test%s), command: %s\n",
              data.source.c_str(), data.rows.size(), data.count(cal::Split::kTrain),
              data.count(cal::Split::kValidation), data.count(cal::Split::kTest),
              data.has_split ? "" : "; split by contiguous blocks",
              cal::commandKindName(data.kind));
  std::printf("Robot %s: length %.1f mm\n", robot.name.c_str(), robot.spineLength_mm());
  cal::PredictOptions options;
  options.gravity = !args.no_gravity;
  std::vector<cal::ModelScore> scores;
  for (host::ShapeModel m : models) {
    scores.push_back(cal::evaluateModel(robot, data, m, options,
                                        rowProgress(host::shapeModelName(m), args.quiet)));
    const cal::ModelScore& s = scores.back();
    std::printf("  %-8s %.2f s (%.0f rows/s)\n", host::shapeModelName(m), s.seconds,
                s.seconds > 0 ? static_cast<double>(data.rows.size()) / s.seconds : 0.0);
  }
  std::printf("%s", cal::scoresText(scores).c_str());
  for (const cal::ModelScore& s : scores) {
    const cal::SetScore* all = s.set("all");
    if (all && all->failed > 0) {
      std::printf("warning: %s failed on %d of %d rows (listed in the JSON summary)\n",
                  host::shapeModelName(s.model), all->failed, all->rows);
    }
  }
  if (!args.json_path.empty()) {
    std::ofstream out(args.json_path);
    out << cal::scoresJson(robot, data, scores).dump(2) << "\n";
    if (!out) throw std::runtime_error(args.json_path + ": cannot write");
    std::printf("summary  %s\n", args.json_path.c_str());
  }
  if (!args.plot_path.empty()) {
    cal::writeEvaluationFigures(robot, data, scores, args.plot_path);
    std::printf("figure   %s (and its -errors chart)\n", args.plot_path.c_str());
  }
}

}  // namespace

void addEvaluateCommand(CLI::App& app) {
  auto args = std::make_shared<EvaluateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "evaluate",
      "Score the models against a dataset of measured tips (RMSE raw, offset-removed, rigid)");
  cmd->add_option("dataset", args->dataset, "Dataset CSV (docs/calibration.md)")->required();
  cmd->add_option("--robot", args->robot_path,
                  "Robot description file (default: robots/endo.toml)");
  cmd->add_option("--mapping", args->mapping, "TOML mapping file for a CSV of another layout");
  cmd->add_option("--model", args->model, "cc, pcc, cosserat or all")
      ->check(CLI::IsMember({"cc", "pcc", "cosserat", "all"}));
  cmd->add_option("--json", args->json_path, "Write a JSON summary");
  cmd->add_option("--plot", args->plot_path, "Write the figure (PNG; FILE-errors.png beside it)");
  cmd->add_flag("--no-gravity", args->no_gravity, "Cosserat without gravity");
  cmd->add_flag("--quiet", args->quiet, "No progress output");
  cmd->callback([args] { runEvaluate(*args); });
}

}  // namespace endo::tool
