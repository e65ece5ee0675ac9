// The Cosserat rod from Python (mechanics/cosserat.hpp): solves by tendon tensions or tendon
// displacements (or a configuration through a mapping and the servos, as `endo fk --model
// cosserat` drives it), with gravity and tip loads; warm starts along sequences; and the
// constant-curvature inverse of tendon displacements (mechanics/cc_inverse.hpp).
#include <cmath>

#include "bindings.hpp"
#include "endo/core/actuation.h"
#include "endo/core/angles.h"
#include "endo/host/mechanics/cc_inverse.hpp"

namespace endo::python {

namespace {

namespace mech = mechanics;

/// A Cosserat result with its robot's tendon layout (for the NaN-padded tables).
struct CosseratSolution {
  mech::CosseratResult result;
  RobotConfig robot{};
};

/// Everything solveCosserat takes besides the drive.
struct SolveArgs {
  py::object gravity_mps2, base_rotation, tip_force_N, tip_moment_Nmm;
  int steps_per_gap = 2, max_iterations = 60;
  double moment_tolerance_Nmm = 1e-8, length_tolerance_mm = 1e-8;
  bool record_samples = true;
};

mech::CosseratOptions options(const SolveArgs& a) {
  mech::CosseratOptions o;
  if (!a.gravity_mps2.is_none()) o.gravity_mps2 = readVector3(a.gravity_mps2, "gravity_mps2");
  if (!a.tip_force_N.is_none()) o.tip_force_N = readVector3(a.tip_force_N, "tip_force_N");
  if (!a.tip_moment_Nmm.is_none())
    o.tip_moment_Nmm = readVector3(a.tip_moment_Nmm, "tip_moment_Nmm");
  if (!a.base_rotation.is_none()) {
    const DoubleArray r = DoubleArray::ensure(a.base_rotation);
    if (!r || r.ndim() != 2 || r.shape(0) != 3 || r.shape(1) != 3)
      throw py::value_error("base_rotation must be a 3x3 rotation matrix");
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) o.base_rotation(i, j) = r.at(i, j);
    if (!o.base_rotation.allFinite() ||
        (o.base_rotation.transpose() * o.base_rotation - Eigen::Matrix3d::Identity()).norm() >
            1e-6 ||
        o.base_rotation.determinant() < 0)
      throw py::value_error("base_rotation must be a rotation matrix (orthonormal, det +1)");
  }
  if (a.steps_per_gap < 1) throw py::value_error("steps_per_gap must be at least 1");
  if (a.max_iterations < 1) throw py::value_error("max_iterations must be at least 1");
  if (!(a.moment_tolerance_Nmm > 0) || !(a.length_tolerance_mm > 0))
    throw py::value_error("tolerances must be positive");
  o.steps_per_gap = a.steps_per_gap;
  o.max_iterations = a.max_iterations;
  o.moment_tolerance_Nmm = a.moment_tolerance_Nmm;
  o.length_tolerance_mm = a.length_tolerance_mm;
  o.record_samples = a.record_samples;
  return o;
}

py::object solutionObject(const RobotDescription& robot, mech::CosseratResult&& result,
                          bool check) {
  CosseratSolution s{std::move(result), robot.core};
  const bool ok = s.result.ok();
  const std::string what = std::string("Cosserat solve failed (") +
                           mech::solveStatusName(s.result.status) + "): " + s.result.message;
  py::object obj = py::cast(std::move(s));
  if (check && !ok) {
    py::dict attributes;
    attributes["result"] = obj;
    raise(errors().solve, what, attributes);
  }
  return obj;
}

/// The tendon displacements a configuration's servo commands make (what `endo fk --model
/// cosserat` drives the rod with): the mapping, the servo limits, the pull of the clamped angle.
TendonPulls servoPulls(const RobotDescription& robot, const Pose& pose, Mapping mapping) {
  TendonPulls pulls{};
  if (tendonPulls(mapping, robot.core, pose, pulls) != MappingStatus::kOk)
    throw py::value_error(std::string("the ") + mappingName(mapping) +
                          " mapping cannot drive this robot");
  ServoTargets servos{};
  pullsToServoTargets(robot.core, pulls, servos);
  TendonPulls achieved{};
  for (int i = 0; i < robot.segmentCount(); ++i)
    for (int k = 0; k < robot.core.segments[i].tendon_count; ++k)
      achieved.pull_mm[i][k] = servoAngleToPull_mm(robot.core.segments[i].tendons[k].servo,
                                                   servos.servo[i][k].angle_deg);
  return achieved;
}

py::object solve(const RobotDescription& r, const py::object& tensions, const py::object& disps,
                 const py::object& t1d, const py::object& t2d, const py::object& t1r,
                 const py::object& t2r, const py::object& mapping, bool clamp,
                 const SolveArgs& args, mech::CosseratWarmStart* warm, bool check) {
  const bool by_pose = !t1d.is_none() || !t2d.is_none() || !t1r.is_none() || !t2r.is_none();
  const int drives = int(!tensions.is_none()) + int(!disps.is_none()) + int(by_pose);
  if (drives != 1) {
    throw py::value_error(
        "give one drive: tensions_N, displacements_mm, or a configuration (theta1_deg and "
        "theta2_deg, or theta1_rad and theta2_rad)");
  }
  const mech::CosseratOptions o = options(args);
  mech::CosseratResult result;
  if (by_pose) {
    const PoseBatch poses = readPoses(r, t1d, t2d, t1r, t2r, true, clamp);
    if (!poses.shape.empty()) throw py::value_error("solve_cosserat takes one configuration");
    const TendonPulls pulls = servoPulls(r, poses.poses[0], readMapping(r, mapping));
    py::gil_scoped_release release;
    result = mech::solveDisplacements(r, pulls, o, warm);
  } else {
    const bool by_tension = !tensions.is_none();
    std::vector<py::ssize_t> shape;
    const std::vector<mech::TendonValues> values =
        readTendonValues(r.core, by_tension ? tensions : disps,
                         by_tension ? "tensions_N" : "displacements_mm", shape);
    if (!shape.empty())
      throw py::value_error(
          "solve_cosserat takes one set of tendon values (use solve_cosserat_sequence)");
    if (by_tension) {
      for (int i = 0; i < r.segmentCount(); ++i)
        for (int k = 0; k < r.core.segments[i].tendon_count; ++k)
          if (values[0](i, k) < 0)
            throw py::value_error("tensions_N: segment " + std::to_string(i) + " tendon " +
                                  std::to_string(k) + ": a tendon cannot push (negative tension)");
    }
    py::gil_scoped_release release;
    result = by_tension ? mech::solveTensions(r, values[0], o, warm)
                        : mech::solveDisplacements(r, values[0], o, warm);
  }
  return solutionObject(r, std::move(result), check);
}

py::list sequence(const RobotDescription& r, const py::object& disps, const SolveArgs& args,
                  mech::CosseratWarmStart* warm_in) {
  std::vector<py::ssize_t> shape;
  const std::vector<mech::TendonValues> values =
      readTendonValues(r.core, disps, "displacements_mm", shape);
  if (shape.size() != 1) throw py::value_error("displacements_mm: need a sequence (n, tendons)");
  const mech::CosseratOptions o = options(args);
  std::vector<mech::CosseratResult> results(values.size());
  mech::CosseratWarmStart local;
  mech::CosseratWarmStart* warm = warm_in ? warm_in : &local;
  {
    py::gil_scoped_release release;
    for (size_t c = 0; c < values.size(); ++c)
      results[c] = mech::solveDisplacements(r, values[c], o, warm);
  }
  py::list out;
  for (mech::CosseratResult& res : results) out.append(solutionObject(r, std::move(res), false));
  return out;
}

template <typename Get>
py::array_t<double> samplesArray(const mech::CosseratResult& r,
                                 std::initializer_list<py::ssize_t> tail, Get get) {
  std::vector<py::ssize_t> shape{py::ssize_t(r.samples.size())};
  shape.insert(shape.end(), tail.begin(), tail.end());
  py::array_t<double> out(shape);
  double* p = out.mutable_data();
  for (const mech::BackboneSample& s : r.samples) get(s, p);
  return out;
}

void put3(const Eigen::Vector3d& v, double*& p) {
  for (int i = 0; i < 3; ++i) *p++ = v(i);
}

}  // namespace

