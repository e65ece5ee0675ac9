// endo serve: the robot in the browser. An HTTP server (cpp-httplib) with a JSON API, a live
// state stream (Server-Sent Events) and the page in tools/endo/web (embedded at build time);
// three.js comes from Debian's libjs-three at run time. docs/serve.md describes the API.
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "common.hpp"
#include "endo/core/actuation.h"
#include "endo/core/angles.h"
#include "endo/host/mechanics/cc_inverse.hpp"
#include "ik_report.hpp"
#include "serve_api.hpp"
#include "serve_robot.hpp"
#include "serve_web.hpp"

// After Eigen (through the headers above): glibc's <resolv.h>, which httplib.h includes,
// defines the macro _res, a parameter name in Eigen's headers.
#include <httplib.h>

namespace endo::tool {

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

struct ServeArgs {
  std::string robot_path;
  std::string device;
  std::string model = "cc";
  std::string bind = "127.0.0.1";
  int port = 8080;
  double rate_hz = 10;
  int deadman_ms = 500;
  int timeout_ms = 2000;
  std::string three_dir = "/usr/share/javascript/three";
};

// Worker threads: every open event stream holds one, so a few are kept for the API.
constexpr int kThreads = 32;
constexpr int kReservedForApi = 6;
constexpr size_t kMaxBody = 64 * 1024;

std::string contentType(const std::string& path) {
  auto ends = [&](const char* ext) {
    const std::string e(ext);
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".svg")) return "image/svg+xml";
  if (ends(".png")) return "image/png";
  return "application/octet-stream";
}

bool readFile(const std::string& path, std::string& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream ss;
  ss << in.rdbuf();
  out = ss.str();
  return true;
}

/// The server's state besides the robot's: the last commanded pose and the teleoperation
/// dead-man.
class Session {
 public:
  Session(const host::RobotDescription& robot, const ServeArgs& args, ServeRobot& device)
      : robot_(robot), args_(args), device_(device), shapes_(robot) {}

  json pose(const json& body) {
    const PoseRequest request = parsePoseRequest(robot_, body, args_.model);
    json out = shapes_.compute(request);
    out["moved"] = false;
    if (request.move) {
      if (request.speed_deg_per_s > 0) device_.speed(request.speed_deg_per_s);
      const MoveAnswer move = device_.pose(request.pose, request.mapping);
      out["moved"] = true;
      out["move"] = {{"move_ms", move.move_ms}, {"clamped", move.clamped}};
      std::lock_guard<std::mutex> lock(mutex_);
      last_pose_ = request.pose;
      has_pose_ = true;
      if (request.teleop) {
        teleop_ = true;
        last_teleop_ = Clock::now();
      }
    }
    return out;
  }

