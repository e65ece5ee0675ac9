// Scoring predictions against measured tips (evaluation.hpp).
#include "endo/host/calibration/evaluation.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

namespace endo::host::calibration {

ErrorStats errorStats(std::vector<double> e) {
  ErrorStats s;
  s.count = static_cast<int>(e.size());
  if (e.empty()) return s;
  std::sort(e.begin(), e.end());
  double sum = 0, sum2 = 0;
  for (double v : e) {
    sum += v;
    sum2 += v * v;
  }
  const double n = static_cast<double>(e.size());
  s.mean_mm = sum / n;
  s.rmse_mm = std::sqrt(sum2 / n);
  // Percentiles by linear interpolation between order statistics.
  auto pct = [&](double q) {
    const double pos = q * (n - 1);
    const size_t lo = static_cast<size_t>(std::floor(pos));
    const size_t hi = std::min(lo + 1, e.size() - 1);
    return e[lo] + (pos - static_cast<double>(lo)) * (e[hi] - e[lo]);
  };
  s.median_mm = pct(0.5);
  s.p95_mm = pct(0.95);
  s.max_mm = e.back();
  return s;
}

RigidTransform fitRigid(const std::vector<Eigen::Vector3d>& from,
                        const std::vector<Eigen::Vector3d>& to) {
  RigidTransform t;
  const size_t n = std::min(from.size(), to.size());
  if (n == 0) return t;
  Eigen::Vector3d cf = Eigen::Vector3d::Zero(), ct = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    cf += from[i];
    ct += to[i];
  }
  cf /= static_cast<double>(n);
  ct /= static_cast<double>(n);
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) h += (from[i] - cf) * (to[i] - ct).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d& sv = svd.singularValues();
  // Points on a line (or fewer than 3) leave the rotation undetermined: translation only.
  if (n >= 3 && sv(1) > 1e-9 * std::max(1.0, sv(0))) {
    Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
    if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) d(2, 2) = -1;
    t.rotation = svd.matrixV() * d * svd.matrixU().transpose();
  }
  t.translation = ct - t.rotation * cf;
  return t;
}

const SetScore* ModelScore::set(const std::string& name) const {
  for (const SetScore& s : sets)
    if (s.name == name) return &s;
  return nullptr;
}

ModelScore scorePredictions(const RobotDescription& robot, const Dataset& data, ShapeModel model,
                            std::vector<TipPrediction> predictions) {
  ModelScore score;
  score.model = model;
  score.robot_length_mm = robot.spineLength_mm();
  score.predictions = std::move(predictions);
  const auto& pred = score.predictions;
  // Registration on the training rows that were predicted (all rows if fewer than 3).
  std::vector<Eigen::Vector3d> from, to, from_all, to_all;
  for (size_t i = 0; i < data.rows.size(); ++i) {
    if (!pred[i].ok) continue;
    from_all.push_back(pred[i].point_mm);
    to_all.push_back(data.rows[i].tip_mm);
    if (data.rows[i].split == Split::kTrain) {
      from.push_back(pred[i].point_mm);
      to.push_back(data.rows[i].tip_mm);
    }
  }
  score.registration = from.size() >= 3 ? fitRigid(from, to) : fitRigid(from_all, to_all);

  auto scoreSet = [&](const std::string& name, auto&& member) {
    SetScore s;
    s.name = name;
    std::vector<size_t> idx;
    for (size_t i = 0; i < data.rows.size(); ++i) {
      if (!member(data.rows[i])) continue;
      ++s.rows;
      if (pred[i].ok) {
        idx.push_back(i);
      } else {
        ++s.failed;
      }
    }
    if (s.rows == 0) return;
    for (size_t i : idx) s.mean_offset_mm += data.rows[i].tip_mm - pred[i].point_mm;
    if (!idx.empty()) s.mean_offset_mm /= static_cast<double>(idx.size());
    std::vector<double> raw, offset, rigid;
    for (size_t i : idx) {
      const Eigen::Vector3d e = data.rows[i].tip_mm - pred[i].point_mm;
      raw.push_back(e.norm());
      offset.push_back((e - s.mean_offset_mm).norm());
      rigid.push_back((data.rows[i].tip_mm - score.registration.apply(pred[i].point_mm)).norm());
    }
    s.raw = errorStats(raw);
    s.offset = errorStats(offset);
    s.rigid = errorStats(rigid);
    score.sets.push_back(s);
  };
  scoreSet("all", [](const Sample&) { return true; });
  for (Split split : {Split::kTrain, Split::kValidation, Split::kTest}) {
    scoreSet(splitName(split), [split](const Sample& r) { return r.split == split; });
  }
  scoreSet("heldout", [](const Sample& r) { return r.split != Split::kTrain; });
  std::set<std::string> labels;
  for (const Sample& r : data.rows)
    if (!r.label.empty()) labels.insert(r.label);
  for (const std::string& label : labels) {
    scoreSet("label:" + label, [&label](const Sample& r) { return r.label == label; });
  }
  return score;
}

