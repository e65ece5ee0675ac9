/**
 * @file bindings.hpp
 * @brief Helpers shared by the pybind11 binding files of the `endo` module: numpy conversions
 *        of configurations, frames and per-tendon values, and the module's exception types.
 *
 * The bindings hold no kinematics of their own: every number comes from the host library or
 * the portable core, called as the `endo` tool calls them. What lives here is only the
 * translation between numpy arrays (batches of configurations, NaN-padded tendon tables) and
 * the library's structs.
 */
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "endo/core/mapping.h"
#include "endo/core/robot_config.h"
#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/robot_description.hpp"
#include "endo/host/workspace.hpp"

namespace endo::python {

namespace py = pybind11;
using host::RobotDescription;
namespace mechanics = host::mechanics;

/// C-contiguous float64 array (numpy converts anything array-like on the way in).
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A batch of configurations read from numpy: `shape` is the batch shape (empty: one pose).
struct PoseBatch {
  std::vector<Pose> poses;
  std::vector<py::ssize_t> shape;
};

/**
 * Reads theta1/theta2 given in degrees (theta1_deg, theta2_deg) or radians (theta1_rad,
 * theta2_rad): exactly one pair, each of shape (..., segments) with the same shape. Degrees
 * become float radians as the `endo` tool converts them (double product, then float).
 * @param clamp   false: a bend outside 0..max_bend_deg (within one binary-angle unit) is a
 *                ValueError naming the configuration and segment, as the firmware refuses it;
 *                true: clamped to the limit
 * @param check_bends false: any bend is taken (forward kinematics of any shape)
 */
PoseBatch readPoses(const RobotDescription& robot, const py::object& theta1_deg,
                    const py::object& theta2_deg, const py::object& theta1_rad,
                    const py::object& theta2_rad, bool check_bends, bool clamp);

/// Index of the largest tendon count of any segment (the padded table's second dimension).
int maxTendons(const RobotConfig& robot);
/// Total tendons of the robot (the flat layout: segment by segment, base first).
int totalTendons(const RobotConfig& robot);

/**
 * Per-tendon values from numpy: shape (..., segments, max_tendons) (padding ignored) or
 * (..., total_tendons) segment by segment. Non-finite values of real tendons are refused.
 * @param what name of the argument, for messages
 * @param shape out: the batch shape
 */
std::vector<mechanics::TendonValues> readTendonValues(const RobotConfig& robot,
                                                      const py::object& values, const char* what,
                                                      std::vector<py::ssize_t>& shape);

/// A (segments, max_tendons) float64 array of one table, NaN where a segment has fewer tendons.
py::array_t<double> tendonArray(const RobotConfig& robot, const mechanics::TendonValues& values);

/// Shape of a batch followed by trailing dimensions.
std::vector<py::ssize_t> withTail(const std::vector<py::ssize_t>& batch,
                                  std::initializer_list<py::ssize_t> tail);

/// Writes a frame as a row-major 4x4 matrix at out[0..15].
void writeFrame(const host::Frame& frame, double* out);
/// A (4, 4) float64 array of a frame.
py::array_t<double> frameArray(const host::Frame& frame);
/// A (n, 4, 4) float64 array of frames.
py::array_t<double> framesArray(const std::vector<host::Frame>& frames);
/// A 3-vector as a (3,) float64 array.
py::array_t<double> vectorArray(const Eigen::Vector3d& v);
/// Reads a 3-vector (any sequence of 3 finite numbers); ValueError naming `what` otherwise.
Eigen::Vector3d readVector3(const py::object& value, const char* what);

/// "paper" / "cc" -> Mapping; None -> the robot file's default mapping.
Mapping readMapping(const RobotDescription& robot, const py::object& name);
/// "cc" / "pcc" / "cosserat" -> ShapeModel.
host::ShapeModel readModel(const std::string& name);

/**
 * Raises the Python exception `type` (one of the module's classes) with message `what` and
 * the attributes `attributes` set on the instance (e.g. the failed result of a solve).
 */
[[noreturn]] void raise(const py::object& type, const std::string& what,
                        const py::dict& attributes = py::dict());

/// The module's exception classes (set up by bindErrors()).
struct Errors {
  py::object error;         ///< endo.Error, the base of every class below
  py::object robot_file;    ///< endo.RobotFileError (exit code 2)
  py::object dataset;       ///< endo.DatasetError
  py::object solve;         ///< endo.SolveError (exit code 1)
  py::object device;        ///< endo.DeviceError (exit code 1)
  py::object serial;        ///< endo.SerialError
  py::object open;          ///< endo.SerialOpenError (exit code 5)
  py::object disconnected;  ///< endo.DisconnectedError (exit code 3)
  py::object timeout;       ///< endo.DeviceTimeoutError (exit code 4)
};
/// The classes, once bindErrors() ran.
const Errors& errors();

void bindErrors(py::module_& m);
void bindRobot(py::module_& m);
void bindKinematics(py::module_& m);
void bindMechanics(py::module_& m);
void bindWorkspace(py::module_& m);
void bindIk(py::module_& m);
void bindCalibration(py::module_& m);
void bindDevice(py::module_& m);

}  // namespace endo::python