  json ik(const json& body) {
    requireKnownFields(
        body, {"to", "direction", "goal", "mapping", "model", "move", "gravity", "teleop"});
    IkArgs args;
    args.model = args_.model;
    auto text = [&](const char* key, std::string& into,
                    std::initializer_list<const char*> allowed) {
      if (!body.contains(key)) return;
      if (!body[key].is_string()) throw ApiError(400, std::string(key) + " must be a string");
      into = body[key].get<std::string>();
      for (const char* a : allowed)
        if (into == a) return;
      throw ApiError(400, std::string(key) + ": \"" + into + "\" is not one of the choices");
    };
    text("model", args.model, {"cc", "pcc", "cosserat"});
    text("mapping", args.mapping, {"paper", "cc"});
    text("goal", args.goal, {"closest", "least-bending", "mid-range"});
    if (body.contains("gravity")) {
      if (!body["gravity"].is_boolean()) throw ApiError(400, "gravity must be true or false");
      if (args.model == "cosserat") args.no_gravity = !body["gravity"].get<bool>();
    }
    const bool move =
        body.contains("move") && body["move"].is_boolean() && body["move"].get<bool>();
    if (body.contains("move") && !body["move"].is_boolean())
      throw ApiError(400, "move must be true or false");
    host::ik::IkTarget target;
    target.position_mm = vector3(body, "to", true);
    if (body.contains("direction")) {
      const Eigen::Vector3d d = vector3(body, "direction", false);
      if (!(d.norm() > 1e-9)) throw ApiError(400, "direction must not be zero");
      target.direction = d;
    }
    host::ik::IkSolver solver = makeSolverFromArgs(robot_, args);
    Pose from{};
    bool warm = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      from = last_pose_;
      warm = has_pose_;
    }
    // From the robot's present pose: the closest goal then keeps the motion small.
    const host::ik::IkResult result =
        warm ? solver.solveFrom(target, host::ik::bendingFromPose(robot_.core, from))
             : solver.solve(target);
    json out;
    out["ik"] = ikJson(robot_, result, true);
    out["ik"]["target_mm"] = {target.position_mm.x(), target.position_mm.y(),
                              target.position_mm.z()};
    if (!result.ok()) return out;
    json pose_body = {{"theta1_deg", json::array()},
                      {"theta2_deg", json::array()},
                      {"model", args.model},
                      {"move", move}};
    if (!args.mapping.empty()) pose_body["mapping"] = args.mapping;
    if (args.model == "cosserat") pose_body["gravity"] = !args.no_gravity;
    if (body.contains("teleop")) pose_body["teleop"] = body["teleop"];
    for (int i = 0; i < robot_.segmentCount(); ++i) {
      pose_body["theta1_deg"].push_back(result.pose.theta1_rad[i] * kDegPerRad);
      // The solver's bend lies within the bounds; rounding may leave it a hair outside.
      pose_body["theta2_deg"].push_back(
          std::clamp(result.pose.theta2_rad[i] * kDegPerRad, 0.0,
                     robot_.core.segments[i].max_bend_rad * kDegPerRad));
    }
    out.update(pose(pose_body));
    return out;
  }

  /// Ends a teleoperation session (the page's dead-man key released): the robot stops.
  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      teleop_ = false;
    }
    device_.stop();
  }

  /// The dead-man: a teleoperation loop that goes silent (browser closed, tab hidden, network
  /// gone) stops the robot where it is. Returns true when it fired.
  bool checkDeadman() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!teleop_ || Clock::now() - last_teleop_ < std::chrono::milliseconds(args_.deadman_ms))
        return false;
      teleop_ = false;
      ++deadman_stops_;
    }
    try {
      device_.stop();
    } catch (const RobotCommandError&) {
      // The link is gone: the state says so already.
    }
    return true;
  }

  /// The workspace of `endo workspace` (the paper's exploration) for a model and mapping: the
  /// tip of every motion kept, computed once per pair and kept.
  json workspace(const httplib::Request& req) {
    for (const auto& param : req.params)
      if (param.first != "model" && param.first != "mapping")
        throw ApiError(400, "unknown parameter \"" + param.first + "\" (known: model, mapping)");
    const std::string model = req.has_param("model") ? req.get_param_value("model") : "cc";
    const std::string mapping =
        req.has_param("mapping") ? req.get_param_value("mapping") : robot_.default_mapping;
    if (model != "cc" && model != "pcc" && model != "cosserat")
      throw ApiError(400, "model must be cc, pcc or cosserat");
    if (mapping != "paper" && mapping != "cc") throw ApiError(400, "mapping must be paper or cc");
    std::lock_guard<std::mutex> lock(workspace_mutex_);
    json& cached = workspaces_[model + "/" + mapping];
    if (cached.is_null()) {
      host::ExplorationOptions options;
      options.model = parseShapeModel(model);
      options.mapping = parseMapping(mapping);
      host::WorkspaceStats counted;
      const std::vector<host::WorkspaceSample> samples =
          host::exploreWorkspace(robot_, options, &counted);
      const host::WorkspaceStats stats =
          host::summarize(robot_, samples, host::explorationSize(robot_.core, options), counted);
      json points = json::array();
      for (const host::WorkspaceSample& sample : samples)
        points.push_back({sample.tip_mm.x(), sample.tip_mm.y(), sample.tip_mm.z()});
      cached = {{"model", model},
                {"mapping", mapping},
                {"composed", stats.composed},
                {"reached", stats.reached},
                {"failed_solves", stats.failed_solves},
                {"points_mm", points}};
    }
    return cached;
  }

  json state() {
    json s = device_.state();
    s["live"] = liveShape(s);
    std::lock_guard<std::mutex> lock(mutex_);
    s["teleop"] = teleop_;
    s["deadman_stops"] = deadman_stops_;
    s["model"] = args_.model;
    return s;
  }

  /// The shape the servos' present angles make (read back from the device, or simulated):
  /// their pulls, the constant-curvature configuration they mean (ccPoseFromDisplacements),
  /// its backbone and tip. Null when the robot is relaxed.
  json liveShape(const json& state) const {
    if (!state.contains("servos") || state.value("state", "") == "relaxed") return nullptr;
    host::mechanics::TendonValues pulls;
    for (const json& servo : state["servos"]) {
      const int i = servo["segment"].get<int>(), k = servo["tendon"].get<int>();
      pulls(i, k) = servoAngleToPull_mm(robot_.core.segments[i].tendons[k].servo,
                                        servo["angle_deg"].get<float>());
    }
    const Pose pose = host::mechanics::ccPoseFromDisplacements(robot_, pulls).pose;
    json backbone = json::array();
    for (const Eigen::Vector3d& p : host::backbonePolyline(robot_.core, pose, 8))
      backbone.push_back({p.x(), p.y(), p.z()});
    const Eigen::Vector3d tip = host::tipFrame(robot_.core, pose).translation();
    json t1 = json::array(), t2 = json::array();
    for (int i = 0; i < robot_.segmentCount(); ++i) {
      t1.push_back(pose.theta1_rad[i] * kDegPerRad);
      t2.push_back(pose.theta2_rad[i] * kDegPerRad);
    }
    return {{"theta1_deg", t1},
            {"theta2_deg", t2},
            {"tip_mm", {tip.x(), tip.y(), tip.z()}},
            {"backbone_mm", backbone}};
  }

 private:
  static Eigen::Vector3d vector3(const json& body, const char* key, bool required) {
    if (!body.contains(key)) {
      if (required) throw ApiError(400, std::string("missing ") + key + " ([x, y, z] in mm)");
      return Eigen::Vector3d::Zero();
    }
    const json& v = body[key];
    if (!v.is_array() || v.size() != 3)
      throw ApiError(400, std::string(key) + " must be [x, y, z]");
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
        throw ApiError(400, std::string(key) + " must hold 3 finite numbers");
      out[i] = v[i].get<double>();
    }
    if (out.norm() > 1e5) throw ApiError(400, std::string(key) + " is out of range (|v| > 1e5)");
    return out;
  }

  const host::RobotDescription& robot_;
  const ServeArgs& args_;
  ServeRobot& device_;
  ShapeService shapes_;
  std::mutex mutex_;
  Pose last_pose_{};
  bool has_pose_ = false;
  bool teleop_ = false;
  Clock::time_point last_teleop_{};
  long deadman_stops_ = 0;
  std::mutex workspace_mutex_;
  std::map<std::string, json> workspaces_;
};