void bindMechanics(py::module_& m) {
  py::class_<mech::CosseratWarmStart>(
      m, "CosseratWarmStart",
      "Warm-start state carried from one Cosserat solve to the next (a trajectory, a sweep): "
      "pass the same object as `warm` to consecutive solves of one robot. Only successful "
      "solves update it.")
      .def(py::init<>())
      .def_readonly("valid", &mech::CosseratWarmStart::valid)
      .def(
          "reset", [](mech::CosseratWarmStart& w) { w = mech::CosseratWarmStart(); },
          "Forget the state: the next solve starts cold.");

  py::class_<CosseratSolution>(m, "CosseratResult",
                               "Result of a Cosserat solve. Per-tendon arrays are (segments, "
                               "tendons), NaN where a segment has fewer tendons. Shape fields "
                               "are meaningful only when ok.")
      .def_property_readonly("ok", [](const CosseratSolution& s) { return s.result.ok(); })
      .def_property_readonly(
          "status",
          [](const CosseratSolution& s) { return mech::solveStatusName(s.result.status); },
          "'ok', 'invalid-input', 'not-converged' or 'integration-failed'")
      .def_property_readonly("message", [](const CosseratSolution& s) { return s.result.message; })
      .def_property_readonly("iterations",
                             [](const CosseratSolution& s) { return s.result.iterations; })
      .def_property_readonly("integrations",
                             [](const CosseratSolution& s) { return s.result.integrations; })
      .def_property_readonly("jacobians",
                             [](const CosseratSolution& s) { return s.result.jacobians; })
      .def_property_readonly(
          "residual", [](const CosseratSolution& s) { return s.result.residual; },
          "final max(|tip moment residual| N mm, |complementarity| mm)")
      .def_property_readonly(
          "tensions_N",
          [](const CosseratSolution& s) { return tendonArray(s.robot, s.result.tensions_N); })
      .def_property_readonly(
          "length_change_mm",
          [](const CosseratSolution& s) { return tendonArray(s.robot, s.result.length_change_mm); },
          "rest path length minus path length (positive: shorter)")
      .def_property_readonly(
          "slack_mm",
          [](const CosseratSolution& s) { return tendonArray(s.robot, s.result.slack_mm); },
          "displacement drive: commanded minus actual path length (> 0: slack)")
      .def_property_readonly(
          "base_force_N",
          [](const CosseratSolution& s) { return vectorArray(s.result.base_force_N); })
      .def_property_readonly(
          "base_moment_Nmm",
          [](const CosseratSolution& s) { return vectorArray(s.result.base_moment_Nmm); })
      .def_property_readonly(
          "min_disc_clearance_mm",
          [](const CosseratSolution& s) { return s.result.min_disc_clearance_mm; },
          "smallest axial distance between neighbouring disc rims (negative: overlap, outside "
          "the model's validity)")
      .def_property_readonly(
          "discs", [](const CosseratSolution& s) { return framesArray(s.result.frames.discs); },
          "(discs, 4, 4) disc top faces (empty unless samples were recorded)")
      .def_property_readonly("segment_of_disc",
                             [](const CosseratSolution& s) {
                               return py::array_t<int32_t>(
                                   py::ssize_t(s.result.frames.segment_of_disc.size()),
                                   s.result.frames.segment_of_disc.data());
                             })
      .def_property_readonly(
          "segment_ends",
          [](const CosseratSolution& s) { return framesArray(s.result.frames.segment_ends); })
      .def_property_readonly(
          "tip", [](const CosseratSolution& s) { return frameArray(s.result.frames.tip); },
          "(4, 4) tip frame, robot base frame")
      .def_property_readonly(
          "s_mm",
          [](const CosseratSolution& s) {
            return samplesArray(s.result, {},
                                [](const mech::BackboneSample& b, double*& p) { *p++ = b.s_mm; });
          },
          "(samples,) reference arc length of every backbone sample")
      .def_property_readonly(
          "positions_mm",
          [](const CosseratSolution& s) {
            return samplesArray(s.result, {3}, [](const mech::BackboneSample& b, double*& p) {
              put3(b.position_mm, p);
            });
          },
          "(samples, 3) backbone points, base to tip")
      .def_property_readonly("rotations",
                             [](const CosseratSolution& s) {
                               return samplesArray(s.result, {3, 3},
                                                   [](const mech::BackboneSample& b, double*& p) {
                                                     for (int i = 0; i < 3; ++i)
                                                       for (int j = 0; j < 3; ++j)
                                                         *p++ = b.rotation(i, j);
                                                   });
                             })
      .def_property_readonly(
          "forces_N",
          [](const CosseratSolution& s) {
            return samplesArray(s.result, {3}, [](const mech::BackboneSample& b, double*& p) {
              put3(b.force_N, p);
            });
          },
          "(samples, 3) rod internal force (without tendons), base frame")
      .def_property_readonly("moments_Nmm",
                             [](const CosseratSolution& s) {
                               return samplesArray(s.result, {3},
                                                   [](const mech::BackboneSample& b, double*& p) {
                                                     put3(b.moment_Nmm, p);
                                                   });
                             })
      .def_property_readonly(
          "curvatures_per_mm",
          [](const CosseratSolution& s) {
            return samplesArray(s.result, {3}, [](const mech::BackboneSample& b, double*& p) {
              put3(b.curvature_per_mm, p);
            });
          },
          "(samples, 3) body-frame curvature u(s)")
      .def_property_readonly("sample_segments",
                             [](const CosseratSolution& s) {
                               std::vector<int> v;
                               for (const auto& b : s.result.samples) v.push_back(b.segment);
                               return py::array_t<int32_t>(py::ssize_t(v.size()), v.data());
                             })
      .def("__repr__", [](const CosseratSolution& s) {
        return std::string("<endo.CosseratResult ") + mech::solveStatusName(s.result.status) +
               ": " + s.result.message + ">";
      });

  py::class_<RobotDescription> robot =
      py::reinterpret_borrow<py::class_<RobotDescription>>(m.attr("Robot"));
  robot.def(
      "solve_cosserat",
      [](const RobotDescription& r, const py::object& tensions, const py::object& disps,
         const py::object& t1d, const py::object& t2d, const py::object& t1r, const py::object& t2r,
         const py::object& mapping, bool clamp, const py::object& gravity,
         const py::object& base_rotation, const py::object& tip_force, const py::object& tip_moment,
         int steps, int iterations, double moment_tol, double length_tol, bool samples,
         mech::CosseratWarmStart* warm, bool check) {
        SolveArgs a{gravity,    base_rotation, tip_force,  tip_moment, steps,
                    iterations, moment_tol,    length_tol, samples};
        return solve(r, tensions, disps, t1d, t2d, t1r, t2r, mapping, clamp, a, warm, check);
      },
      py::kw_only(), py::arg("tensions_N") = py::none(), py::arg("displacements_mm") = py::none(),
      py::arg("theta1_deg") = py::none(), py::arg("theta2_deg") = py::none(),
      py::arg("theta1_rad") = py::none(), py::arg("theta2_rad") = py::none(),
      py::arg("mapping") = py::none(), py::arg("clamp") = false,
      py::arg("gravity_mps2") = py::none(), py::arg("base_rotation") = py::none(),
      py::arg("tip_force_N") = py::none(), py::arg("tip_moment_Nmm") = py::none(),
      py::arg("steps_per_gap") = 2, py::arg("max_iterations") = 60,
      py::arg("moment_tolerance_Nmm") = 1e-8, py::arg("length_tolerance_mm") = 1e-8,
      py::arg("record_samples") = true, py::arg("warm") = nullptr, py::arg("check") = true,
      "Cosserat-rod statics (docs/mechanics.md) driven by one of: tendon tensions (tensions_N, "
      "N), tendon displacements (displacements_mm, mm, positive = pulled in, tendons free to go "
      "slack), or a configuration (theta1_deg/theta2_deg or _rad) turned into the displacements "
      "the mapping's clamped servo angles make, as `endo fk --model cosserat` does. Per-tendon "
      "values are (segments, tendons) or (tendon_count,) segment by segment. gravity_mps2 "
      "(world frame, default (0, 0, -9.81); (0, 0, 0) turns it off), base_rotation "
      "(world_R_base), tip_force_N and tip_moment_Nmm (world frame) load the rod. The GIL is "
      "released during the solve. A solve that does not converge raises endo.SolveError (its "
      "`result` attribute holds the endo.CosseratResult) unless check=False.");
  robot.def(
      "solve_cosserat_sequence",
      [](const RobotDescription& r, const py::object& disps, const py::object& gravity,
         const py::object& base_rotation, const py::object& tip_force, const py::object& tip_moment,
         int steps, int iterations, double moment_tol, double length_tol, bool samples,
         mech::CosseratWarmStart* warm) {
        SolveArgs a{gravity,    base_rotation, tip_force,  tip_moment, steps,
                    iterations, moment_tol,    length_tol, samples};
        return sequence(r, disps, a, warm);
      },
      py::arg("displacements_mm"), py::kw_only(), py::arg("gravity_mps2") = py::none(),
      py::arg("base_rotation") = py::none(), py::arg("tip_force_N") = py::none(),
      py::arg("tip_moment_Nmm") = py::none(), py::arg("steps_per_gap") = 2,
      py::arg("max_iterations") = 60, py::arg("moment_tolerance_Nmm") = 1e-8,
      py::arg("length_tolerance_mm") = 1e-8, py::arg("record_samples") = false,
      py::arg("warm") = nullptr,
      "Solves a sequence of displacement drives (n, segments, tendons) or (n, tendon_count) in "
      "order, each warm-started from the previous one, without the GIL. Returns a list of "
      "endo.CosseratResult (check each one's `ok`: a failed row is returned, not raised).");
  robot.def(
      "cc_pose_from_displacements",
      [](const RobotDescription& r, const py::object& disps) {
        std::vector<py::ssize_t> shape;
        const std::vector<mech::TendonValues> v =
            readTendonValues(r.core, disps, "displacements_mm", shape);
        if (!shape.empty()) throw py::value_error("displacements_mm: one set of tendon values");
        const mech::CcInverse inv = mech::ccPoseFromDisplacements(r, v[0]);
        py::array_t<double> t1(r.segmentCount()), t2(r.segmentCount());
        for (int i = 0; i < r.segmentCount(); ++i) {
          t1.mutable_at(i) = inv.pose.theta1_rad[i] * kDegPerRad;
          t2.mutable_at(i) = inv.pose.theta2_rad[i] * kDegPerRad;
        }
        py::dict out;
        out["theta1_deg"] = t1;
        out["theta2_deg"] = t2;
        out["slack_mm"] = tendonArray(r.core, inv.slack_mm);
        out["residual_mm"] = inv.residual_mm;
        return out;
      },
      py::arg("displacements_mm"),
      "The constant-curvature configuration tendon displacements mean (the inverse of the CC "
      "mapping, least bend, slack allowed; mechanics/cc_inverse.hpp): a dict with theta1_deg, "
      "theta2_deg, slack_mm and residual_mm.");
}

}  // namespace endo::python
