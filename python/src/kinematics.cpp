// Forward kinematics from Python: constant curvature (kinematics.hpp) and one arc per disc gap
// (mechanics/pcc.hpp), every disc frame as (..., discs, 4, 4) arrays, and the batch fast path
// host::tipPositions() for millions of configurations.
#include "bindings.hpp"
#include "endo/host/mechanics/pcc.hpp"

namespace endo::python {

namespace {

/// Frames of a batch (endo.Frames).
struct Frames {
  py::array_t<double> discs;             ///< (..., discs, 4, 4) every disc's top face
  py::array_t<int32_t> segment_of_disc;  ///< (discs,) segment index of each disc
  py::array_t<double> segment_ends;      ///< (..., segments, 4, 4)
  py::array_t<double> tip;               ///< (..., 4, 4)
};

bool pccModel(const std::string& model) {
  if (model == "cc") return false;
  if (model == "pcc") return true;
  throw py::value_error("model must be 'cc' or 'pcc' here (Cosserat: Robot.solve_cosserat), got '" +
                        model + "'");
}

host::SpineFrames spine(const RobotConfig& robot, const Pose& pose, bool pcc) {
  return pcc ? mechanics::pccForwardKinematics(robot, pose) : host::forwardKinematics(robot, pose);
}

Frames fk(const RobotDescription& r, const py::object& t1d, const py::object& t2d,
          const py::object& t1r, const py::object& t2r, const std::string& model) {
  const bool pcc = pccModel(model);
  const PoseBatch poses = readPoses(r, t1d, t2d, t1r, t2r, false, false);
  const host::SpineFrames first =
      spine(r.core, poses.poses.empty() ? straightPose() : poses.poses[0], pcc);
  const py::ssize_t discs = py::ssize_t(first.discs.size());
  const py::ssize_t segments = r.segmentCount();
  Frames out;
  out.discs = py::array_t<double>(withTail(poses.shape, {discs, 4, 4}));
  out.segment_ends = py::array_t<double>(withTail(poses.shape, {segments, 4, 4}));
  out.tip = py::array_t<double>(withTail(poses.shape, {4, 4}));
  out.segment_of_disc = py::array_t<int32_t>(discs);
  for (py::ssize_t d = 0; d < discs; ++d)
    out.segment_of_disc.mutable_at(d) = first.segment_of_disc[d];
  double* pd = out.discs.mutable_data();
  double* ps = out.segment_ends.mutable_data();
  double* pt = out.tip.mutable_data();
  {
    py::gil_scoped_release release;
    for (size_t c = 0; c < poses.poses.size(); ++c) {
      const host::SpineFrames f = spine(r.core, poses.poses[c], pcc);
      for (py::ssize_t d = 0; d < discs; ++d) writeFrame(f.discs[d], pd + 16 * (c * discs + d));
      for (py::ssize_t s = 0; s < segments; ++s)
        writeFrame(f.segment_ends[s], ps + 16 * (c * segments + s));
      writeFrame(f.tip, pt + 16 * c);
    }
  }
  return out;
}

py::array_t<double> tipPositions(const RobotDescription& r, const py::object& t1d,
                                 const py::object& t2d, const py::object& t1r,
                                 const py::object& t2r) {
  const PoseBatch poses = readPoses(r, t1d, t2d, t1r, t2r, false, false);
  py::array_t<double> out(withTail(poses.shape, {3}));
  double* p = out.mutable_data();
  {
    py::gil_scoped_release release;
    host::tipPositions(r.core, poses.poses.data(), poses.poses.size(), p);
  }
  return out;
}

py::array_t<double> tipFrames(const RobotDescription& r, const py::object& t1d,
                              const py::object& t2d, const py::object& t1r, const py::object& t2r,
                              const std::string& model) {
  const bool pcc = pccModel(model);
  const PoseBatch poses = readPoses(r, t1d, t2d, t1r, t2r, false, false);
  py::array_t<double> out(withTail(poses.shape, {4, 4}));
  double* p = out.mutable_data();
  {
    py::gil_scoped_release release;
    for (size_t c = 0; c < poses.poses.size(); ++c)
      writeFrame(pcc ? mechanics::pccTipFrame(r.core, poses.poses[c])
                     : host::tipFrame(r.core, poses.poses[c]),
                 p + 16 * c);
  }
  return out;
}

const char* kPoseDoc =
    " The configuration is theta1 (bending direction) and theta2 (bending angle) per segment, "
    "base first, in degrees (theta1_deg, theta2_deg) or radians (theta1_rad, theta2_rad), "
    "arrays of shape (..., segments); a batch is computed in one call without the GIL. Any "
    "bend is accepted (geometry; the mappings refuse bends the firmware refuses).";

}  // namespace

void bindKinematics(py::module_& m) {
  py::class_<Frames>(m, "Frames",
                     "Frames of a spine: 4x4 homogeneous matrices (rotation and position in mm, "
                     "robot base frame), with the batch shape of the configurations in front.")
      .def_readonly("discs", &Frames::discs, "(..., discs, 4, 4) every disc's top face")
      .def_readonly("segment_of_disc", &Frames::segment_of_disc, "(discs,) segment of each disc")
      .def_readonly("segment_ends", &Frames::segment_ends, "(..., segments, 4, 4)")
      .def_readonly("tip", &Frames::tip, "(..., 4, 4) end of the last segment")
      .def_property_readonly(
          "positions_mm",
          [](const Frames& f) {
            return py::module_::import("numpy").attr("ascontiguousarray")(
                f.discs[py::make_tuple(py::ellipsis(), py::slice(0, 3, 1), 3)]);
          },
          "(..., discs, 3) disc positions, mm");

  py::class_<RobotDescription> robot =
      py::reinterpret_borrow<py::class_<RobotDescription>>(m.attr("Robot"));
  robot.def("fk", &fk, py::arg("theta1_deg") = py::none(), py::arg("theta2_deg") = py::none(),
            py::kw_only(), py::arg("theta1_rad") = py::none(), py::arg("theta2_rad") = py::none(),
            py::arg("model") = "cc",
            (std::string("Forward kinematics: every disc frame, the segment ends and the tip "
                         "(endo.Frames). model 'cc': one circular arc per segment; 'pcc': one "
                         "arc per disc gap with rigid discs.") +
             kPoseDoc)
                .c_str());
  robot.def("tip_positions", &tipPositions, py::arg("theta1_deg") = py::none(),
            py::arg("theta2_deg") = py::none(), py::kw_only(), py::arg("theta1_rad") = py::none(),
            py::arg("theta2_rad") = py::none(),
            (std::string("Constant-curvature tip positions (..., 3), mm: the batch fast path "
                         "(host::tipPositions, closed form, no frames).") +
             kPoseDoc)
                .c_str());
  robot.def("tip_frames", &tipFrames, py::arg("theta1_deg") = py::none(),
            py::arg("theta2_deg") = py::none(), py::kw_only(), py::arg("theta1_rad") = py::none(),
            py::arg("theta2_rad") = py::none(), py::arg("model") = "cc",
            (std::string("Tip frames (..., 4, 4) under 'cc' or 'pcc'.") + kPoseDoc).c_str());
  robot.def(
      "backbone",
      [](const RobotDescription& r, const py::object& t1d, const py::object& t2d,
         const py::object& t1r, const py::object& t2r, int samples) {
        if (samples < 1) throw py::value_error("samples_per_segment must be at least 1");
        const PoseBatch poses = readPoses(r, t1d, t2d, t1r, t2r, false, false);
        if (!poses.shape.empty()) throw py::value_error("backbone takes one configuration");
        const std::vector<Eigen::Vector3d> points =
            host::backbonePolyline(r.core, poses.poses[0], samples);
        py::array_t<double> out({py::ssize_t(points.size()), py::ssize_t(3)});
        for (size_t i = 0; i < points.size(); ++i)
          for (int j = 0; j < 3; ++j) out.mutable_at(i, j) = points[i](j);
        return out;
      },
      py::arg("theta1_deg") = py::none(), py::arg("theta2_deg") = py::none(), py::kw_only(),
      py::arg("theta1_rad") = py::none(), py::arg("theta2_rad") = py::none(),
      py::arg("samples_per_segment") = 16,
      "Points (n, 3) along the constant-curvature backbone of one configuration, base included, "
      "for drawing.");
  robot.def(
      "lowest_backbone_z_mm",
      [](const RobotDescription& r, const py::object& t1d, const py::object& t2d,
         const py::object& t1r, const py::object& t2r, int samples) {
        if (samples < 1) throw py::value_error("samples_per_segment must be at least 1");
        const PoseBatch poses = readPoses(r, t1d, t2d, t1r, t2r, false, false);
        py::array_t<double> out(poses.shape);
        double* p = out.mutable_data();
        {
          py::gil_scoped_release release;
          for (size_t c = 0; c < poses.poses.size(); ++c)
            p[c] = host::lowestBackboneZ_mm(r.core, poses.poses[c], samples);
        }
        return out;
      },
      py::arg("theta1_deg") = py::none(), py::arg("theta2_deg") = py::none(), py::kw_only(),
      py::arg("theta1_rad") = py::none(), py::arg("theta2_rad") = py::none(),
      py::arg("samples_per_segment") = 16,
      "Lowest point (z, mm) of the commanded constant-curvature backbone, per configuration: "
      "the base-plane rule of the paper's exploration.");

  m.def(
      "arc_frame",
      [](double theta1_rad, double theta2_rad, double length_mm, double s_mm) {
        return frameArray(host::arcFrame(theta1_rad, theta2_rad, length_mm, s_mm));
      },
      py::arg("theta1_rad"), py::arg("theta2_rad"), py::arg("length_mm"), py::arg("s_mm"),
      "Frame (4, 4) at arc length s_mm along one constant-curvature segment, relative to its "
      "base.");
}

}  // namespace endo::python
