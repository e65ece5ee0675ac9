// Inverse kinematics from Python (ik/ik.hpp): the solver the `endo ik` and `endo path`
// commands build, one-shot or kept for warm starts along a path.
#include "endo/host/ik/ik.hpp"

#include <cmath>
#include <limits>
#include <memory>

#include "bindings.hpp"
#include "endo/core/angles.h"

namespace endo::python {

namespace {

namespace ik = host::ik;

/// An IK answer with what is needed to present it (endo.IkResult).
struct IkAnswer {
  ik::IkResult result;
  RobotConfig robot{};
  bool configuration = true;  ///< bending chart (a pose) rather than tendon displacements
};

/// A solver with the robot it was made for (endo.IkSolver).
struct Solver {
  std::unique_ptr<ik::IkSolver> solver;
  RobotDescription robot;
  bool configuration = true;
};

Solver makeSolver(const RobotDescription& robot, const std::string& model,
                  const py::object& mapping, const std::string& goal, const std::string& command,
                  double tolerance_mm, const py::object& gravity, const py::object& tip_force,
                  int max_starts, unsigned seed) {
  ik::IkOptions options;
  try {
    options.goal = ik::parseGoal(goal);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  if (!(tolerance_mm > 0)) throw py::value_error("tolerance_mm must be positive");
  if (max_starts < 1) throw py::value_error("max_starts must be at least 1");
  options.command_tolerance_mm = tolerance_mm;
  options.max_starts = max_starts;
  options.seed = seed;
  options.constraints.mapping = readMapping(robot, mapping);
  const host::ShapeModel shape = readModel(model);
  if (command != "pose" && command != "tendons")
    throw py::value_error("command must be 'pose' or 'tendons', got '" + command + "'");
  const bool cosserat = shape == host::ShapeModel::kCosserat;
  if (!cosserat && (command != "pose" || !gravity.is_none() || !tip_force.is_none()))
    throw py::value_error("command, gravity_mps2 and tip_force_N need model='cosserat'");
  mechanics::CosseratOptions rod = ik::ikCosseratOptions();
  if (!gravity.is_none()) rod.gravity_mps2 = readVector3(gravity, "gravity_mps2");
  if (!tip_force.is_none()) rod.tip_force_N = readVector3(tip_force, "tip_force_N");
  Solver s;
  s.robot = robot;
  s.configuration = !(cosserat && command == "tendons");
  s.solver = std::make_unique<ik::IkSolver>(
      ik::makeSolver(robot, shape,
                     command == "tendons" ? ik::CosseratCommand::kDisplacements
                                          : ik::CosseratCommand::kConfiguration,
                     options, rod));
  return s;
}

ik::IkTarget target(const py::object& to_mm, const py::object& direction) {
  ik::IkTarget t;
  t.position_mm = readVector3(to_mm, "to_mm");
  if (!direction.is_none()) {
    const Eigen::Vector3d d = readVector3(direction, "direction");
    if (!(d.norm() > 1e-9)) throw py::value_error("direction must not be zero");
    t.direction = d;
  }
  return t;
}

Eigen::VectorXd startFrom(const Solver& s, const py::object& t1, const py::object& t2) {
  if (!s.configuration) throw py::value_error("a start pose needs the pose command space");
  const PoseBatch p = readPoses(s.robot, t1, t2, py::none(), py::none(), false, false);
  if (!p.shape.empty()) throw py::value_error("give one start configuration");
  return ik::bendingFromPose(s.robot.core, p.poses[0]);
}

py::object answer(const Solver& s, ik::IkResult&& result, bool check) {
  IkAnswer a{std::move(result), s.robot.core, s.configuration};
  const bool ok = a.result.ok();
  std::string what =
      std::string("IK ") + ik::ikStatusName(a.result.status) + ": " + a.result.message;
  py::object obj = py::cast(std::move(a));
  if (check && !ok) {
    py::dict attributes;
    attributes["result"] = obj;
    raise(errors().solve, what, attributes);
  }
  return obj;
}

py::object solve(Solver& s, const py::object& to_mm, const py::object& direction,
                 const py::object& t1, const py::object& t2, bool check) {
  const ik::IkTarget t = target(to_mm, direction);
  const bool from = !t1.is_none() || !t2.is_none();
  Eigen::VectorXd x0;
  if (from) x0 = startFrom(s, t1, t2);
  ik::IkResult r;
  {
    py::gil_scoped_release release;
    r = from ? s.solver->solveFrom(t, x0) : s.solver->solve(t);
  }
  return answer(s, std::move(r), check);
}

template <typename T, typename Get>
py::array_t<T> perTendon(const IkAnswer& a, T pad, Get get) {
  const int width = maxTendons(a.robot);
  py::array_t<T> out({py::ssize_t(a.robot.segment_count), py::ssize_t(width)});
  T* p = out.mutable_data();
  for (int i = 0; i < a.robot.segment_count; ++i)
    for (int k = 0; k < width; ++k)
      *p++ = k < a.robot.segments[i].tendon_count ? static_cast<T>(get(i, k)) : pad;
  return out;
}

py::object poseArray(const IkAnswer& a, bool theta1) {
  if (!a.configuration || !a.result.ok()) return py::none();
  py::array_t<double> out(a.robot.segment_count);
  for (int i = 0; i < a.robot.segment_count; ++i)
    out.mutable_at(i) =
        (theta1 ? a.result.pose.theta1_rad[i] : a.result.pose.theta2_rad[i]) * kDegPerRad;
  return out;
}

const char* kSolverOptions =
    " model: 'cc', 'pcc' or 'cosserat' predicts the tip; mapping: 'paper' or 'cc' (default the "
    "robot file's) turns the pose into servo commands; goal: 'closest', 'least-bending' or "
    "'mid-range' uses the spare variables; command (Cosserat): 'pose' or 'tendons'; "
    "tolerance_mm: largest tip error of the command as the board makes it; gravity_mps2 and "
    "tip_force_N load the Cosserat rod.";

}  // namespace

void bindIk(py::module_& m) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  py::class_<IkAnswer>(m, "IkResult",
                       "An IK answer. The configuration and commands are meaningful only when "
                       "ok; for 'unreachable', nearest_mm is the closest reachable tip found.")
      .def_property_readonly("ok", [](const IkAnswer& a) { return a.result.ok(); })
      .def_property_readonly(
          "status", [](const IkAnswer& a) { return ik::ikStatusName(a.result.status); },
          "'ok', 'unreachable' or 'failed'")
      .def_property_readonly("message", [](const IkAnswer& a) { return a.result.message; })
      .def_property_readonly(
          "theta1_deg", [](const IkAnswer& a) { return poseArray(a, true); },
          "(segments,) bending directions of the answer (None for a tendon command)")
      .def_property_readonly("theta2_deg", [](const IkAnswer& a) { return poseArray(a, false); })
      .def_property_readonly(
          "x",
          [](const IkAnswer& a) {
            return py::array_t<double>(a.result.x.size(), a.result.x.data());
          },
          "solver variables: bending vectors (rad) or tendon displacements (mm)")
      .def_property_readonly(
          "tip_mm", [](const IkAnswer& a) { return vectorArray(a.result.tip.position_mm); },
          "model's tip for the command as the board makes it")
      .def_property_readonly("tip_axis",
                             [](const IkAnswer& a) { return vectorArray(a.result.tip.axis); })
      .def_property_readonly("position_error_mm",
                             [](const IkAnswer& a) { return a.result.position_error_mm; })
      .def_property_readonly("direction_error_rad",
                             [](const IkAnswer& a) { return a.result.direction_error_rad; })
      .def_property_readonly("goal_value", [](const IkAnswer& a) { return a.result.goal_value; })
      .def_property_readonly(
          "pull_mm",
          [](const IkAnswer& a) {
            return perTendon<double>(
                a, kNaN, [&](int i, int k) { return a.result.report.pulls.pull_mm[i][k]; });
          },
          "(segments, tendons) pulls the command asks for")
      .def_property_readonly("servo_deg",
                             [](const IkAnswer& a) {
                               return perTendon<double>(a, kNaN, [&](int i, int k) {
                                 return a.result.report.servos.servo[i][k].angle_deg;
                               });
                             })
      .def_property_readonly("ticks",
                             [](const IkAnswer& a) {
                               return perTendon<uint16_t>(a, 0, [&](int i, int k) {
                                 return a.result.report.servos.servo[i][k].ticks;
                               });
                             })
      .def_property_readonly("limit",
                             [](const IkAnswer& a) {
                               return perTendon<uint8_t>(a, 0, [&](int i, int k) {
                                 return a.result.report.servos.servo[i][k].limit;
                               });
                             })
      .def_property_readonly(
          "constraints",
          [](const IkAnswer& a) {
            const ik::ConstraintReport& r = a.result.report;
            py::dict d;
            d["feasible"] = r.feasible;
            d["violation"] = r.violation;
            d["over_limit"] = r.over_limit;
            d["held_at_lower_limit"] = r.held;
            d["slack"] = r.slack;
            d["lowest_backbone_z_mm"] = r.min_z_mm;
            return d;
          },
          "the command checked with the board's arithmetic (servo limits, slack, base plane)")
      .def_property_readonly(
          "jacobian",
          [](const IkAnswer& a) {
            const ik::TipJacobian& j = a.result.jacobian;
            py::array_t<double> out({py::ssize_t(j.rows()), py::ssize_t(j.cols())});
            for (int r = 0; r < j.rows(); ++r)
              for (int c = 0; c < j.cols(); ++c) out.mutable_at(r, c) = j(r, c);
            return out;
          },
          "(6, variables) d tip / d x at the answer: position rows, then axis rows")
      .def_property_readonly("nearest_mm",
                             [](const IkAnswer& a) { return vectorArray(a.result.nearest_mm); })
      .def_property_readonly("nearest_distance_mm",
                             [](const IkAnswer& a) { return a.result.nearest_distance_mm; })
      .def_property_readonly("iterations", [](const IkAnswer& a) { return a.result.iterations; })
      .def_property_readonly("starts", [](const IkAnswer& a) { return a.result.starts; })
      .def_property_readonly("evaluations", [](const IkAnswer& a) { return a.result.evaluations; })
      .def_property_readonly("warm", [](const IkAnswer& a) { return a.result.warm; })
      .def("__repr__", [](const IkAnswer& a) {
        return std::string("<endo.IkResult ") + ik::ikStatusName(a.result.status) + ": " +
               a.result.message + ">";
      });

