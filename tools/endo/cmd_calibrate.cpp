// endo calibrate: fit model parameters to a dataset and write the calibrated robot file.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "commands.hpp"
#include "common.hpp"
#include "dataset_args.hpp"
#include "endo/host/calibration/evaluation.hpp"
#include "endo/host/calibration/fit.hpp"
#include "endo/host/calibration/robot_writer.hpp"

namespace endo::tool {

namespace {

namespace cal = host::calibration;

struct CalibrateArgs {
  std::string robot_path;
  std::string dataset;
  std::string mapping;
  std::string fit = "zeros,base,marker";
  std::string model = "cc";
  std::string out_path;
  std::string json_path;
  std::string loss = "huber";
  double loss_scale_mm = 0;
  int starts = 3;
  int max_iterations = 100;
  size_t max_rows = 0;
  size_t cosserat_rows = 300;
  bool no_first_step = false;
  bool no_gravity = false;
  bool quiet = false;
};

std::string today() {
  const std::time_t now = std::time(nullptr);
  char buf[16];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", std::gmtime(&now));
  return buf;
}

double setRmse(const cal::ModelScore& s, const char* name) {
  const cal::SetScore* set = s.set(name);
  return set ? set->offset.rmse_mm : -1;
}

void printScores(const char* when, const cal::ModelScore& s) {
  const double len = s.robot_length_mm;
  const double train = setRmse(s, "train"), held = setRmse(s, "heldout");
  std::printf("%-14s offset-removed RMSE: train %.2f mm (%.2f %%)", when, train, 100 * train / len);
  if (held >= 0) std::printf(", held-out %.2f mm (%.2f %%)", held, 100 * held / len);
  const cal::SetScore* h = s.set("heldout");
  if (h) std::printf("; held-out rigid %.2f mm, raw %.2f mm", h->rigid.rmse_mm, h->raw.rmse_mm);
  const cal::SetScore* all = s.set("all");
  if (all && all->failed) std::printf("; %d rows failed", all->failed);
  std::printf("\n");
}

void runCalibrate(const CalibrateArgs& args) {
  const std::string robot_file =
      args.robot_path.empty() ? host::defaultRobotPath() : args.robot_path;
  const host::RobotDescription robot = loadRobot(robot_file);
  const cal::Dataset data = loadDatasetArg(args.dataset, args.mapping, robot);
  cal::FitOptions options;
  options.model = parseShapeModel(args.model);
  options.groups = cal::parseGroups(args.fit);
  options.loss = args.loss;
  options.loss_scale_mm = args.loss_scale_mm;
  options.starts = args.starts;
  options.max_iterations = args.max_iterations;
  options.max_rows = args.max_rows;
  options.cosserat_rows = args.cosserat_rows;
  options.geometric_first = !args.no_first_step;
  options.predict.gravity = !args.no_gravity;
  // Refuse unknown groups before any work (a usage error, exit 64).
  try {
    (void)cal::parameterRegistry(robot, options.model, options.groups);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--fit: ") + e.what());
  }
  std::printf("Dataset %s: %zu rows (%d train, %d held out%s)\n", data.source.c_str(),
              data.rows.size(), data.count(cal::Split::kTrain),
              data.count(cal::Split::kValidation) + data.count(cal::Split::kTest),
              data.has_split ? "" : "; split by contiguous blocks");
  const cal::ModelScore before = cal::evaluateModel(robot, data, options.model, options.predict);
  printScores("uncalibrated", before);
  cal::FitProgress progress;
  if (!args.quiet)
    progress = [](const std::string& line) { std::fprintf(stderr, "  %s\n", line.c_str()); };
  const cal::FitReport report = cal::calibrate(robot, data, options, progress);
  const cal::ModelScore after =
      cal::evaluateModel(report.calibrated, data, options.model, options.predict);
  std::printf("Fit (%s, %d parameters, %d rows, %d starts, %d iterations, %.1f s): %s\n",
              args.model.c_str(), static_cast<int>(report.estimates.size()), report.rows_fitted,
              report.starts_run, report.iterations, report.seconds, report.message.c_str());
  std::printf("  %-44s %12s %12s %12s\n", "parameter", "initial", "fitted", "std error");
  for (const cal::ParameterEstimate& e : report.estimates) {
    char se[32];
    if (e.determined)
      std::snprintf(se, sizeof se, "%.3g", e.std_error);
    else
      std::snprintf(se, sizeof se, "undetermined");
    std::printf("  %-44s %12.4f %12.4f %12s %s%s\n",
                (e.parameter.name + (e.parameter.unit.empty() ? "" : " (" + e.parameter.unit + ")"))
                    .c_str(),
                e.initial, e.value, se, e.parameter.unit.c_str(), e.at_bound ? "  AT BOUND" : "");
  }
  for (const cal::Correlation& c : report.correlations) {
    std::printf("  correlated: %s and %s (rho %.3f)\n", c.a.c_str(), c.b.c_str(), c.rho);
  }
  for (const std::string& u : report.undetermined) std::printf("  undetermined: %s\n", u.c_str());
  for (const std::string& n : report.notes) std::printf("  note: %s\n", n.c_str());
  printScores("calibrated", after);
  if (!args.json_path.empty()) {
    nlohmann::json j;
    j["converged"] = report.converged;
    j["message"] = report.message;
    j["model"] = args.model;
    j["rows_fitted"] = report.rows_fitted;
    j["rows_left_out"] = report.rows_left_out;
    j["seconds"] = report.seconds;
    j["iterations"] = report.iterations;
    nlohmann::json params = nlohmann::json::array();
    for (const cal::ParameterEstimate& e : report.estimates) {
      params.push_back(
          {{"name", e.parameter.name},
           {"group", e.parameter.group},
           {"unit", e.parameter.unit},
           {"initial", e.initial},
           {"value", e.value},
           {"std_error", e.determined ? nlohmann::json(e.std_error) : nlohmann::json(nullptr)},
           {"determined", e.determined},
           {"at_bound", e.at_bound}});
    }
    j["parameters"] = params;
    nlohmann::json corr = nlohmann::json::array();
    for (const cal::Correlation& c : report.correlations)
      corr.push_back({{"a", c.a}, {"b", c.b}, {"rho", c.rho}});
    j["correlations"] = corr;
    j["undetermined"] = report.undetermined;
    j["notes"] = report.notes;
    j["before"] = cal::scoresJson(robot, data, {before})["models"][0]["sets"];
    j["after"] = cal::scoresJson(report.calibrated, data, {after})["models"][0]["sets"];
    std::ofstream out(args.json_path);
    out << j.dump(2) << "\n";
    if (!out) throw std::runtime_error(args.json_path + ": cannot write");
  }
  if (!report.converged) {
    std::fprintf(stderr, "endo: calibrate: the fit did not converge (%s); nothing written\n",
                 report.message.c_str());
    throw CLI::RuntimeError(kExitFailed);
  }
  if (args.out_path.empty()) return;
  std::ifstream in(robot_file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  cal::CalibrationStamp stamp;
  stamp.dataset = std::filesystem::path(data.source).filename().string();
  stamp.date = today();
  stamp.model = args.model;
  stamp.train_rmse_mm = setRmse(after, "train");
  stamp.heldout_rmse_mm = setRmse(after, "heldout");
  const std::string written =
      cal::writeCalibratedRobotText(text.str(), report.calibrated, report.estimates, stamp);
  std::ofstream out(args.out_path, std::ios::binary);
  out << written;
  if (!out) throw std::runtime_error(args.out_path + ": cannot write");
  out.close();
  std::printf("calibrated robot file  %s\n", args.out_path.c_str());
  try {
    (void)host::loadRobotDescription(args.out_path);
  } catch (const host::DescriptionError& e) {
    std::printf("warning: this build's robot-file reader does not load it yet: %s\n", e.what());
  }
}

}  // namespace

void addCalibrateCommand(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate", "Fit model parameters to a dataset and write the calibrated robot file");
  cmd->add_option("dataset", args->dataset, "Dataset CSV (docs/calibration.md)")->required();
  cmd->add_option("--robot", args->robot_path,
                  "Robot description file (default: robots/endo.toml)");
  cmd->add_option("--mapping", args->mapping, "TOML mapping file for a CSV of another layout");
  cmd->add_option(
         "--fit", args->fit,
         "Parameter groups, comma-separated: zeros, angles, radii, compliance, stiffness, torsion, "
         "friction, base, marker, gravity")
      ->capture_default_str();
  cmd->add_option("--model", args->model, "cc, pcc or cosserat (cosserat: a cc fit first)")
      ->check(CLI::IsMember({"cc", "pcc", "cosserat"}))
      ->capture_default_str();
  cmd->add_option("--out", args->out_path, "Write the calibrated robot file here");
  cmd->add_option("--json", args->json_path, "Write the fit report as JSON");
  cmd->add_option("--loss", args->loss, "Robust loss: huber, cauchy, soft_l1, none")
      ->check(CLI::IsMember({"huber", "cauchy", "soft_l1", "none"}))
      ->capture_default_str();
  cmd->add_option("--loss-scale", args->loss_scale_mm,
                  "Robust loss scale, mm (0: 1 % of the robot's length)");
  cmd->add_option("--starts", args->starts, "Multi-start count")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--max-iterations", args->max_iterations, "Solver iterations per start")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd->add_option("--max-rows", args->max_rows,
                  "Fit on at most N training rows, evenly spaced (0: all)");
  cmd->add_option("--cosserat-rows", args->cosserat_rows, "Rows for the Cosserat stage")
      ->capture_default_str();
  cmd->add_flag("--no-first-step", args->no_first_step,
                "Skip the geometric first step from single-tendon pulls");
  cmd->add_flag("--no-gravity", args->no_gravity, "Cosserat without gravity");
  cmd->add_flag("--quiet", args->quiet, "No progress output");
  cmd->callback([args] { runCalibrate(*args); });
}

}  // namespace endo::tool
