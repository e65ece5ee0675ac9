// endo.Device: the serial client (serial_port.hpp + protocol_client.hpp) from Python, the same
// code the `endo send/run/connect` commands and `endo workspace --device` use. Failures raise
// the module's exceptions with the tool's exit codes: DeviceError (1) for an `error:` reply or
// a reply out of protocol, DisconnectedError (3), DeviceTimeoutError (4), SerialOpenError (5).
#include <cmath>
#include <cstdio>
#include <memory>

#include "bindings.hpp"
#include "endo/host/protocol_client.hpp"
#include "endo/host/serial_port.hpp"

namespace endo::python {

namespace {

using host::MoveReply;
using host::ProtocolClient;
using host::SerialPort;

/// Two decimals, for the objects' repr (protocol lines use host::formatNumber).
std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", v);
  return text;
}

/// A robot (or the twin) on a serial port.
class Device {
 public:
  Device(const std::string& port, int baud, int timeout_ms, bool strict, int boot_wait_ms,
         int boot_quiet_ms)
      : path_(port) {
    if (timeout_ms <= 0) throw py::value_error("timeout_ms must be positive");
    host::ClientOptions options;
    options.timeout_ms = timeout_ms;
    options.strict = strict;
    py::gil_scoped_release release;
    port_ = std::make_unique<SerialPort>(SerialPort::open(port, baud));
    // An Uno resets when its port opens: let the boot output pass before the first command.
    if (boot_wait_ms > 0) boot_ = port_->waitForBoot(boot_quiet_ms, boot_wait_ms);
    client_ = std::make_unique<ProtocolClient>(*port_, options);
  }

  ProtocolClient& client() {
    if (!client_) throw host::DeviceError(path_ + ": the device is closed");
    return *client_;
  }

  /// A command whose answer is `ok move <ms> ms[ clamped <n>]` (pose, segment, servo, gripper).
  MoveReply move(const std::string& command) {
    std::string data;
    {
      py::gil_scoped_release release;
      data = client().call(command);
    }
    MoveReply m;
    if (std::sscanf(data.c_str(), "move %d ms", &m.move_ms) != 1)
      throw host::DeviceError(path_ + ": unexpected answer to `" + command + "`: `" + data + "`");
    const size_t clamped = data.find("clamped ");
    if (clamped != std::string::npos) m.clamped = std::atoi(data.c_str() + clamped + 8);
    return m;
  }

  std::string call(const std::string& command) {
    py::gil_scoped_release release;
    return client().call(command);
  }

  void close() {
    py::gil_scoped_release release;
    if (client_) client_->close();
    client_.reset();
    if (port_) port_->close();
    port_.reset();
  }

  const std::string& path() const { return path_; }
  const std::vector<std::string>& boot() const { return boot_; }
  bool closed() const { return !client_; }

 private:
  std::string path_;
  std::vector<std::string> boot_;
  std::unique_ptr<SerialPort> port_;
  std::unique_ptr<ProtocolClient> client_;
};

std::vector<double> flatPose(int segments, const std::vector<double>& theta1_deg,
                             const std::vector<double>& theta2_deg) {
  if (theta1_deg.size() != theta2_deg.size() || theta1_deg.empty() ||
      (segments > 0 && int(theta1_deg.size()) != segments)) {
    throw py::value_error("pose: give theta1_deg and theta2_deg with one value per segment" +
                          (segments > 0 ? " (" + std::to_string(segments) + ")" : std::string()));
  }
  std::vector<double> flat;
  flat.reserve(2 * theta1_deg.size());
  for (size_t i = 0; i < theta1_deg.size(); ++i) {
    if (!std::isfinite(theta1_deg[i]) || !std::isfinite(theta2_deg[i]))
      throw py::value_error("pose: values must be finite");
    flat.push_back(theta1_deg[i]);
    flat.push_back(theta2_deg[i]);
  }
  return flat;
}

py::dict capabilitiesDict(const host::Capabilities& c) {
  py::dict d;
  d["line"] = c.line;
  d["firmware"] = c.firmware;
  d["protocol"] = c.protocol;
  d["segments"] = c.segments;
  d["servos"] = c.servos;
  d["inflight_bytes"] = c.inflight_bytes;
  d["queue"] = c.queue;
  d["options"] = c.options;
  return d;
}

}  // namespace

