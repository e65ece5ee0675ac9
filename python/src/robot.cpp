// endo.Robot: robot description files (load, validate, their numbers), the design report, and
// the two mappings down to servo angles and PCA9685 ticks (the portable core's integer path,
// the board's own numbers), vectorized over arrays of configurations.
#include <cmath>
#include <limits>

#include "bindings.hpp"
#include "endo/core/actuation.h"
#include "endo/core/angles.h"
#include "endo/host/design.hpp"

namespace endo::python {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Servo commands of a batch of configurations or pulls (endo.ServoCommands).
struct ServoCommands {
  py::array_t<double> pull_mm;           ///< (..., segments, tendons) what the mapping asks
  py::array_t<double> servo_deg;         ///< clamped servo angle (of the rounded pulse)
  py::array_t<double> pulse_us;          ///< pulse width, 1/16 us steps
  py::array_t<uint16_t> ticks;           ///< PCA9685 on-time
  py::array_t<uint8_t> limit;            ///< 0 within limits, 1 clamped low, 2 clamped high
  py::array_t<double> achieved_pull_mm;  ///< pull the clamped servo angle really makes
  py::array_t<int32_t> clamped;          ///< (...) servos a limit changed
};

/// A per-tendon table of a batch, filled by `get(pose index, segment, tendon)`, NaN padded.
template <typename T, typename Get>
py::array_t<T> table(const RobotConfig& robot, const std::vector<py::ssize_t>& batch, size_t count,
                     T pad, Get get) {
  const int width = maxTendons(robot);
  py::array_t<T> out(withTail(batch, {robot.segment_count, width}));
  T* p = out.mutable_data();
  for (size_t c = 0; c < count; ++c)
    for (int i = 0; i < robot.segment_count; ++i)
      for (int k = 0; k < width; ++k)
        *p++ = k < robot.segments[i].tendon_count ? static_cast<T>(get(c, i, k)) : pad;
  return out;
}

[[noreturn]] void mappingFailed(Mapping mapping, MappingStatus status) {
  throw py::value_error(std::string("the ") + mappingName(mapping) +
                        " mapping cannot drive this robot (" +
                        (status == MappingStatus::kUnequalTendonCounts
                             ? "it needs the same tendon layout in every segment"
                             : "unsupported geometry") +
                        ")");
}

/**
 * Servo commands of `count` sets of pulls, pullsOf(c, pulls) giving the c-th (false: a mapping
 * failed). One pass without the GIL and without intermediate arrays: a million
 * configurations need no more memory than their outputs.
 */
template <typename PullsOf>
ServoCommands commandsOf(const RobotConfig& robot, const std::vector<py::ssize_t>& batch,
                         size_t count, PullsOf pullsOf) {
  const int width = maxTendons(robot);
  const std::vector<py::ssize_t> shape = withTail(batch, {robot.segment_count, width});
  ServoCommands out;
  out.pull_mm = py::array_t<double>(shape);
  out.servo_deg = py::array_t<double>(shape);
  out.pulse_us = py::array_t<double>(shape);
  out.ticks = py::array_t<uint16_t>(shape);
  out.limit = py::array_t<uint8_t>(shape);
  out.achieved_pull_mm = py::array_t<double>(shape);
  out.clamped = py::array_t<int32_t>(batch);
  double *pull = out.pull_mm.mutable_data(), *deg = out.servo_deg.mutable_data(),
         *pulse = out.pulse_us.mutable_data(), *achieved = out.achieved_pull_mm.mutable_data();
  uint16_t* ticks = out.ticks.mutable_data();
  uint8_t* limit = out.limit.mutable_data();
  int32_t* clamped = out.clamped.mutable_data();
  bool ok = true;
  {
    py::gil_scoped_release release;
    for (size_t c = 0; c < count && ok; ++c) {
      TendonPulls pulls{};
      ok = pullsOf(c, pulls);
      ServoTargets targets;
      clamped[c] = pullsToServoTargets(robot, pulls, targets);
      for (int i = 0; i < robot.segment_count; ++i) {
        for (int k = 0; k < width; ++k) {
          const bool real = k < robot.segments[i].tendon_count;
          const ServoTarget& t = targets.servo[i][k];
          *pull++ = real ? pulls.pull_mm[i][k] : kNaN;
          *deg++ = real ? t.angle_deg : kNaN;
          *pulse++ = real ? t.pulse_q4 / double(kPulseQ4PerUs) : kNaN;
          *ticks++ = real ? t.ticks : 0;
          *limit++ = real ? t.limit : 0;
          *achieved++ =
              real ? servoAngleToPull_mm(robot.segments[i].tendons[k].servo, t.angle_deg) : kNaN;
        }
      }
    }
  }
  return out;
}

/// The mapping's pulls of a batch of poses, into `out` (a (..., segments, tendons) table).
py::array_t<double> mapPoses(const RobotDescription& robot, const PoseBatch& poses,
                             Mapping mapping) {
  const int width = maxTendons(robot.core);
  py::array_t<double> out(withTail(poses.shape, {robot.segmentCount(), width}));
  double* p = out.mutable_data();
  MappingStatus status = MappingStatus::kOk;
  {
    py::gil_scoped_release release;
    for (size_t c = 0; c < poses.poses.size() && status == MappingStatus::kOk; ++c) {
      TendonPulls pulls{};
      status = tendonPulls(mapping, robot.core, poses.poses[c], pulls);
      for (int i = 0; i < robot.segmentCount(); ++i)
        for (int k = 0; k < width; ++k)
          *p++ = k < robot.core.segments[i].tendon_count ? pulls.pull_mm[i][k] : kNaN;
    }
  }
  if (status != MappingStatus::kOk) mappingFailed(mapping, status);
  return out;
}

const char* kPoseArgs =
    "The configuration is theta1 (bending direction) and theta2 (bending angle) per segment, "
    "base first, in degrees (theta1_deg, theta2_deg) or radians (theta1_rad, theta2_rad), as "
    "arrays of shape (..., segments): a batch is computed in one call, without the GIL.";

py::dict designDict(const RobotDescription& robot) {
  const host::DesignReport d = host::computeDesign(robot);
  py::list segments;
  auto use = [](const host::ServoUse& u) {
    py::dict o;
    o["min_deg"] = u.min_deg;
    o["max_deg"] = u.max_deg;
    o["clamped_poses"] = u.clamped_poses;
    o["slack_poses"] = u.slack_poses;
    return o;
  };
  for (const host::SegmentDesign& s : d.segments) {
    py::dict o;
    o["length_mm"] = s.length_mm;
    o["max_bend_deg"] = s.max_bend_deg;
    o["max_pull_mm"] = s.max_pull_mm;
    o["cumulative_pull_mm"] = s.cumulative_pull_mm;
    o["pulley_radius_mm"] = s.pulley_radius_mm;
    o["pulley_derived"] = s.pulley_derived;
    o["tendon_rest_length_mm"] = s.tendon_rest_length_mm;
    o["paper"] = use(s.paper);
    o["cc"] = use(s.cc);
    segments.append(o);
  }
  py::dict out;
  out["segments"] = segments;
  out["spine_length_mm"] = d.spine_length_mm;
  out["sweep_poses"] = d.sweep_poses;
  out["bom_total"] = d.bom_total;
  out["currency"] = robot.currency;
  return out;
}

/// A per-tendon table of the robot's own numbers (NaN padded).
template <typename Get>
py::array_t<double> robotTable(const RobotConfig& robot, Get get) {
  return table<double>(robot, {}, 1, kNaN,
                       [&](size_t, int i, int k) { return get(robot.segments[i].tendons[k]); });
}

template <typename Get>
py::array_t<double> segmentArray(const RobotConfig& robot, Get get) {
  py::array_t<double> out(robot.segment_count);
  for (int i = 0; i < robot.segment_count; ++i) out.mutable_at(i) = get(robot.segments[i]);
  return out;
}

}  // namespace

