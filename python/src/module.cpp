// The extension module endo._endo: exception classes, their translation from the library's C++
// exceptions, and the other binding files' registrations.
#include "bindings.hpp"
#include "endo/host/calibration/dataset.hpp"
#include "endo/host/protocol_client.hpp"
#include "endo/host/serial_port.hpp"

namespace endo::python {

namespace {

// Leaked on purpose: the classes live as long as the interpreter, and no destructor may run
// after it is finalized.
Errors* g_errors = nullptr;

py::object newError(py::module_& m, const char* name, const py::object& base, int exit_code,
                    const char* doc) {
  const std::string qualified = std::string("endo.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, base.ptr(), nullptr);
  if (!type) throw py::error_already_set();
  py::object cls = py::reinterpret_steal<py::object>(type);
  cls.attr("exit_code") = exit_code;
  m.attr(name) = cls;
  return cls;
}

void setError(const py::object& type, const char* what) { PyErr_SetString(type.ptr(), what); }

}  // namespace

const Errors& errors() { return *g_errors; }

void bindErrors(py::module_& m) {
  g_errors = new Errors;
  Errors& e = *g_errors;
  const py::object exception = py::reinterpret_borrow<py::object>(PyExc_Exception);
  e.error = newError(m, "Error", exception, 1,
                     "Base of every error of the endo module. `exit_code` is the `endo` tool's "
                     "exit code for the same failure (README: 0 ok, 1 failed, 2 bad robot file, "
                     "3 disconnected, 4 timeout, 5 port cannot be opened).");
  e.robot_file = newError(m, "RobotFileError", e.error, 2,
                          "A robot description file cannot be read or is invalid; the message is "
                          "'FILE:LINE:COL: FIELD: what is wrong', as the endo tool prints it.");
  e.dataset = newError(m, "DatasetError", e.error, 1,
                       "A calibration dataset cannot be read; the message is "
                       "'FILE:LINE:COL: what is wrong'.");
  e.solve = newError(m, "SolveError", e.error, 1,
                     "A model did not give an answer (a Cosserat solve that did not converge, an "
                     "IK target the solver could not decide). `result` holds what it returned.");
  e.device =
      newError(m, "DeviceError", e.error, 1,
               "The robot answered 'error: ...', a reply was corrupted or out of "
               "sequence, or a move did not finish; the message quotes the firmware's reason.");
  e.serial = newError(m, "SerialError", e.error, 3, "The serial link failed.");
  e.open = newError(m, "SerialOpenError", e.serial, 5, "The serial port could not be opened.");
  e.disconnected = newError(m, "DisconnectedError", e.serial, 3,
                            "The serial device went away (unplugged, hang-up, I/O error).");
  e.timeout = newError(m, "DeviceTimeoutError", e.serial, 4,
                       "No reply, or an incomplete one, within the timeout.");

  // pybind11 takes a void (*)(std::exception_ptr): the parameter is by value on purpose.
  py::register_exception_translator(
      [](std::exception_ptr p) {  // NOLINT(performance-unnecessary-value-param)
        try {
          if (p) std::rethrow_exception(p);
        } catch (const host::DescriptionError& x) {
          setError(errors().robot_file, x.what());
        } catch (const host::calibration::DatasetError& x) {
          setError(errors().dataset, x.what());
        } catch (const host::DeviceError& x) {
          setError(errors().device, x.what());
        } catch (const host::SerialError& x) {
          using Kind = host::SerialError::Kind;
          const Kind k = x.kind();
          setError(k == Kind::kOpen                            ? errors().open
                   : k == Kind::kTimeout || k == Kind::kSilent ? errors().timeout
                                                               : errors().disconnected,
                   x.what());
        }
      });
}

}  // namespace endo::python

PYBIND11_MODULE(_endo, m) {
  namespace ep = endo::python;
  m.doc() =
      "The ENDO toolkit's C++ library (robot files, mappings, kinematics, Cosserat mechanics, "
      "workspace, inverse kinematics, calibration, serial client), bound with pybind11. Use "
      "it through the package: `import endo`.";
  m.attr("__version__") = ENDO_VERSION;
  ep::bindErrors(m);
  ep::bindRobot(m);
  ep::bindKinematics(m);
  ep::bindMechanics(m);
  ep::bindWorkspace(m);
  ep::bindIk(m);
  ep::bindCalibration(m);
  ep::bindDevice(m);
}