  py::class_<Solver>(m, "IkSolver",
                     "An IK solver bound to one model; it keeps its last answer as the warm "
                     "start of the next solve (paths). Make it with Robot.ik_solver().")
      .def(
          "solve",
          [](Solver& s, const py::object& to_mm, const py::object& direction, const py::object& t1,
             const py::object& t2,
             bool check) { return solve(s, to_mm, direction, t1, t2, check); },
          py::arg("to_mm"), py::arg("direction") = py::none(), py::kw_only(),
          py::arg("from_theta1_deg") = py::none(), py::arg("from_theta2_deg") = py::none(),
          py::arg("check") = true,
          "Solves for a tip target (mm, base frame) and optionally a pointing direction, warm "
          "from the last answer (or from the given pose) with a cold multi-start fallback. "
          "Without the GIL. Unreachable or failed raises endo.SolveError (its `result` names "
          "the nearest reachable point) unless check=False.")
      .def(
          "reset", [](Solver& s) { s.solver->reset(); }, "Forget the warm start.")
      .def(
          "set_warm_start",
          [](Solver& s, const py::object& t1, const py::object& t2) {
            s.solver->setWarmStart(startFrom(s, t1, t2));
          },
          py::arg("theta1_deg"), py::arg("theta2_deg"),
          "Sets the warm start and reference (e.g. the robot's current pose).");