void bindDevice(py::module_& m) {
  py::class_<MoveReply>(m, "MoveReply", "The firmware's `ok move <ms> ms [clamped <n>]`.")
      .def_readonly("move_ms", &MoveReply::move_ms, "announced duration of the move, ms")
      .def_readonly("clamped", &MoveReply::clamped, "servos a limit clamped")
      .def("__repr__", [](const MoveReply& r) {
        return "<endo.MoveReply " + std::to_string(r.move_ms) + " ms, clamped " +
               std::to_string(r.clamped) + ">";
      });
  py::class_<host::ServoReading>(m, "ServoReading", "`servo CH`: present and target angle.")
      .def_readonly("channel", &host::ServoReading::channel)
      .def_readonly("angle_deg", &host::ServoReading::angle_deg, "present (interpolated) angle")
      .def_readonly("target_deg", &host::ServoReading::target_deg, "target of the move")
      .def_readonly("pulse_us", &host::ServoReading::pulse_us)
      .def_readonly("ticks", &host::ServoReading::ticks, "PCA9685 on-time the firmware writes")
      .def("__repr__", [](const host::ServoReading& s) {
        return "<endo.ServoReading ch " + std::to_string(s.channel) + ": " + number(s.angle_deg) +
               " deg (target " + number(s.target_deg) + "), " + std::to_string(s.ticks) + " ticks>";
      });
  py::class_<host::DeviceStatus>(m, "DeviceStatus", "`status`: every key=value of the reply.")
      .def_readonly("state", &host::DeviceStatus::state, "'relaxed', 'holding' or 'moving'")
      .def_readonly("move_ms", &host::DeviceStatus::move_ms, "time left in the move, ms")
      .def_readonly("watchdog_tripped", &host::DeviceStatus::watchdog_tripped)
      .def_readonly("fields", &host::DeviceStatus::fields, "every key=value, as text")
      .def("__repr__", [](const host::DeviceStatus& s) {
        return "<endo.DeviceStatus " + s.state + ", move_ms " + number(s.move_ms) + ">";
      });
  py::class_<host::Reply>(m, "Reply", "The firmware's answer to one line.")
      .def_readonly("ok", &host::Reply::ok)
      .def_readonly("final_line", &host::Reply::final_line, "the ok/error line as received")
      .def_readonly("lines", &host::Reply::lines, "data lines before the final one")
      .def_readonly("notices", &host::Reply::notices, "info:/warning: lines meanwhile")
      .def_readonly("data", &host::Reply::data, "text after ok/error: without #SEQ and *HH")
      .def_property_readonly("error_reason", &host::Reply::errorReason)
      .def("__repr__", [](const host::Reply& r) { return "<endo.Reply " + r.final_line + ">"; });

  py::class_<Device>(m, "Device",
                     "A robot on a serial port (/dev/ttyACM0, or the twin's pty): the toolkit's "
                     "protocol client. Use it as a context manager (`with endo.Device(port) as "
                     "d:`); it closes the port and restores the firmware's strict mode on exit. "
                     "Errors raise endo.DeviceError (exit code 1: an `error:` reply), "
                     "DisconnectedError (3), DeviceTimeoutError (4), SerialOpenError (5).")
      .def(py::init<const std::string&, int, int, bool, int, int>(), py::arg("port"), py::kw_only(),
           py::arg("baud") = 115200, py::arg("timeout_ms") = 2000, py::arg("strict") = false,
           py::arg("boot_wait_ms") = 2500, py::arg("boot_quiet_ms") = 300,
           "Opens the port (raw 8N1) and waits for the boot output (an Uno resets on open: at "
           "most boot_wait_ms, done after boot_quiet_ms of silence; 0 sends at once). strict "
           "numbers and checksums every line and switches the firmware's strict mode on.")
      .def_property_readonly("port", &Device::path)
      .def_property_readonly("boot_lines", &Device::boot, "lines the board printed at boot")
      .def_property_readonly("closed", &Device::closed)
      .def_property_readonly(
          "capabilities",
          [](Device& d) {
            host::Capabilities c;
            {
              py::gil_scoped_release release;
              c = d.client().capabilities();
            }
            return capabilitiesDict(c);
          },
          "the firmware's capability line (`version`) as a dict")
      .def(
          "pose",
          [](Device& d, const std::vector<double>& theta1_deg,
             const std::vector<double>& theta2_deg) {
            const std::vector<double> flat = flatPose(0, theta1_deg, theta2_deg);
            py::gil_scoped_release release;
            return d.client().pose(flat);
          },
          py::arg("theta1_deg"), py::arg("theta2_deg"),
          "`pose T1 T2 ...`: the whole configuration, base segment first (deg). Returns the "
          "endo.MoveReply; a bend the firmware refuses raises endo.DeviceError.")
      .def(
          "commanded_pose",
          [](Device& d) {
            const std::string data = d.call("pose");
            std::vector<double> values;
            size_t p = 0;
            while (p < data.size()) {
              size_t used = 0;
              values.push_back(std::stod(data.substr(p), &used));
              p += used;
              while (p < data.size() && data[p] == ' ') ++p;
            }
            if (values.empty() || values.size() % 2)
              throw host::DeviceError(d.path() + ": unexpected answer to `pose`: `" + data + "`");
            std::vector<double> t1, t2;
            t1.reserve(values.size() / 2);
            t2.reserve(values.size() / 2);
            for (size_t i = 0; i < values.size(); i += 2) {
              t1.push_back(values[i]);
              t2.push_back(values[i + 1]);
            }
            return py::make_tuple(t1, t2);
          },
          "The commanded configuration as the firmware keeps it: (theta1_deg, theta2_deg).")
      .def(
          "segment",
          [](Device& d, int index, double theta1_deg, double theta2_deg) {
            return d.move("segment " + std::to_string(index) + " " +
                          host::formatNumber(theta1_deg) + " " + host::formatNumber(theta2_deg));
          },
          py::arg("index"), py::arg("theta1_deg"), py::arg("theta2_deg"),
          "`segment I T1 T2`: one segment (from 0 at the base); the others keep theirs.")
      .def(
          "servo",
          [](Device& d, int channel, const py::object& angle_deg) -> py::object {
            if (angle_deg.is_none()) {
              host::ServoReading s;
              {
                py::gil_scoped_release release;
                s = d.client().servo(channel);
              }
              return py::cast(s);
            }
            return py::cast(d.move("servo " + std::to_string(channel) + " " +
                                   host::formatNumber(angle_deg.cast<double>())));
          },
          py::arg("channel"), py::arg("angle_deg") = py::none(),
          "`servo CH`: the endo.ServoReading; `servo CH A`: a raw angle (deg), refused outside "
          "its limits; returns the endo.MoveReply.")
      .def(
          "gripper",
          [](Device& d, const py::object& what) -> py::object {
            if (what.is_none()) {
              const std::string data = d.call("gripper");
              py::dict out;
              out["angle_deg"] = std::stod(host::replyField(data, "angle"));
              out["target_deg"] = std::stod(host::replyField(data, "target"));
              return out;
            }
            std::string arg;
            if (py::isinstance<py::str>(what)) {
              arg = what.cast<std::string>();
              if (arg != "open" && arg != "close")
                throw py::value_error("gripper: 'open', 'close' or an angle in deg");
            } else {
              arg = host::formatNumber(what.cast<double>());
            }
            return py::cast(d.move("gripper " + arg));
          },
          py::arg("command") = py::none(),
          "`gripper open|close|A`: moves the gripper (returns the endo.MoveReply); without an "
          "argument its angle_deg and target_deg.")
      .def(
          "status",
          [](Device& d) {
            py::gil_scoped_release release;
            return d.client().status();
          },
          "`status`: endo.DeviceStatus (state, move_ms, watchdog, every field).")
      .def(
          "wait",
          [](Device& d) {
            py::gil_scoped_release release;
            return d.client().waitForArrival();
          },
          "Polls `status` until the servos hold (returns the polls); a move that stops "
          "progressing or a robot that relaxed raises endo.DeviceError.")
      .def(
          "stop", [](Device& d) { d.call("stop"); },
          "`stop`: every servo stops where it is and holds.")
      .def(
          "relax", [](Device& d) { d.call("relax"); }, "`relax`: every output off.")
      .def("call", &Device::call, py::arg("line"),
           "Sends one line; returns the data of its `ok` reply, raises endo.DeviceError on "
           "`error: ...`.")
      .def(
          "request",
          [](Device& d, const std::string& line) {
            py::gil_scoped_release release;
            return d.client().request(line);
          },
          py::arg("line"), "Sends one line; returns its endo.Reply, ok or error (no raise).")
      .def("close", &Device::close, "Restores the firmware's strict mode and closes the port.")
      .def("__enter__", [](Device& d) -> Device& { return d; })
      .def("__exit__", [](Device& d, const py::args&) { d.close(); })
      .def("__repr__", [](const Device& d) {
        return "<endo.Device " + d.path() + (d.closed() ? " (closed)>" : ">");
      });
}

}  // namespace endo::python