void bindRobot(py::module_& m) {
  m.def("default_robot_path", &host::defaultRobotPath,
        "Path of the default ENDO description (robots/endo.toml of the source tree, or "
        "$ENDO_ROBOT).");

  py::class_<ServoCommands>(m, "ServoCommands",
                            "Servo commands of a batch: per tendon (..., segments, tendons) "
                            "arrays, NaN (floats) or 0 (integers) where a segment has fewer "
                            "tendons than the widest one.")
      .def_readonly("pull_mm", &ServoCommands::pull_mm,
                    "tendon pull asked of each servo, mm (positive shortens)")
      .def_readonly("servo_deg", &ServoCommands::servo_deg,
                    "servo angle after the limits, deg (the angle of the rounded pulse)")
      .def_readonly("pulse_us", &ServoCommands::pulse_us, "pulse width, us (1/16 us steps)")
      .def_readonly("ticks", &ServoCommands::ticks, "PCA9685 on-time ticks (uint16)")
      .def_readonly("limit", &ServoCommands::limit,
                    "0 within limits, 1 clamped low (a release stopped at the servo's zero: the "
                    "tendon goes slack), 2 clamped high (the pulley cannot pull that far)")
      .def_readonly("achieved_pull_mm", &ServoCommands::achieved_pull_mm,
                    "pull the clamped servo angle really makes, mm (what drives the Cosserat "
                    "model)")
      .def_readonly("clamped", &ServoCommands::clamped, "servos a limit changed, per command");

  py::class_<RobotDescription>(m, "Robot",
                               "A robot description file, loaded and validated (robots/endo.toml "
                               "documents the format). Lengths in mm, angles in degrees.")
      .def_static(
          "load",
          [](const py::object& path) {
            return host::loadRobotDescription(path.is_none() ? host::defaultRobotPath()
                                                             : py::str(path).cast<std::string>());
          },
          py::arg("path") = py::none(),
          "Loads and validates a robot file (default: the default ENDO). Raises "
          "endo.RobotFileError with 'FILE:LINE:COL: FIELD: what is wrong'.")
      .def_static("from_text", &host::parseRobotDescription, py::arg("text"),
                  py::arg("path") = "<text>",
                  "Parses a robot description from TOML text; `path` names it in errors.")
      .def_readonly("name", &RobotDescription::name)
      .def_readonly("source_path", &RobotDescription::source_path, "file it was read from")
      .def_readonly("default_mapping", &RobotDescription::default_mapping, "'paper' or 'cc'")
      .def_readonly("currency", &RobotDescription::currency)
      .def_property_readonly("segment_count", &RobotDescription::segmentCount)
      .def_property_readonly("spine_length_mm", &RobotDescription::spineLength_mm,
                             "sum of the segment lengths, mm")
      .def_property_readonly(
          "tendon_counts",
          [](const RobotDescription& r) {
            std::vector<int> n(static_cast<size_t>(r.segmentCount()));
            for (int i = 0; i < r.segmentCount(); ++i) n[i] = r.core.segments[i].tendon_count;
            return n;
          },
          "tendons per segment, base first")
      .def_property_readonly(
          "tendon_count", [](const RobotDescription& r) { return totalTendons(r.core); },
          "all tendons (the length of a flat per-tendon array)")
      .def_property_readonly(
          "segment_lengths_mm",
          [](const RobotDescription& r) {
            return segmentArray(r.core,
                                [](const SegmentConfig& s) { return double(segmentLength_mm(s)); });
          },
          "arc length of each segment, mm")
      .def_property_readonly(
          "max_bend_deg",
          [](const RobotDescription& r) {
            return segmentArray(r.core,
                                [](const SegmentConfig& s) { return s.max_bend_rad * kDegPerRad; });
          },
          "largest theta2 of each segment, deg")
      .def_property_readonly("disc_counts",
                             [](const RobotDescription& r) {
                               std::vector<int> n(static_cast<size_t>(r.segmentCount()));
                               for (int i = 0; i < r.segmentCount(); ++i)
                                 n[i] = r.core.segments[i].disc_count;
                               return n;
                             })
      .def_property_readonly(
          "tendon_angle_deg",
          [](const RobotDescription& r) {
            return robotTable(r.core,
                              [](const TendonConfig& t) { return t.angle_rad * kDegPerRad; });
          },
          "(segments, tendons) tendon angles about the spine axis, deg")
      .def_property_readonly(
          "tendon_offset_mm",
          [](const RobotDescription& r) {
            return robotTable(r.core, [](const TendonConfig& t) { return double(t.offset_mm); });
          },
          "(segments, tendons) radial offsets of the tendon holes, mm")
      .def_property_readonly(
          "pulley_radius_mm",
          [](const RobotDescription& r) {
            return robotTable(
                r.core, [](const TendonConfig& t) { return double(t.servo.pulley_radius_mm); });
          },
          "(segments, tendons) pulley radius of each tendon's servo, mm")
      .def_property_readonly(
          "channels",
          [](const RobotDescription& r) {
            return robotTable(r.core,
                              [](const TendonConfig& t) { return double(t.servo.channel); });
          },
          "(segments, tendons) PCA9685 channel of each tendon's servo")
      .def_property_readonly(
          "servo_zero_deg",
          [](const RobotDescription& r) {
            return robotTable(r.core,
                              [](const TendonConfig& t) { return double(t.servo.zero_deg); });
          },
          "(segments, tendons) servo angle at which each tendon is just taut, deg")
      .def_property_readonly(
          "gravity_direction",
          [](const RobotDescription& r) {
            return vectorArray(Eigen::Vector3d(r.gravity_direction[0], r.gravity_direction[1],
                                               r.gravity_direction[2]));
          },
          "gravity direction in the robot base frame (unit vector)")
      .def_property_readonly(
          "gripper_channel",
          [](const RobotDescription& r) -> py::object {
            if (r.core.gripper.channel == kNoChannel) return py::none();
            return py::int_(r.core.gripper.channel);
          },
          "the gripper's PCA9685 channel, or None")
      .def_property_readonly(
          "bom",
          [](const RobotDescription& r) {
            py::list items;
            for (const host::BomItem& b : r.bom)
              items.append(py::make_tuple(b.part, b.quantity, b.cost));
            return items;
          },
          "bill of materials: (part, quantity, cost) tuples in the file's currency")
      .def("design", &designDict,
           "The `endo design` report as a dict: per segment length, S_max, eq. (1) pulley "
           "radius, tendon length and the servo ranges each mapping uses; the BOM total.")
      .def(
          "tendon_pulls",
          [](const RobotDescription& r, const py::object& t1d, const py::object& t2d,
             const py::object& t1r, const py::object& t2r, const py::object& mapping, bool clamp) {
            const PoseBatch poses = readPoses(r, t1d, t2d, t1r, t2r, true, clamp);
            return mapPoses(r, poses, readMapping(r, mapping));
          },
          py::arg("theta1_deg") = py::none(), py::arg("theta2_deg") = py::none(), py::kw_only(),
          py::arg("theta1_rad") = py::none(), py::arg("theta2_rad") = py::none(),
          py::arg("mapping") = py::none(), py::arg("clamp") = false,
          (std::string("Tendon pulls (mm, positive shortens) the mapping ('paper' or 'cc'; "
                       "default the robot file's) asks for: an array (..., segments, tendons). "
                       "A bend outside 0..max_bend_deg is refused (ValueError) as the firmware "
                       "refuses it, unless clamp=True. ") +
           kPoseArgs)
              .c_str())
      .def(
          "servo_commands",
          [](const RobotDescription& r, const py::object& t1d, const py::object& t2d,
             const py::object& t1r, const py::object& t2r, const py::object& mapping, bool clamp) {
            const PoseBatch poses = readPoses(r, t1d, t2d, t1r, t2r, true, clamp);
            const Mapping m = readMapping(r, mapping);
            MappingStatus status = MappingStatus::kOk;
            ServoCommands out =
                commandsOf(r.core, poses.shape, poses.poses.size(), [&](size_t c, TendonPulls& p) {
                  status = tendonPulls(m, r.core, poses.poses[c], p);
                  return status == MappingStatus::kOk;
                });
            if (status != MappingStatus::kOk) mappingFailed(m, status);
            return out;
          },
          py::arg("theta1_deg") = py::none(), py::arg("theta2_deg") = py::none(), py::kw_only(),
          py::arg("theta1_rad") = py::none(), py::arg("theta2_rad") = py::none(),
          py::arg("mapping") = py::none(), py::arg("clamp") = false,
          (std::string("The mapping's pulls down to clamped servo angles, pulses and PCA9685 "
                       "ticks with the board's integer arithmetic (endo.ServoCommands): what "
                       "`endo fk` prints per tendon. ") +
           kPoseArgs)
              .c_str())
      .def(
          "servo_commands_from_pulls",
          [](const RobotDescription& r, const py::object& pull_mm) {
            std::vector<py::ssize_t> shape;
            const std::vector<mechanics::TendonValues> v =
                readTendonValues(r.core, pull_mm, "pull_mm", shape);
            return commandsOf(r.core, shape, v.size(), [&](size_t c, TendonPulls& p) {
              for (int i = 0; i < r.segmentCount(); ++i)
                for (int k = 0; k < r.core.segments[i].tendon_count; ++k)
                  p.pull_mm[i][k] = static_cast<float>(v[c](i, k));
              return true;
            });
          },
          py::arg("pull_mm"),
          "Servo commands for tendon pulls given directly (mm, (..., segments, tendons) or "
          "(..., tendon_count) segment by segment).")
      .def("__repr__", [](const RobotDescription& r) {
        return "<endo.Robot '" + r.name + "': " + std::to_string(r.segmentCount()) + " segments, " +
               std::to_string(totalTendons(r.core)) + " tendons, from " + r.source_path + ">";
      });

  m.def(
      "load_robot",
      [](const py::object& path) {
        return host::loadRobotDescription(path.is_none() ? host::defaultRobotPath()
                                                         : py::str(path).cast<std::string>());
      },
      py::arg("path") = py::none(), "Same as Robot.load(path).");
}

}  // namespace endo::python
