// Calibration from Python (host/include/endo/host/calibration): datasets with FILE:LINE:COL
// errors, the tip predictions and scores `endo evaluate` prints, and the fit `endo calibrate`
// runs, with the calibrated robot file text.
#include <pybind11/stl/filesystem.h>

#include <filesystem>

#include "bindings.hpp"
#include "endo/host/calibration/dataset.hpp"
#include "endo/host/calibration/evaluation.hpp"
#include "endo/host/calibration/fit.hpp"
#include "endo/host/calibration/prediction.hpp"
#include "endo/host/calibration/robot_writer.hpp"

namespace endo::python {

namespace {

namespace cal = host::calibration;

/// nlohmann::json -> Python objects, through the json module (the summaries are small).
py::object toPython(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

py::dict predictionsDict(const std::vector<cal::TipPrediction>& predictions) {
  const py::ssize_t n = py::ssize_t(predictions.size());
  py::array_t<bool> ok(n);
  py::array_t<double> point({n, py::ssize_t(3)}), axis({n, py::ssize_t(3)});
  py::list messages;
  for (py::ssize_t i = 0; i < n; ++i) {
    const cal::TipPrediction& p = predictions[size_t(i)];
    ok.mutable_at(i) = p.ok;
    for (int j = 0; j < 3; ++j) {
      point.mutable_at(i, j) = p.ok ? p.point_mm(j) : std::nan("");
      axis.mutable_at(i, j) = p.ok ? p.axis(j) : std::nan("");
    }
    messages.append(p.message);
  }
  py::dict d;
  d["ok"] = ok;
  d["point_mm"] = point;
  d["axis"] = axis;
  d["message"] = messages;
  return d;
}

cal::PredictOptions predictOptions(bool gravity) {
  cal::PredictOptions o;
  o.gravity = gravity;
  return o;
}

std::vector<host::ShapeModel> readModels(const py::object& models) {
  std::vector<std::string> names;
  if (py::isinstance<py::str>(models)) {
    const std::string s = models.cast<std::string>();
    if (s == "all")
      names = {"cc", "pcc", "cosserat"};
    else
      names = {s};
  } else {
    names = models.cast<std::vector<std::string>>();
  }
  std::vector<host::ShapeModel> out;
  out.reserve(names.size());
  for (const std::string& n : names) out.push_back(readModel(n));
  if (out.empty()) throw py::value_error("give at least one model");
  return out;
}

}  // namespace

void bindCalibration(py::module_& m) {
  py::class_<cal::Dataset>(m, "Dataset",
                           "A calibration dataset: commands sent to a robot and the tips measured "
                           "for them (docs/calibration.md). Errors raise endo.DatasetError with "
                           "'FILE:LINE:COL: what is wrong'.")
      .def_static(
          "read",
          [](const std::filesystem::path& path, const RobotDescription& robot,
             const py::object& mapping, bool require_tip) {
            if (!mapping.is_none())
              return cal::readMappedDataset(
                  path.string(), py::cast<std::filesystem::path>(mapping).string(), robot);
            return cal::readDataset(path.string(), robot, require_tip);
          },
          py::arg("path"), py::arg("robot"), py::arg("mapping") = py::none(),
          py::arg("require_tip") = true,
          "Reads the toolkit's CSV layout, or another layout through a TOML mapping file, "
          "checked against the robot.")
      .def_static("parse", &cal::parseDataset, py::arg("text"), py::arg("path"), py::arg("robot"),
                  py::arg("require_tip") = true, "Same as read(), from text.")
      .def_readonly("source", &cal::Dataset::source)
      .def_property_readonly(
          "kind", [](const cal::Dataset& d) { return cal::commandKindName(d.kind); },
          "'pose', 'servo' or 'displacement'")
      .def_readonly("has_time", &cal::Dataset::has_time)
      .def_readonly("has_split", &cal::Dataset::has_split)
      .def_readonly("has_tip", &cal::Dataset::has_tip)
      .def("__len__", [](const cal::Dataset& d) { return d.rows.size(); })
      .def_property_readonly(
          "command",
          [](const cal::Dataset& d) {
            const py::ssize_t n = py::ssize_t(d.rows.size());
            const py::ssize_t w = n ? py::ssize_t(d.rows[0].command.size()) : 0;
            py::array_t<double> out({n, w});
            for (py::ssize_t i = 0; i < n; ++i)
              for (py::ssize_t j = 0; j < w; ++j)
                out.mutable_at(i, j) = d.rows[size_t(i)].command[size_t(j)];
            return out;
          },
          "(rows, values) commands: theta1, theta2 per segment (deg) for 'pose', one value per "
          "tendon otherwise")
      .def_property_readonly(
          "tip_mm",
          [](const cal::Dataset& d) {
            py::array_t<double> out({py::ssize_t(d.rows.size()), py::ssize_t(3)});
            for (size_t i = 0; i < d.rows.size(); ++i)
              for (int j = 0; j < 3; ++j) out.mutable_at(i, j) = d.rows[i].tip_mm(j);
            return out;
          },
          "(rows, 3) measured tips, tracker frame")
      .def_property_readonly("time_s",
                             [](const cal::Dataset& d) {
                               py::array_t<double> out(py::ssize_t(d.rows.size()));
                               for (size_t i = 0; i < d.rows.size(); ++i)
                                 out.mutable_at(i) = d.rows[i].time_s;
                               return out;
                             })
      .def_property_readonly(
          "split",
          [](const cal::Dataset& d) {
            std::vector<std::string> s;
            for (const cal::Sample& r : d.rows) s.push_back(cal::splitName(r.split));
            return s;
          },
          "'train', 'val' or 'test' per row")
      .def_property_readonly("labels",
                             [](const cal::Dataset& d) {
                               std::vector<std::string> s;
                               for (const cal::Sample& r : d.rows) s.push_back(r.label);
                               return s;
                             })
      .def_property_readonly(
          "lines",
          [](const cal::Dataset& d) {
            std::vector<int> s;
            for (const cal::Sample& r : d.rows) s.push_back(r.line);
            return s;
          },
          "line of the source file of each row (from 1)")
      .def(
          "write",
          [](const cal::Dataset& d, const std::filesystem::path& path) {
            cal::writeDataset(d, path.string());
          },
          py::arg("path"), "Writes the toolkit's own layout.")
      .def("__repr__", [](const cal::Dataset& d) {
        return "<endo.Dataset " + d.source + ": " + std::to_string(d.rows.size()) + " rows of " +
               cal::commandKindName(d.kind) + ">";
      });

  py::class_<cal::FitReport>(m, "FitReport", "Outcome of Robot.calibrate().")
      .def_readonly("converged", &cal::FitReport::converged)
      .def_readonly("message", &cal::FitReport::message)
      .def_property_readonly("model",
                             [](const cal::FitReport& r) { return host::shapeModelName(r.model); })
      .def_property_readonly(
          "estimates",
          [](const cal::FitReport& r) {
            py::list out;
            for (const cal::ParameterEstimate& e : r.estimates) {
              py::dict d;
              d["name"] = e.parameter.name;
              d["group"] = e.parameter.group;
              d["unit"] = e.parameter.unit;
              d["initial"] = e.initial;
              d["value"] = e.value;
              d["std_error"] = e.std_error;
              d["determined"] = e.determined;
              d["at_bound"] = e.at_bound;
              out.append(d);
            }
            return out;
          },
          "one dict per fitted parameter: name, group, unit, initial, value, std_error, "
          "determined, at_bound")
      .def_property_readonly(
          "correlations",
          [](const cal::FitReport& r) {
            py::list out;
            for (const cal::Correlation& c : r.correlations)
              out.append(py::make_tuple(c.a, c.b, c.rho));
            return out;
          },
          "(a, b, rho) pairs with |rho| > 0.95")
      .def_readonly("undetermined", &cal::FitReport::undetermined)
      .def_readonly("notes", &cal::FitReport::notes)
      .def_readonly("rows_fitted", &cal::FitReport::rows_fitted)
      .def_readonly("rows_left_out", &cal::FitReport::rows_left_out)
      .def_readonly("iterations", &cal::FitReport::iterations)
      .def_readonly("starts_run", &cal::FitReport::starts_run)
      .def_readonly("seconds", &cal::FitReport::seconds)
      .def_readonly("cost_initial", &cal::FitReport::cost_initial)
      .def_readonly("cost_final", &cal::FitReport::cost_final)
      .def_readonly("calibrated", &cal::FitReport::calibrated,
                    "the input robot with the fitted values (an endo.Robot)")
      .def(
          "robot_file_text",
          [](const cal::FitReport& r, const std::string& text, const std::string& dataset,
             const std::string& date, double train_rmse_mm, double heldout_rmse_mm) {
            cal::CalibrationStamp stamp;
            stamp.dataset = dataset;
            stamp.date = date;
            stamp.model = host::shapeModelName(r.model);
            stamp.train_rmse_mm = train_rmse_mm;
            stamp.heldout_rmse_mm = heldout_rmse_mm;
            return cal::writeCalibratedRobotText(text, r.calibrated, r.estimates, stamp);
          },
          py::arg("text"), py::arg("dataset"), py::arg("date"), py::arg("train_rmse_mm"),
          py::arg("heldout_rmse_mm") = -1.0,
          "The robot file `text` with the fitted values written in, each with a comment (as "
          "`endo calibrate --out` writes it).")
      .def("__repr__", [](const cal::FitReport& r) {
        return std::string("<endo.FitReport ") + (r.converged ? "converged" : "not converged") +
               ": " + std::to_string(r.estimates.size()) + " parameters>";
      });

  py::class_<RobotDescription> robot =
      py::reinterpret_borrow<py::class_<RobotDescription>>(m.attr("Robot"));
  robot.def(
      "command_displacements",
      [](const RobotDescription& r, const cal::Dataset& data) {
        const std::vector<mechanics::TendonValues> v = cal::commandDisplacements(r, data);
        const int width = maxTendons(r.core);
        py::array_t<double> out(
            {py::ssize_t(v.size()), py::ssize_t(r.segmentCount()), py::ssize_t(width)});
        for (size_t c = 0; c < v.size(); ++c) {
          const py::array_t<double> t = tendonArray(r.core, v[c]);
          std::copy(t.data(), t.data() + t.size(), out.mutable_data() + c * t.size());
        }
        return out;
      },
      py::arg("dataset"),
      "Tendon displacements (rows, segments, tendons) each row commands: poses through the "
      "robot's mapping and servo limits, servo angles through the pulleys.");
  robot.def(
      "predict_tips",
      [](const RobotDescription& r, const cal::Dataset& data, const std::string& model,
         bool gravity) {
        const host::ShapeModel shape = readModel(model);
        std::vector<cal::TipPrediction> predictions;
        {
          py::gil_scoped_release release;
          predictions = cal::predictTips(r, shape, cal::commandDisplacements(r, data),
                                         predictOptions(gravity));
        }
        return predictionsDict(predictions);
      },
      py::arg("dataset"), py::kw_only(), py::arg("model") = "cc", py::arg("gravity") = true,
      "The measured point (tracker frame) each row's command predicts, rows in order (warm "
      "starts, friction history): a dict of ok (rows,), point_mm and axis (rows, 3), message.");
  robot.def(
      "evaluate",
      [](const RobotDescription& r, const cal::Dataset& data, const py::object& models,
         bool gravity) {
        const std::vector<host::ShapeModel> shapes = readModels(models);
        std::vector<cal::ModelScore> scores;
        {
          py::gil_scoped_release release;
          for (host::ShapeModel s : shapes)
            scores.push_back(cal::evaluateModel(r, data, s, predictOptions(gravity)));
        }
        py::dict out = toPython(cal::scoresJson(r, data, scores));
        py::dict predictions;
        for (const cal::ModelScore& s : scores)
          predictions[host::shapeModelName(s.model)] = predictionsDict(s.predictions);
        out["predictions"] = predictions;
        return out;
      },
      py::arg("dataset"), py::kw_only(), py::arg("models") = "cc", py::arg("gravity") = true,
      "Scores models ('cc', 'pcc', 'cosserat', a list, or 'all') against the measured tips, as "
      "`endo evaluate --json` reports them (RMSE, median, p95, max; raw, offset-removed, "
      "rigidly registered; per split and label), plus every row's prediction.");
  robot.def(
      "calibrate",
      [](const RobotDescription& r, const cal::Dataset& data, const py::object& groups,
         const std::string& model, const std::string& loss, int starts, int max_iterations,
         size_t max_rows, bool gravity, unsigned seed) {
        cal::FitOptions o;
        o.model = readModel(model);
        o.groups = py::isinstance<py::str>(groups) ? cal::parseGroups(groups.cast<std::string>())
                                                   : groups.cast<std::vector<std::string>>();
        o.loss = loss;
        if (starts < 1 || max_iterations < 1)
          throw py::value_error("starts and max_iterations must be at least 1");
        o.starts = starts;
        o.max_iterations = max_iterations;
        o.max_rows = max_rows;
        o.seed = seed;
        o.predict.gravity = gravity;
        try {
          (void)cal::parameterRegistry(r, o.model, o.groups);
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
        py::gil_scoped_release release;
        return cal::calibrate(r, data, o);
      },
      py::arg("dataset"), py::kw_only(), py::arg("groups") = "zeros,base,marker",
      py::arg("model") = "cc", py::arg("loss") = "huber", py::arg("starts") = 3,
      py::arg("max_iterations") = 100, py::arg("max_rows") = 0, py::arg("gravity") = true,
      py::arg("seed") = 1,
      "Fits parameter groups (zeros, angles, radii, compliance, stiffness, torsion, friction, "
      "base, marker, gravity; a list or 'a,b') to the training rows with Ceres, as `endo "
      "calibrate` does, without the GIL. Returns an endo.FitReport (check `converged`).");
}

}  // namespace endo::python