ModelScore evaluateModel(const RobotDescription& robot, const Dataset& data, ShapeModel model,
                         const PredictOptions& options, const RowProgress& progress) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<TipPrediction> pred =
      predictTips(robot, model, commandDisplacements(robot, data), options, progress);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ModelScore score = scorePredictions(robot, data, model, std::move(pred));
  score.seconds = seconds;
  return score;
}

namespace {

nlohmann::json statsJson(const ErrorStats& s, double length_mm) {
  auto pct = [&](double v) { return length_mm > 0 ? 100.0 * v / length_mm : 0.0; };
  return {{"count", s.count},
          {"rmse_mm", s.rmse_mm},
          {"mean_mm", s.mean_mm},
          {"median_mm", s.median_mm},
          {"p95_mm", s.p95_mm},
          {"max_mm", s.max_mm},
          {"rmse_pct_length", pct(s.rmse_mm)},
          {"median_pct_length", pct(s.median_mm)},
          {"p95_pct_length", pct(s.p95_mm)},
          {"max_pct_length", pct(s.max_mm)}};
}

}  // namespace

nlohmann::json scoresJson(const RobotDescription& robot, const Dataset& data,
                          const std::vector<ModelScore>& scores) {
  nlohmann::json out;
  out["robot"] = robot.name;
  out["robot_file"] = robot.source_path;
  out["dataset"] = data.source;
  out["rows"] = data.rows.size();
  out["robot_length_mm"] = robot.spineLength_mm();
  out["split_source"] =
      data.has_split ? "split column" : "contiguous blocks 4 and 9 of 10 are test";
  nlohmann::json models = nlohmann::json::array();
  for (const ModelScore& m : scores) {
    nlohmann::json jm;
    jm["model"] = shapeModelName(m.model);
    jm["seconds"] = m.seconds;
    jm["rows_per_second"] =
        m.seconds > 0 ? static_cast<double>(m.predictions.size()) / m.seconds : 0.0;
    const Eigen::Vector3d t = m.registration.translation;
    jm["registration"] = {{"rotation_deg",
                           {rotationVector_deg(m.registration.rotation).x(),
                            rotationVector_deg(m.registration.rotation).y(),
                            rotationVector_deg(m.registration.rotation).z()}},
                          {"translation_mm", {t.x(), t.y(), t.z()}}};
    nlohmann::json sets = nlohmann::json::object();
    for (const SetScore& s : m.sets) {
      sets[s.name] = {
          {"rows", s.rows},
          {"failed", s.failed},
          {"mean_offset_mm", {s.mean_offset_mm.x(), s.mean_offset_mm.y(), s.mean_offset_mm.z()}},
          {"raw", statsJson(s.raw, m.robot_length_mm)},
          {"offset", statsJson(s.offset, m.robot_length_mm)},
          {"rigid", statsJson(s.rigid, m.robot_length_mm)}};
    }
    jm["sets"] = sets;
    nlohmann::json failures = nlohmann::json::array();
    for (size_t i = 0; i < m.predictions.size(); ++i) {
      if (!m.predictions[i].ok) {
        failures.push_back(
            {{"row", i + 1}, {"line", data.rows[i].line}, {"message", m.predictions[i].message}});
      }
    }
    jm["failures"] = failures;
    models.push_back(jm);
  }
  out["models"] = models;
  return out;
}

std::string scoresText(const std::vector<ModelScore>& scores) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "%-9s %-14s %6s %6s  %-28s %-28s %-28s\n", "model", "set",
                "rows", "failed", "raw RMSE/median/p95/max mm", "offset-removed RMSE (% len)",
                "rigid (train fit) RMSE (% len)");
  out << line;
  for (const ModelScore& m : scores) {
    for (const SetScore& s : m.sets) {
      char raw[64], off[64], rig[64];
      std::snprintf(raw, sizeof raw, "%.2f/%.2f/%.2f/%.2f", s.raw.rmse_mm, s.raw.median_mm,
                    s.raw.p95_mm, s.raw.max_mm);
      std::snprintf(off, sizeof off, "%.2f (%.2f %%)", s.offset.rmse_mm,
                    100 * s.offset.rmse_mm / m.robot_length_mm);
      std::snprintf(rig, sizeof rig, "%.2f (%.2f %%)", s.rigid.rmse_mm,
                    100 * s.rigid.rmse_mm / m.robot_length_mm);
      std::snprintf(line, sizeof line, "%-9s %-14s %6d %6d  %-28s %-28s %-28s\n",
                    shapeModelName(m.model), s.name.c_str(), s.rows, s.failed, raw, off, rig);
      out << line;
    }
  }
  return out.str();
}

}  // namespace endo::host::calibration