  py::class_<RobotDescription> robot =
      py::reinterpret_borrow<py::class_<RobotDescription>>(m.attr("Robot"));
  robot.def("ik_solver", &makeSolver, py::kw_only(), py::arg("model") = "cc",
            py::arg("mapping") = py::none(), py::arg("goal") = "closest",
            py::arg("command") = "pose", py::arg("tolerance_mm") = 0.05,
            py::arg("gravity_mps2") = py::none(), py::arg("tip_force_N") = py::none(),
            py::arg("max_starts") = 16, py::arg("seed") = 12345,
            (std::string("An endo.IkSolver for this robot (the solver `endo ik` builds).") +
             kSolverOptions)
                .c_str());
  robot.def(
      "ik",
      [](const RobotDescription& r, const py::object& to_mm, const py::object& direction,
         const std::string& model, const py::object& mapping, const std::string& goal,
         const std::string& command, double tolerance_mm, const py::object& gravity,
         const py::object& tip_force, const py::object& t1, const py::object& t2, bool check) {
        Solver s = makeSolver(r, model, mapping, goal, command, tolerance_mm, gravity, tip_force,
                              16, 12345);
        return solve(s, to_mm, direction, t1, t2, check);
      },
      py::arg("to_mm"), py::arg("direction") = py::none(), py::kw_only(), py::arg("model") = "cc",
      py::arg("mapping") = py::none(), py::arg("goal") = "closest", py::arg("command") = "pose",
      py::arg("tolerance_mm") = 0.05, py::arg("gravity_mps2") = py::none(),
      py::arg("tip_force_N") = py::none(), py::arg("from_theta1_deg") = py::none(),
      py::arg("from_theta2_deg") = py::none(), py::arg("check") = true,
      (std::string("Inverse kinematics of one target, as `endo ik --to X Y Z` solves it: the "
                   "configuration (or tendon command) whose predicted tip is to_mm, returned as "
                   "an endo.IkResult.") +
       kSolverOptions)
          .c_str());
}

}  // namespace endo::python
