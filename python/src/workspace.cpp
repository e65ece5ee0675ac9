// The paper's workspace exploration from Python (workspace.hpp): the motions, the model's tip
// for each, the statistics `endo workspace` prints, and its CSV.
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <limits>

#include "bindings.hpp"
#include "endo/core/angles.h"

namespace endo::python {

namespace {

/// An exploration's kept samples and statistics (endo.Workspace).
struct Workspace {
  RobotDescription robot;
  std::vector<host::WorkspaceSample> samples;
  host::WorkspaceStats stats;
  std::string model, mapping;
};

template <typename T, typename Get>
py::array_t<T> perSample(const Workspace& w, std::initializer_list<py::ssize_t> tail, Get get) {
  std::vector<py::ssize_t> shape{py::ssize_t(w.samples.size())};
  shape.insert(shape.end(), tail.begin(), tail.end());
  py::array_t<T> out(shape);
  T* p = out.mutable_data();
  for (const host::WorkspaceSample& s : w.samples) get(s, p);
  return out;
}

void put3(const Eigen::Vector3d& v, double*& p) {
  for (int i = 0; i < 3; ++i) *p++ = v(i);
}

py::dict statsDict(const host::WorkspaceStats& s) {
  py::dict d;
  d["composed"] = s.composed;
  d["reached"] = s.reached;
  d["skipped_below_base"] = s.skipped_below_base;
  d["clamped_motions"] = s.clamped_motions;
  d["failed_solves"] = s.failed_solves;
  d["first_failure"] = s.first_failure;
  d["mean_deviation_from_cc_mm"] = s.mean_deviation_from_cc_mm;
  d["max_deviation_from_cc_mm"] = s.max_deviation_from_cc_mm;
  d["min_mm"] = vectorArray(s.min_mm);
  d["max_mm"] = vectorArray(s.max_mm);
  d["max_reach_mm"] = s.max_reach_mm;
  d["min_reach_mm"] = s.min_reach_mm;
  d["max_radial_mm"] = s.max_radial_mm;
  d["hull_volume_mm3"] = s.hull_volume_mm3;
  d["spine_length_mm"] = s.spine_length_mm;
  return d;
}

host::ExplorationOptions explorationOptions(const RobotDescription& r, int directions, int bends,
                                            const py::object& mapping, const std::string& model,
                                            const py::object& gravity) {
  if (directions < 1 || bends < 1) throw py::value_error("directions and bends must be >= 1");
  host::ExplorationOptions o;
  o.directions = directions;
  o.bends = bends;
  o.mapping = readMapping(r, mapping);
  o.model = readModel(model);
  if (!gravity.is_none()) o.cosserat.gravity_mps2 = readVector3(gravity, "gravity_mps2");
  return o;
}

}  // namespace

void bindWorkspace(py::module_& m) {
  py::class_<Workspace>(m, "Workspace",
                        "The motions of the paper's exploration a model keeps (above the base "
                        "plane; for Cosserat, solved), as arrays with one row per motion.")
      .def_readonly("model", &Workspace::model)
      .def_readonly("mapping", &Workspace::mapping)
      .def_property_readonly(
          "stats", [](const Workspace& w) { return statsDict(w.stats); },
          "what `endo workspace` prints: counts, extent, reach, hull volume")
      .def_property_readonly(
          "index",
          [](const Workspace& w) {
            return perSample<int64_t>(w, {}, [](const auto& s, int64_t*& p) { *p++ = s.index; });
          },
          "position of each kept motion in the exploration sequence")
      .def_property_readonly("theta1_deg",
                             [](const Workspace& w) {
                               const int n = w.robot.segmentCount();
                               return perSample<double>(w, {n}, [n](const auto& s, double*& p) {
                                 for (int i = 0; i < n; ++i)
                                   *p++ = s.pose.theta1_rad[i] * kDegPerRad;
                               });
                             })
      .def_property_readonly("theta2_deg",
                             [](const Workspace& w) {
                               const int n = w.robot.segmentCount();
                               return perSample<double>(w, {n}, [n](const auto& s, double*& p) {
                                 for (int i = 0; i < n; ++i)
                                   *p++ = s.pose.theta2_rad[i] * kDegPerRad;
                               });
                             })
      .def_property_readonly(
          "tip_mm",
          [](const Workspace& w) {
            return perSample<double>(w, {3}, [](const auto& s, double*& p) { put3(s.tip_mm, p); });
          },
          "(n, 3) tip predicted by the model")
      .def_property_readonly("tip_axis",
                             [](const Workspace& w) {
                               return perSample<double>(
                                   w, {3}, [](const auto& s, double*& p) { put3(s.tip_axis, p); });
                             })
      .def_property_readonly(
          "cc_tip_mm",
          [](const Workspace& w) {
            return perSample<double>(w, {3},
                                     [](const auto& s, double*& p) { put3(s.cc_tip_mm, p); });
          },
          "(n, 3) commanded (constant-curvature) tip")
      .def_property_readonly(
          "min_z_mm",
          [](const Workspace& w) {
            return perSample<double>(w, {}, [](const auto& s, double*& p) { *p++ = s.min_z_mm; });
          },
          "lowest commanded backbone point")
      .def_property_readonly(
          "clamped",
          [](const Workspace& w) {
            return perSample<int32_t>(
                w, {}, [](const auto& s, int32_t*& p) { *p++ = s.servos.clamped_count; });
          },
          "servos a limit clamped in each motion")
      .def_property_readonly(
          "servo_deg",
          [](const Workspace& w) {
            const RobotConfig& r = w.robot.core;
            const int width = maxTendons(r);
            return perSample<double>(w, {r.segment_count, width}, [&](const auto& s, double*& p) {
              for (int i = 0; i < r.segment_count; ++i)
                for (int k = 0; k < width; ++k)
                  *p++ = k < r.segments[i].tendon_count ? s.servos.servo[i][k].angle_deg
                                                        : std::numeric_limits<double>::quiet_NaN();
            });
          },
          "(n, segments, tendons) servo angles the mapping commands")
      .def_property_readonly(
          "iterations",
          [](const Workspace& w) {
            return perSample<int32_t>(w, {},
                                      [](const auto& s, int32_t*& p) { *p++ = s.iterations; });
          },
          "Cosserat Newton iterations per motion (0 otherwise)")
      .def(
          "write_csv",
          [](const Workspace& w, const std::filesystem::path& path) {
            host::writeWorkspaceCsv(w.robot.core, w.samples, path.string());
          },
          py::arg("path"), "Writes workspace.csv as `endo workspace` does.")
      .def("__len__", [](const Workspace& w) { return w.samples.size(); })
      .def("__repr__", [](const Workspace& w) {
        return "<endo.Workspace " + w.model + "/" + w.mapping + ": " +
               std::to_string(w.stats.reached) + " of " + std::to_string(w.stats.composed) +
               " motions>";
      });

  py::class_<RobotDescription> robot =
      py::reinterpret_borrow<py::class_<RobotDescription>>(m.attr("Robot"));
  robot.def(
      "explore_workspace",
      [](const RobotDescription& r, const std::string& model, const py::object& mapping,
         int directions, int bends, const py::object& gravity) {
        Workspace w;
        w.robot = r;
        const host::ExplorationOptions o =
            explorationOptions(r, directions, bends, mapping, model, gravity);
        w.model = host::shapeModelName(o.model);
        w.mapping = mappingName(o.mapping);
        {
          py::gil_scoped_release release;
          host::WorkspaceStats counted;
          w.samples = host::exploreWorkspace(r, o, &counted);
          w.stats = host::summarize(r, w.samples, host::explorationSize(r.core, o), counted);
        }
        return w;
      },
      py::kw_only(), py::arg("model") = "cc", py::arg("mapping") = py::none(),
      py::arg("directions") = 4, py::arg("bends") = 3, py::arg("gravity_mps2") = py::none(),
      "The paper's workspace exploration (README 'Workspace protocol'): every segment through "
      "`directions` theta1 values times `bends` theta2 values (4 x 3: 1728 motions on ENDO), "
      "nested base first; motions whose commanded spine crosses the base plane are skipped. "
      "model 'cc', 'pcc' or 'cosserat' (gravity on, warm-started along the sequence; "
      "gravity_mps2 overrides it). Runs without the GIL. Returns an endo.Workspace.");
  robot.def(
      "exploration_poses",
      [](const RobotDescription& r, int directions, int bends) {
        host::ExplorationOptions o;
        if (directions < 1 || bends < 1) throw py::value_error("directions and bends must be >= 1");
        o.directions = directions;
        o.bends = bends;
        const long n = host::explorationSize(r.core, o);
        const int s = r.segmentCount();
        py::array_t<double> t1({py::ssize_t(n), py::ssize_t(s)}),
            t2({py::ssize_t(n), py::ssize_t(s)});
        double* p1 = t1.mutable_data();
        double* p2 = t2.mutable_data();
        for (long c = 0; c < n; ++c) {
          const Pose pose = host::explorationPose(r.core, o, c);
          for (int i = 0; i < s; ++i) {
            *p1++ = pose.theta1_rad[i] * kDegPerRad;
            *p2++ = pose.theta2_rad[i] * kDegPerRad;
          }
        }
        return py::make_tuple(t1, t2);
      },
      py::kw_only(), py::arg("directions") = 4, py::arg("bends") = 3,
      "Every motion the exploration composes, in order: (theta1_deg, theta2_deg), each of "
      "shape (motions, segments).");
}

}  // namespace endo::python
