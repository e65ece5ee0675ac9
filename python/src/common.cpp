// numpy <-> library conversions shared by the binding files (bindings.hpp).
#include <cmath>
#include <cstring>
#include <limits>

#include "bindings.hpp"
#include "endo/core/angles.h"

namespace endo::python {

namespace {

// The firmware's tolerance on a bend limit: one binary-angle unit (tools/endo/cmd_fk.cpp).
const float kBendTolerance_rad = static_cast<float>(2.0 * kPi / 65536.0);

std::string shapeText(const py::buffer_info& info) {
  std::string s = "(";
  for (size_t i = 0; i < info.shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(info.shape[i]);
  }
  if (info.shape.size() == 1) s += ",";
  return s + ")";
}

std::string indexText(const std::vector<py::ssize_t>& shape, py::ssize_t flat) {
  if (shape.empty()) return "";
  std::vector<py::ssize_t> index(shape.size());
  for (size_t d = shape.size(); d-- > 0;) {
    index[d] = flat % shape[d];
    flat /= shape[d];
  }
  std::string s = "[";
  for (size_t d = 0; d < index.size(); ++d) s += (d ? ", " : "") + std::to_string(index[d]);
  return s + "]";
}

}  // namespace

int maxTendons(const RobotConfig& robot) {
  int n = 0;
  for (int i = 0; i < robot.segment_count; ++i)
    n = std::max(n, int(robot.segments[i].tendon_count));
  return n;
}

int totalTendons(const RobotConfig& robot) {
  int n = 0;
  for (int i = 0; i < robot.segment_count; ++i) n += robot.segments[i].tendon_count;
  return n;
}

std::vector<py::ssize_t> withTail(const std::vector<py::ssize_t>& batch,
                                  std::initializer_list<py::ssize_t> tail) {
  std::vector<py::ssize_t> shape = batch;
  shape.insert(shape.end(), tail.begin(), tail.end());
  return shape;
}

PoseBatch readPoses(const RobotDescription& robot, const py::object& theta1_deg,
                    const py::object& theta2_deg, const py::object& theta1_rad,
                    const py::object& theta2_rad, bool check_bends, bool clamp) {
  const bool deg = !theta1_deg.is_none() || !theta2_deg.is_none();
  const bool rad = !theta1_rad.is_none() || !theta2_rad.is_none();
  if (deg == rad) {
    throw py::value_error(
        "give the configuration once: theta1_deg and theta2_deg, or theta1_rad and theta2_rad");
  }
  const py::object& o1 = deg ? theta1_deg : theta1_rad;
  const py::object& o2 = deg ? theta2_deg : theta2_rad;
  const char* n1 = deg ? "theta1_deg" : "theta1_rad";
  const char* n2 = deg ? "theta2_deg" : "theta2_rad";
  if (o1.is_none() || o2.is_none()) {
    throw py::value_error(std::string("give both ") + n1 + " and " + n2);
  }
  const DoubleArray a1 = DoubleArray::ensure(o1), a2 = DoubleArray::ensure(o2);
  if (!a1 || !a2) throw py::value_error(std::string(n1) + " and " + n2 + " must be numbers");
  const py::buffer_info i1 = a1.request(), i2 = a2.request();
  const int n = robot.segmentCount();
  if (i1.shape != i2.shape) {
    throw py::value_error(std::string(n1) + " has shape " + shapeText(i1) + " but " + n2 +
                          " has shape " + shapeText(i2));
  }
  if (i1.ndim < 1 || i1.shape.back() != n) {
    throw py::value_error("the robot has " + std::to_string(n) + " segments: " + n1 + " and " + n2 +
                          " need shape (..., " + std::to_string(n) + "), got " + shapeText(i1));
  }
  PoseBatch batch;
  batch.shape.assign(i1.shape.begin(), i1.shape.end() - 1);
  const py::ssize_t count = i1.size / n;
  batch.poses.resize(static_cast<size_t>(count));
  const double* p1 = static_cast<const double*>(i1.ptr);
  const double* p2 = static_cast<const double*>(i2.ptr);
  const double scale = deg ? kRadPerDeg : 1.0;
  {
    // Plain C++ from here (py::value_error holds no Python object): no GIL needed.
    py::gil_scoped_release release;
    for (py::ssize_t c = 0; c < count; ++c) {
      Pose& pose = batch.poses[static_cast<size_t>(c)];
      pose = straightPose();
      for (int i = 0; i < n; ++i) {
        const double t1 = p1[c * n + i], t2 = p2[c * n + i];
        if (!std::isfinite(t1) || !std::isfinite(t2)) {
          throw py::value_error(std::string(std::isfinite(t1) ? n2 : n1) +
                                indexText(batch.shape, c) + ": segment " + std::to_string(i) +
                                ": values must be finite");
        }
        pose.theta1_rad[i] = static_cast<float>(t1 * scale);
        pose.theta2_rad[i] = static_cast<float>(t2 * scale);
        if (!check_bends) continue;
        const float max_rad = robot.core.segments[i].max_bend_rad;
        float& bend = pose.theta2_rad[i];
        if (bend >= 0.0f && bend <= max_rad + kBendTolerance_rad) continue;
        if (clamp) {
          bend = bend < 0.0f ? 0.0f : max_rad;
          continue;
        }
        char what[200];
        std::snprintf(what, sizeof what,
                      "%s%s: segment %d: %.2f deg is outside 0..%.2f deg (its max_bend_deg); "
                      "clamp=True clamps it",
                      n2, indexText(batch.shape, c).c_str(), i, bend * kDegPerRad,
                      max_rad * kDegPerRad);
        throw py::value_error(what);
      }
    }
  }
  return batch;
}

std::vector<mechanics::TendonValues> readTendonValues(const RobotConfig& robot,
                                                      const py::object& values, const char* what,
                                                      std::vector<py::ssize_t>& shape) {
  const DoubleArray a = DoubleArray::ensure(values);
  if (!a) throw py::value_error(std::string(what) + " must be numbers");
  const py::buffer_info info = a.request();
  const int segments = robot.segment_count, width = maxTendons(robot), total = totalTendons(robot);
  bool table =
      info.ndim >= 2 && info.shape[info.ndim - 2] == segments && info.shape[info.ndim - 1] == width;
  const bool flat = !table && info.ndim >= 1 && info.shape.back() == total;
  if (!table && !flat) {
    throw py::value_error(std::string(what) + ": need one value per tendon, shape (..., " +
                          std::to_string(segments) + ", " + std::to_string(width) + ") or (..., " +
                          std::to_string(total) + ") segment by segment, base first; got " +
                          shapeText(info));
  }
  shape.assign(info.shape.begin(), info.shape.end() - (table ? 2 : 1));
  const py::ssize_t stride = table ? segments * width : total;
  const py::ssize_t count = info.size / stride;
  std::vector<mechanics::TendonValues> out(static_cast<size_t>(count));
  const double* p = static_cast<const double*>(info.ptr);
  for (py::ssize_t c = 0; c < count; ++c) {
    int flat_index = 0;
    for (int i = 0; i < segments; ++i) {
      for (int k = 0; k < robot.segments[i].tendon_count; ++k, ++flat_index) {
        const double v = p[c * stride + (table ? i * width + k : flat_index)];
        if (!std::isfinite(v)) {
          throw py::value_error(std::string(what) + indexText(shape, c) + ": segment " +
                                std::to_string(i) + " tendon " + std::to_string(k) +
                                ": values must be finite");
        }
        out[static_cast<size_t>(c)](i, k) = v;
      }
    }
  }
  return out;
}

py::array_t<double> tendonArray(const RobotConfig& robot, const mechanics::TendonValues& values) {
  const int width = maxTendons(robot);
  py::array_t<double> out({py::ssize_t(robot.segment_count), py::ssize_t(width)});
  auto o = out.mutable_unchecked<2>();
  for (int i = 0; i < robot.segment_count; ++i)
    for (int k = 0; k < width; ++k)
      o(i, k) = k < robot.segments[i].tendon_count ? values(i, k)
                                                   : std::numeric_limits<double>::quiet_NaN();
  return out;
}

void writeFrame(const host::Frame& frame, double* out) {
  const Eigen::Matrix4d& m = frame.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out[4 * r + c] = m(r, c);
}

py::array_t<double> frameArray(const host::Frame& frame) {
  py::array_t<double> out({4, 4});
  writeFrame(frame, out.mutable_data());
  return out;
}

py::array_t<double> framesArray(const std::vector<host::Frame>& frames) {
  py::array_t<double> out({py::ssize_t(frames.size()), py::ssize_t(4), py::ssize_t(4)});
  double* p = out.mutable_data();
  for (size_t i = 0; i < frames.size(); ++i) writeFrame(frames[i], p + 16 * i);
  return out;
}

py::array_t<double> vectorArray(const Eigen::Vector3d& v) {
  py::array_t<double> out(3);
  std::memcpy(out.mutable_data(), v.data(), 3 * sizeof(double));
  return out;
}

Eigen::Vector3d readVector3(const py::object& value, const char* what) {
  const DoubleArray a = DoubleArray::ensure(value);
  if (!a || a.ndim() != 1 || a.size() != 3) {
    throw py::value_error(std::string(what) + " takes 3 values (x, y, z)");
  }
  Eigen::Vector3d v(a.at(0), a.at(1), a.at(2));
  if (!v.allFinite()) throw py::value_error(std::string(what) + ": values must be finite");
  return v;
}

Mapping readMapping(const RobotDescription& robot, const py::object& name) {
  const std::string s = name.is_none() ? robot.default_mapping : py::cast<std::string>(name);
  if (s == "paper") return Mapping::kPaper;
  if (s == "cc") return Mapping::kConstantCurvature;
  throw py::value_error("mapping must be 'paper' or 'cc', got '" + s + "'");
}

host::ShapeModel readModel(const std::string& name) {
  if (name == "cc") return host::ShapeModel::kConstantCurvature;
  if (name == "pcc") return host::ShapeModel::kPiecewiseConstantCurvature;
  if (name == "cosserat") return host::ShapeModel::kCosserat;
  throw py::value_error("model must be 'cc', 'pcc' or 'cosserat', got '" + name + "'");
}

void raise(const py::object& type, const std::string& what, const py::dict& attributes) {
  py::object instance = type(what);
  for (auto item : attributes) instance.attr(item.first) = item.second;
  PyErr_SetObject(type.ptr(), instance.ptr());
  throw py::error_already_set();
}

}  // namespace endo::python