json errorJson(const std::string& message) { return {{"error", message}}; }

/// Wraps an API handler: JSON out, every failure an error reply with a message, never a crash.
template <typename F>
httplib::Server::Handler api(F f) {
  return [f](const httplib::Request& req, httplib::Response& res) {
    try {
      res.set_content(f(req).dump(), "application/json");
    } catch (const ApiError& e) {
      res.status = e.status();
      res.set_content(errorJson(e.what()).dump(), "application/json");
    } catch (const UsageError& e) {
      res.status = 400;
      res.set_content(errorJson(e.what()).dump(), "application/json");
    } catch (const RobotCommandError& e) {
      res.status = e.disconnected() ? 503 : 409;
      res.set_content(errorJson(e.what()).dump(), "application/json");
    } catch (const std::exception& e) {
      res.status = 500;
      res.set_content(errorJson(e.what()).dump(), "application/json");
    }
  };
}

/// A body that may be empty (stop, relax) or must be `{}`.
void requireEmptyBody(const httplib::Request& req) {
  if (req.body.find_first_not_of(" \t\r\n") == std::string::npos) return;
  requireKnownFields(parseBody(req.body), {});
}

void runServe(const ServeArgs& args) {
  const host::RobotDescription robot = loadRobot(args.robot_path);
  if (args.rate_hz < 0.5 || args.rate_hz > 50) throw UsageError("--rate must be in 0.5..50 Hz");

  // Signals go to one thread that stops the server; every other thread blocks them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGUSR1);  // the server's own wake-up of the signal thread at the end
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  std::unique_ptr<ServeRobot> device;
  if (args.device.empty()) {
    device = makeSimulatedRobot(robot);
  } else {
    try {
      device = makeDeviceRobot(robot, args.device, args.timeout_ms);
    } catch (const host::SerialError& e) {
      std::fprintf(stderr, "endo: serve: %s\n", e.what());
      throw CLI::RuntimeError(exitCodeFor(e));
    } catch (const host::DeviceError& e) {
      std::fprintf(stderr, "endo: serve: %s\n", e.what());
      throw CLI::RuntimeError(kExitFailed);
    }
  }
  Session session(robot, args, *device);

  // three.js from Debian's libjs-three, read once: the page needs no network.
  std::map<std::string, std::string> vendor;
  for (const auto& [url, file] :
       {std::pair<std::string, std::string>{"/vendor/three.min.js", "/build/three.min.js"},
        {"/vendor/OrbitControls.js", "/examples/js/controls/OrbitControls.js"}}) {
    std::string text;
    if (readFile(args.three_dir + file, text)) {
      vendor[url] = text;
    } else {
      std::fprintf(stderr,
                   "endo: serve: warning: %s%s is missing (install libjs-three): the page "
                   "cannot draw the robot\n",
                   args.three_dir.c_str(), file.c_str());
    }
  }

  httplib::Server server;
  server.new_task_queue = [] { return new httplib::ThreadPool(kThreads); };
  server.set_payload_max_length(kMaxBody);
  std::atomic<bool> stopping{false};
  std::atomic<int> streams{0};
  const auto period = std::chrono::microseconds(static_cast<long>(1e6 / args.rate_hz));

  server.Get("/api/robot", api([&](const httplib::Request&) {
               json j = robotJson(robot);
               j["mode"] = device->mode();
               j["model"] = args.model;
               j["rate_hz"] = args.rate_hz;
               j["deadman_ms"] = args.deadman_ms;
               return j;
             }));
  server.Get("/api/workspace",
             api([&](const httplib::Request& req) { return session.workspace(req); }));
  server.Get("/api/state", api([&](const httplib::Request&) { return session.state(); }));
  server.Post("/api/pose",
              api([&](const httplib::Request& req) { return session.pose(parseBody(req.body)); }));
  server.Post("/api/ik",
              api([&](const httplib::Request& req) { return session.ik(parseBody(req.body)); }));
  server.Post("/api/stop", api([&](const httplib::Request& req) {
                requireEmptyBody(req);
                session.stop();
                return json{{"ok", true}};
              }));
  server.Post("/api/relax", api([&](const httplib::Request& req) {
                requireEmptyBody(req);
                device->relax();
                return json{{"ok", true}};
              }));
  server.Post(
      "/api/gripper", api([&](const httplib::Request& req) {
        const json body = parseBody(req.body);
        requireKnownFields(body, {"action", "angle_deg"});
        std::string argument;
        if (body.contains("action") == body.contains("angle_deg"))
          throw ApiError(400, "give action (\"open\" or \"close\") or angle_deg");
        if (body.contains("action")) {
          if (!body["action"].is_string() ||
              (body["action"] != "open" && body["action"] != "close"))
            throw ApiError(400, "action must be \"open\" or \"close\"");
          argument = body["action"].get<std::string>();
        } else {
          if (!body["angle_deg"].is_number() || !std::isfinite(body["angle_deg"].get<double>()))
            throw ApiError(400, "angle_deg must be a finite number");
          argument = host::formatNumber(body["angle_deg"].get<double>());
        }
        const MoveAnswer move = device->gripper(argument);
        return json{{"ok", true}, {"move_ms", move.move_ms}};
      }));
  server.Post("/api/speed", api([&](const httplib::Request& req) {
                const json body = parseBody(req.body);
                requireKnownFields(body, {"deg_per_s"});
                if (!body.contains("deg_per_s") || !body["deg_per_s"].is_number())
                  throw ApiError(400, "deg_per_s must be a number");
                const double v = body["deg_per_s"].get<double>();
                if (!(v >= 0.1 && v <= 1000)) throw ApiError(400, "deg_per_s must be in 0.1..1000");
                device->speed(v);
                return json{{"ok", true}};
              }));
  server.Get("/api/events", [&](const httplib::Request&, httplib::Response& res) {
    if (streams.load() >= kThreads - kReservedForApi) {
      res.status = 503;
      res.set_content(errorJson("too many event streams open").dump(), "application/json");
      return;
    }
    ++streams;
    res.set_header("Cache-Control", "no-cache");
    auto sequence = std::make_shared<long>(0);
    res.set_chunked_content_provider(
        "text/event-stream",
        [&, sequence](size_t, httplib::DataSink& sink) {
          // The first event at once, then one per period.
          if (*sequence > 0) {
            const Clock::time_point until = Clock::now() + period;
            while (!stopping && Clock::now() < until)
              std::this_thread::sleep_for(
                  std::min<Clock::duration>(until - Clock::now(), std::chrono::milliseconds(20)));
          }
          if (stopping) return false;
          const std::string event = "id: " + std::to_string((*sequence)++) +
                                    "\nevent: state\ndata: " + session.state().dump() + "\n\n";
          return sink.write(event.data(), event.size());
        },
        [&](bool) { --streams; });
  });
  // Static files: only the page's own, by exact name (nothing is read from a path a request
  // names, so no traversal is possible).
  server.Get(".*", [&](const httplib::Request& req, httplib::Response& res) {
    const std::string path = req.path == "/" ? "/index.html" : req.path;
    for (size_t i = 0; i < kWebAssetCount; ++i) {
      if (path == kWebAssets[i].path) {
        res.set_content(reinterpret_cast<const char*>(kWebAssets[i].data), kWebAssets[i].size,
                        contentType(path).c_str());
        return;
      }
    }
    auto v = vendor.find(path);
    if (v != vendor.end()) {
      res.set_content(v->second, "text/javascript; charset=utf-8");
      return;
    }
    res.status = 404;
    res.set_content(errorJson("no such file: " + path).dump(), "application/json");
  });
  server.Post(".*", [](const httplib::Request& req, httplib::Response& res) {
    res.status = 404;
    res.set_content(errorJson("no such endpoint: POST " + req.path).dump(), "application/json");
  });

  int port = args.port;
  if (port == 0) {
    port = server.bind_to_any_port(args.bind);
    if (port < 0) port = 0;
  } else if (!server.bind_to_port(args.bind, port)) {
    port = 0;
  }
  if (port <= 0) {
    std::fprintf(stderr, "endo: serve: cannot listen on %s:%d\n", args.bind.c_str(), args.port);
    throw CLI::RuntimeError(kExitFailed);
  }
  std::printf("endo serve: http://%s:%d/ (robot %s, %s%s, model %s); Ctrl-C stops\n",
              args.bind.c_str(), port, robot.name.c_str(), device->mode(),
              args.device.empty() ? "" : (" on " + args.device).c_str(), args.model.c_str());
  std::fflush(stdout);

  std::thread signal_thread([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    stopping = true;
    server.stop();
  });
  // The device's read-back and the teleoperation dead-man, at the event rate.
  std::thread poller([&] {
    while (!stopping) {
      const Clock::time_point next = Clock::now() + period;
      try {
        device->poll();
      } catch (const RobotCommandError&) {
        // A lost link shows in the state; a refused status line is retried next period.
      }
      if (session.checkDeadman())
        std::fprintf(stderr, "endo: serve: teleoperation went silent: robot stopped\n");
      while (!stopping && Clock::now() < next)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  server.listen_after_bind();
  stopping = true;
  // listen_after_bind() also returns on its own (a socket error): wake the signal thread.
  pthread_kill(signal_thread.native_handle(), SIGUSR1);
  signal_thread.join();
  poller.join();
  std::printf("endo serve: stopped\n");
}

}  // namespace

void addServeCommand(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  auto* cmd = app.add_subcommand(
      "serve",
      "The robot in the browser: a 3D view, sliders, IK target and teleoperation over a JSON "
      "API with live state (docs/serve.md)");
  addRobotOption(cmd, args->robot_path);
  cmd->add_option("--device", args->device,
                  "Drive the robot on this serial port (a board or the twin's pty); without: a "
                  "simulated robot");
  cmd->add_option("--model", args->model,
                  "Model of the predicted shape: cc, pcc or cosserat (with gravity)")
      ->check(CLI::IsMember({"cc", "pcc", "cosserat"}))
      ->capture_default_str();
  cmd->add_option("--port", args->port, "TCP port (0: any free port, printed)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  cmd->add_option("--bind", args->bind, "Address to listen on (other machines: 0.0.0.0)")
      ->capture_default_str();
  cmd->add_option("--rate", args->rate_hz, "State events per second (and device polls)")
      ->capture_default_str();
  cmd->add_option("--deadman-ms", args->deadman_ms,
                  "A teleoperation loop silent this long stops the robot")
      ->check(CLI::Range(50, 10000))
      ->capture_default_str();
  cmd->add_option("--timeout-ms", args->timeout_ms, "Longest wait for a reply from the device")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--three-dir", args->three_dir, "Where three.js is (Debian's libjs-three)")
      ->capture_default_str();
  cmd->callback([args] { runServe(*args); });
}

}  // namespace endo::tool
