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
#include "endo/host/mechanics/tip_predictor.hpp"

namespace endo::tool {

namespace {
namespace mechanics = host::mechanics;

struct PredictArgs {
  std::string robot_path;
  std::string model = "cosserat";
  std::string mapping;
  std::string in_path;
  std::string out_path;
  bool no_gravity = false;
};

// One CSV cell with where it starts (1-based line and column, for messages).
struct Cell {
  std::string text;
  int column = 1;
};

std::vector<Cell> splitCsvLine(const std::string& line) {
  std::vector<Cell> cells;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    std::string text =
        line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    // Trim spaces and a trailing carriage return (files written on Windows).
    const size_t a = text.find_first_not_of(" \t\r");
    const size_t b = text.find_last_not_of(" \t\r");
    cells.push_back(
        {a == std::string::npos ? "" : text.substr(a, b - a + 1), static_cast<int>(start) + 1});
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return cells;
}

[[noreturn]] void csvError(const std::string& path, int line, int column, const std::string& what) {
  throw std::runtime_error(path + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " +
                           what);
}

// Which column holds each command value: displacements per tendon, or theta1/theta2 per
// segment, named as in the calibration dataset format (pull_mm_S_K, theta1_deg_S: S and K
// from 1, as that format counts them), so a recording can be fed to `endo predict` unchanged.
struct Layout {
  bool displacement = true;
  std::vector<std::vector<int>> disp;  // [segment][tendon] -> column index
  std::vector<int> theta1, theta2;     // [segment] -> column index
};

std::string dispName(int segment, int tendon) {
  return "pull_mm_" + std::to_string(segment + 1) + "_" + std::to_string(tendon + 1);
}

Layout readHeader(const host::RobotDescription& robot, const std::vector<Cell>& header,
                  const std::string& path) {
  std::map<std::string, int> index;
  for (size_t c = 0; c < header.size(); ++c) {
    if (!index.emplace(header[c].text, static_cast<int>(c)).second && !header[c].text.empty()) {
      csvError(path, 1, header[c].column, "column \"" + header[c].text + "\" appears twice");
    }
  }
  Layout layout;
  const int n = robot.segmentCount();
  layout.displacement = index.count(dispName(0, 0)) > 0;
  std::string missing;
  for (int i = 0; i < n; ++i) {
    if (layout.displacement) {
      layout.disp.emplace_back();
      for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) {
        auto it = index.find(dispName(i, k));
        if (it == index.end()) missing += (missing.empty() ? "" : ", ") + dispName(i, k);
        layout.disp.back().push_back(it == index.end() ? -1 : it->second);
      }
    } else {
      for (const char* which : {"theta1", "theta2"}) {
        const std::string name = std::string(which) + "_deg_" + std::to_string(i + 1);
        auto it = index.find(name);
        if (it == index.end()) missing += (missing.empty() ? "" : ", ") + name;
        (which[5] == '1' ? layout.theta1 : layout.theta2)
            .push_back(it == index.end() ? -1 : it->second);
      }
    }
  }
  if (!missing.empty()) {
    csvError(path, 1, 1,
             "missing column(s) " + missing +
                 " (give pull_mm_S_K for every tendon, or theta1_deg_S and "
                 "theta2_deg_S for every segment, as the calibration dataset format, "
                 "calibration/dataset.hpp)");
  }
  return layout;
}

double cellNumber(const std::vector<Cell>& cells, int column, const std::vector<Cell>& header,
                  const std::string& path, int line) {
  if (column >= static_cast<int>(cells.size())) {
    csvError(path, line, 1,
             "row has " + std::to_string(cells.size()) + " columns, the header " +
                 std::to_string(header.size()));
  }
  const Cell& cell = cells[column];
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(cell.text.c_str(), &end);
  if (cell.text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(value)) {
    csvError(path, line, cell.column,
             "column " + header[column].text + ": not a finite number (\"" + cell.text + "\")");
  }
  return value;
}

void runPredict(const PredictArgs& args) {
  const host::RobotDescription robot = loadRobot(args.robot_path);
  const host::ShapeModel model = parseShapeModel(args.model);
  const Mapping mapping = parseMapping(args.mapping.empty() ? robot.default_mapping : args.mapping);
  std::ifstream in(args.in_path);
  if (!in) throw UsageError(args.in_path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) csvError(args.in_path, 1, 1, "empty file (a header row is needed)");
  const std::vector<Cell> header = splitCsvLine(line);
  const Layout layout = readHeader(robot, header, args.in_path);

  // Read every row before predicting: a partly bad file yields no predictions.
  std::vector<std::vector<double>> rows;
  std::vector<int> row_lines;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<Cell> cells = splitCsvLine(line);
    std::vector<double> values;
    if (layout.displacement) {
      for (const auto& seg : layout.disp)
        for (int c : seg) values.push_back(cellNumber(cells, c, header, args.in_path, number));
    } else {
      for (size_t i = 0; i < layout.theta1.size(); ++i) {
        values.push_back(cellNumber(cells, layout.theta1[i], header, args.in_path, number));
        values.push_back(cellNumber(cells, layout.theta2[i], header, args.in_path, number));
      }
    }
    rows.push_back(values);
    row_lines.push_back(number);
  }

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
  for (size_t r = 0; r < rows.size(); ++r) {
    mechanics::TipPrediction p;
    if (layout.displacement) {
      mechanics::TendonValues q;
      int n = 0;
      for (int i = 0; i < robot.segmentCount(); ++i)
        for (int k = 0; k < robot.core.segments[i].tendon_count; ++k) q(i, k) = rows[r][n++];
      p = predictor.predictFromDisplacements(q);
    } else {
      Pose pose = straightPose();
      for (int i = 0; i < robot.segmentCount(); ++i) {
        pose.theta1_rad[i] = static_cast<float>(rows[r][2 * i] * kRadPerDeg);
        pose.theta2_rad[i] = static_cast<float>(rows[r][2 * i + 1] * kRadPerDeg);
      }
      p = predictor.predictFromPose(pose, mapping);
    }
    out << r + 1 << "," << row_lines[r] << "," << mechanics::solveStatusName(p.status);
    if (p.ok()) {
      const Eigen::Vector3d t = p.tip.translation(), z = p.tip.linear().col(2);
      const Eigen::Vector3d m = mechanics::trackerPoint(robot, p.tip);
      out << "," << t.x() << "," << t.y() << "," << t.z() << "," << z.x() << "," << z.y() << ","
          << z.z() << "," << m.x() << "," << m.y() << "," << m.z() << "," << p.residual << ","
          << p.iterations << "\n";
    } else {
      ++failures;
      std::fprintf(stderr, "endo: predict: %s:%d: %s: %s\n", args.in_path.c_str(), row_lines[r],
                   mechanics::solveStatusName(p.status), p.message.c_str());
      out << ",,,,,,,,,,," << p.iterations << "\n";
    }
  }
  if (!out) throw std::runtime_error(args.out_path + ": write failed");
  std::fprintf(stderr, "endo: predict: %zu rows, model %s, %d failed -> %s\n", rows.size(),
               args.model.c_str(), failures, args.out_path.c_str());
  if (failures > 0) {
    throw std::runtime_error(std::to_string(failures) + " of " + std::to_string(rows.size()) +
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
         "Commands CSV (the dataset format's column names): a header, then per row pull_mm_S_K for "
         "every tendon (mm, + = pulled in) or theta1_deg_S and theta2_deg_S for every "
         "segment; other columns are ignored")
      ->required();
  cmd->add_option("--out", args->out_path, "Predictions CSV to write (columns: see README)")
      ->required();
  cmd->add_flag("--no-gravity", args->no_gravity, "Cosserat: no gravity");
  cmd->callback([args] { runPredict(*args); });
}

}  // namespace endo::tool
