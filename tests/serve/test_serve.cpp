// `endo serve` as a browser uses it: the real binary on a free port, every endpoint through
// cpp-httplib's client. Values must be the host library's (FK, servo targets, TipPredictor,
// IK), bad input a 400 with a message and nothing moved, only the page's own files served, the
// event stream delivering state, the dead-man stopping a silent teleoperation, and with
// --device the twin's read-back arriving in /api/state.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "endo/core/actuation.h"
#include "endo/core/angles.h"
#include "endo/core/mapping.h"
#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/tip_predictor.hpp"
#include "endo/host/robot_description.hpp"
#include "endo/host/workspace.hpp"

// After Eigen: <resolv.h>, which httplib.h includes, defines _res, a name in Eigen's headers.
#include <httplib.h>

namespace {

using nlohmann::json;
const std::string kEndo = std::string(ENDO_BINARY_DIR) + "/endo";
const std::string kTwin = std::string(ENDO_BINARY_DIR) + "/endo-twin";
const std::string kFirmware =
    std::string(ENDO_BINARY_DIR) + "/twin/firmware/SerialControl/SerialControl.elf";

bool exists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A child process with stdout and stderr in files of a fresh folder.
struct Child {
  pid_t pid = -1;
  std::string out, err;
  void start(const std::vector<std::string>& argv, const std::string& dir,
             const std::string& name) {
    out = dir + "/" + name + ".out";
    err = dir + "/" + name + ".err";
    pid = fork();
    if (pid == 0) {
      if (!std::freopen(out.c_str(), "w", stdout) || !std::freopen(err.c_str(), "w", stderr))
        _exit(126);
      std::vector<char*> args;
      for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  /// SIGTERM, then the exit status (-1: did not exit normally).
  int stop() {
    if (pid <= 0) return -1;
    kill(pid, SIGTERM);
    int status = 0;
    waitpid(pid, &status, 0);
    pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
};

class Serve : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(exists(kEndo)) << "build endo first";
    char tmpl[] = "/tmp/endo-serve-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir = tmpl;
    desc = endo::host::loadRobotDescription(endo::host::defaultRobotPath());
  }
  void TearDown() override {
    if (server.pid > 0) {
      EXPECT_EQ(server.stop(), 0) << slurp(server.err);
      EXPECT_NE(slurp(server.out).find("endo serve: stopped"), std::string::npos);
    }
    if (twin.pid > 0) twin.stop();
    if (!dir.empty()) std::system(("rm -rf '" + dir + "'").c_str());
  }

  /// Starts `endo serve --port 0 ARGS` and connects a client to the port it prints.
  void startServer(std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {kEndo, "serve", "--port", "0"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    server.start(argv, dir, "serve");
    const std::regex address("http://127\\.0\\.0\\.1:([0-9]+)/");
    for (int i = 0; i < 200 && port == 0; ++i) {
      std::smatch m;
      const std::string text = slurp(server.out);
      if (std::regex_search(text, m, address)) port = std::stoi(m[1]);
      if (port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_NE(port, 0) << "endo serve printed no address: " << slurp(server.err);
    client = std::make_unique<httplib::Client>("127.0.0.1", port);
    client->set_read_timeout(30, 0);
  }

  json get(const std::string& path, int expect = 200) {
    auto res = client->Get(path.c_str());
    EXPECT_TRUE(res) << path;
    if (!res) return nullptr;
    EXPECT_EQ(res->status, expect) << path << ": " << res->body;
    return json::parse(res->body);
  }
  json post(const std::string& path, const json& body, int expect = 200) {
    return postText(path, body.dump(), expect);
  }
  json postText(const std::string& path, const std::string& body, int expect) {
    auto res = client->Post(path.c_str(), body, "application/json");
    EXPECT_TRUE(res) << path;
    if (!res) return nullptr;
    EXPECT_EQ(res->status, expect) << path << " " << body << ": " << res->body;
    json j = json::parse(res->body, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << res->body;
    return j;
  }

  endo::Pose pose(const std::vector<double>& t1, const std::vector<double>& t2) const {
    endo::Pose p = endo::straightPose();
    for (size_t i = 0; i < t1.size(); ++i) {
      p.theta1_rad[i] = static_cast<float>(t1[i] * endo::kRadPerDeg);
      p.theta2_rad[i] = static_cast<float>(t2[i] * endo::kRadPerDeg);
    }
    return p;
  }

  endo::Mapping mapping() const {
    return desc.default_mapping == "cc" ? endo::Mapping::kConstantCurvature : endo::Mapping::kPaper;
  }

  std::string dir;
  endo::host::RobotDescription desc;
  Child server, twin;
  int port = 0;
  std::unique_ptr<httplib::Client> client;
};

Eigen::Vector3d vec(const json& v) {
  return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}

TEST_F(Serve, RobotGeometryIsTheRobotFiles) {
  startServer();
  const json r = get("/api/robot");
  ASSERT_EQ(r["segments"].size(), static_cast<size_t>(desc.segmentCount()));
  EXPECT_EQ(r["mode"], "simulated");
  for (int i = 0; i < desc.segmentCount(); ++i) {
    const endo::SegmentConfig& s = desc.core.segments[i];
    const json& seg = r["segments"][i];
    EXPECT_EQ(seg["disc_count"].get<int>(), s.disc_count);
    EXPECT_NEAR(seg["length_mm"].get<double>(), endo::segmentLength_mm(s), 1e-9);
    ASSERT_EQ(seg["tendons"].size(), static_cast<size_t>(s.tendon_count));
    for (int k = 0; k < s.tendon_count; ++k) {
      EXPECT_NEAR(seg["tendons"][k]["angle_deg"].get<double>(),
                  s.tendons[k].angle_rad * endo::kDegPerRad, 1e-9);
      EXPECT_NEAR(seg["tendons"][k]["offset_mm"].get<double>(), s.tendons[k].offset_mm, 1e-9);
      EXPECT_EQ(seg["tendons"][k]["channel"].get<int>(), s.tendons[k].servo.channel);
    }
  }
}

TEST_F(Serve, PoseShapesAreTheLibrarys) {
  startServer();
  const std::vector<double> t1 = {0, 90, 200}, t2 = {30, 45, 20};
  const json a = post("/api/pose", {{"theta1_deg", t1}, {"theta2_deg", t2}, {"move", false}});
  ASSERT_TRUE(a.contains("commanded"));
  EXPECT_FALSE(a["moved"].get<bool>());
  const endo::Pose p = pose(t1, t2);
  const endo::host::SpineFrames fk = endo::host::forwardKinematics(desc.core, p);
  const json& discs = a["commanded"]["discs"];
  ASSERT_EQ(discs.size(), fk.discs.size());
  for (size_t d = 0; d < fk.discs.size(); ++d) {
    EXPECT_LT((vec(discs[d]["position_mm"]) - fk.discs[d].translation()).norm(), 1e-9) << d;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(discs[d]["rotation"][r][c].get<double>(), fk.discs[d].linear()(r, c), 1e-12);
  }
  EXPECT_LT((vec(a["commanded"]["tip"]["position_mm"]) - fk.tip.translation()).norm(), 1e-9);
  // Each tendon ends in its hole of the last disc of its segment.
  for (const json& t : a["commanded"]["tendons"]) {
    const int i = t["segment"], k = t["tendon"];
    const endo::TendonConfig& tc = desc.core.segments[i].tendons[k];
    size_t last = 0;
    for (size_t d = 0; d < fk.discs.size(); ++d)
      if (fk.segment_of_disc[d] == i) last = d;
    const Eigen::Vector3d hole =
        fk.discs[last] * Eigen::Vector3d(tc.offset_mm * std::cos(tc.angle_rad),
                                         tc.offset_mm * std::sin(tc.angle_rad), 0);
    EXPECT_LT((vec(t["path_mm"].back()) - hole).norm(), 1e-9);
    EXPECT_NEAR(vec(t["path_mm"].front()).z(), 0, 1e-12);  // from the base plate
  }
  // Servo commands: the core's mapping and servo arithmetic.
  endo::TendonPulls pulls{};
  ASSERT_EQ(endo::tendonPulls(mapping(), desc.core, p, pulls), endo::MappingStatus::kOk);
  endo::ServoTargets servos{};
  endo::pullsToServoTargets(desc.core, pulls, servos);
  EXPECT_EQ(a["clamped"].get<int>(), servos.clamped_count);
  for (int i = 0; i < desc.segmentCount(); ++i)
    for (int k = 0; k < desc.core.segments[i].tendon_count; ++k) {
      const json& t = a["segments"][i]["tendons"][k];
      EXPECT_NEAR(t["servo_deg"].get<double>(), servos.servo[i][k].angle_deg, 1e-6);
      EXPECT_EQ(t["ticks"].get<int>(), servos.servo[i][k].ticks);
    }
  // Predicted (cc): the library's TipPredictor for the same command.
  endo::host::mechanics::TipPredictorOptions options;
  options.record_shape = true;
  endo::host::mechanics::TipPredictor predictor(desc, endo::host::ShapeModel::kConstantCurvature,
                                                options);
  const auto prediction = predictor.predictFromPose(p, mapping());
  ASSERT_TRUE(prediction.ok());
  ASSERT_TRUE(a["predicted"]["ok"].get<bool>());
  EXPECT_LT((vec(a["predicted"]["tip"]["position_mm"]) - prediction.tip.translation()).norm(),
            1e-9);
}

TEST_F(Serve, CosseratPredictionWithAndWithoutGravity) {
  startServer({"--model", "cosserat"});
  const std::vector<double> t1 = {0, 0, 0}, t2 = {40, 0, 0};
  const json with = post("/api/pose", {{"theta1_deg", t1}, {"theta2_deg", t2}, {"move", false}});
  const json without = post(
      "/api/pose", {{"theta1_deg", t1}, {"theta2_deg", t2}, {"move", false}, {"gravity", false}});
  ASSERT_TRUE(with["predicted"]["ok"].get<bool>()) << with["predicted"]["message"];
  ASSERT_TRUE(without["predicted"]["ok"].get<bool>());
  EXPECT_TRUE(with["predicted"]["gravity"].get<bool>());
  EXPECT_FALSE(without["predicted"]["gravity"].get<bool>());
  endo::host::mechanics::TipPredictorOptions options;
  endo::host::mechanics::TipPredictor predictor(desc, endo::host::ShapeModel::kCosserat, options);
  const auto expected = predictor.predictFromPose(pose(t1, t2), mapping());
  ASSERT_TRUE(expected.ok());
  const Eigen::Vector3d tip = vec(with["predicted"]["tip"]["position_mm"]);
  EXPECT_LT((tip - expected.tip.translation()).norm(), 1e-3);
  // Gravity sags a bent spine: the two predictions differ.
  EXPECT_GT((tip - vec(without["predicted"]["tip"]["position_mm"])).norm(), 1e-3);
}

TEST_F(Serve, BadRequestsAre400AndMoveNothing) {
  startServer();
  const json three = {0, 0, 0};
  struct Case {
    std::string path, body, mentions;
  };
  const std::vector<Case> cases = {
      {"/api/pose", "{bad", "bad JSON"},
      {"/api/pose", "[1, 2]", "JSON object"},
      {"/api/pose", R"({"theta1_deg":[0,0],"theta2_deg":[0,0,0]})", "theta1_deg"},
      {"/api/pose", R"({"theta1_deg":[0,0,0],"theta2_deg":[0,95,0]})", "theta2_deg[1]"},
      {"/api/pose", R"({"theta1_deg":[0,0,0],"theta2_deg":[0,-1,0]})", "theta2_deg[1]"},
      {"/api/pose", R"({"theta1_deg":[0,400,0],"theta2_deg":[0,0,0]})", "theta1_deg[1]"},
      {"/api/pose", R"({"theta1_deg":[0,"x",0],"theta2_deg":[0,0,0]})", "theta1_deg[1]"},
      {"/api/pose", R"({"theta1_deg":[0,0,0],"theta2_deg":[0,0,0],"speed":3})",
       "unknown field \"speed\""},
      {"/api/pose", R"({"theta1_deg":[0,0,0],"theta2_deg":[0,0,0],"mapping":"wrong"})", "mapping"},
      {"/api/pose", R"({"theta1_deg":[0,0,0],"theta2_deg":[0,0,0],"model":"fem"})", "model"},
      {"/api/pose", R"({"theta1_deg":[0,0,0],"theta2_deg":[0,0,0],"move":1})", "move"},
      {"/api/pose", R"({"theta1_deg":[0,0,0],"theta2_deg":[0,0,0],"speed_deg_per_s":0})",
       "speed_deg_per_s"},
      {"/api/pose", R"({"theta1_deg":[0,0,0],"theta2_deg":[0,0,1e400]})", "bad JSON"},
      {"/api/ik", R"({})", "missing to"},
      {"/api/ik", R"({"to":[1,2]})", "to must be"},
      {"/api/ik", R"({"to":[1,2,"z"]})", "finite"},
      {"/api/ik", R"({"to":[0,0,100],"goal":"fastest"})", "goal"},
      {"/api/ik", R"({"to":[0,0,100],"direction":[0,0,0]})", "direction"},
      {"/api/gripper", R"({})", "action"},
      {"/api/gripper", R"({"action":"wave"})", "action"},
      {"/api/gripper", R"({"action":"open","angle_deg":3})", "action"},
      {"/api/speed", R"({"deg_per_s":-4})", "deg_per_s"},
      {"/api/stop", R"({"now":true})", "unknown field"},
      {"/api/relax", R"(nonsense)", "bad JSON"},
  };
  for (const Case& c : cases) {
    const json j = postText(c.path, c.body, 400);
    ASSERT_TRUE(j.contains("error")) << c.body;
    EXPECT_NE(j["error"].get<std::string>().find(c.mentions), std::string::npos)
        << c.path << " " << c.body << ": " << j["error"];
  }
  // Out of range for the robot: the gripper refuses an angle past its limits (409).
  post("/api/gripper", {{"angle_deg", 500}}, 409);
  // A body over the limit is refused by the server, not parsed.
  auto big = client->Post("/api/pose", std::string(100000, ' '), "application/json");
  ASSERT_TRUE(big);
  EXPECT_EQ(big->status, 413);
  // Nothing moved: the robot is still relaxed with no pose.
  const json s = get("/api/state");
  EXPECT_EQ(s["state"], "relaxed");
  EXPECT_TRUE(s["pose"].is_null());
  EXPECT_EQ(post("/api/nothing", json::object(), 404)["error"],
            "no such endpoint: POST /api/nothing");
}

TEST_F(Serve, OnlyThePagesOwnFilesAreServed) {
  startServer();
  auto page = client->Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("/app.js"), std::string::npos);
  EXPECT_NE(page->get_header_value("Content-Type").find("text/html"), std::string::npos);
  for (const char* asset : {"/app.js", "/style.css", "/index.html"}) {
    auto res = client->Get(asset);
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200) << asset;
  }
  if (exists("/usr/share/javascript/three/build/three.min.js")) {
    auto three = client->Get("/vendor/three.min.js");
    ASSERT_TRUE(three);
    EXPECT_EQ(three->status, 200);
    EXPECT_GT(three->body.size(), 100000u);
  }
  for (const char* path :
       {"/../../../../etc/passwd", "/%2e%2e/%2e%2e/%2e%2e/etc/passwd",
        "/vendor/../../../../etc/passwd", "/..%2f..%2f..%2fetc%2fpasswd", "//etc/passwd",
        "/app.js/../../../etc/passwd", "/CMakeLists.txt", "/web/app.js", "/vendor/three.js"}) {
    auto res = client->Get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_EQ(res->status, 404) << path;
    EXPECT_EQ(res->body.find("root:"), std::string::npos) << path;
  }
}

TEST_F(Serve, IkAnswersReachTheTargetByTheLibrarysFk) {
  startServer();
  const endo::Pose known = pose({30, 120, 250}, {35, 25, 40});
  const Eigen::Vector3d goal = endo::host::tipFrame(desc.core, known).translation();
  const json a = post("/api/ik", {{"to", {goal.x(), goal.y(), goal.z()}}});
  ASSERT_EQ(a["ik"]["status"], "ok") << a["ik"]["message"];
  EXPECT_FALSE(a["moved"].get<bool>());
  std::vector<double> t1, t2;
  for (const json& v : a["pose"]["theta1_deg"]) t1.push_back(v);
  for (const json& v : a["pose"]["theta2_deg"]) t2.push_back(v);
  const Eigen::Vector3d tip = endo::host::tipFrame(desc.core, pose(t1, t2)).translation();
  EXPECT_LT((tip - goal).norm(), 0.05);
  EXPECT_LT((vec(a["commanded"]["tip"]["position_mm"]) - tip).norm(), 1e-9);
  // Out of reach: the answer names the nearest reachable point, and nothing moves.
  const json far = post("/api/ik", {{"to", {0, 0, 400}}, {"move", true}});
  EXPECT_EQ(far["ik"]["status"], "unreachable");
  EXPECT_TRUE(far["ik"].contains("nearest_mm"));
  EXPECT_FALSE(far.contains("moved"));
  EXPECT_EQ(get("/api/state")["state"], "relaxed");
}

TEST_F(Serve, WorkspaceIsTheLibrarysExploration) {
  startServer();
  const json w = get("/api/workspace?model=cc");
  endo::host::ExplorationOptions options;
  options.mapping = mapping();
  const auto samples = endo::host::exploreWorkspace(desc, options, nullptr);
  EXPECT_EQ(w["composed"].get<long>(), endo::host::explorationSize(desc.core, options));
  EXPECT_EQ(w["reached"].get<size_t>(), samples.size());
  EXPECT_GT(samples.size(), 0u);
  ASSERT_EQ(w["points_mm"].size(), samples.size());
  for (size_t n = 0; n < samples.size(); n += 97)
    EXPECT_LT((vec(w["points_mm"][n]) - samples[n].tip_mm).norm(), 1e-9) << n;
  EXPECT_NE(get("/api/workspace?colour=red", 400)["error"].get<std::string>().find("colour"),
            std::string::npos);
  get("/api/workspace?model=fem", 400);
}

TEST_F(Serve, SimulatedMoveStopAndRelax) {
  startServer();
  const std::vector<double> t1 = {0, 90, 180}, t2 = {30, 30, 30};
  const json a =
      post("/api/pose", {{"theta1_deg", t1}, {"theta2_deg", t2}, {"speed_deg_per_s", 30}});
  EXPECT_TRUE(a["moved"].get<bool>());
  EXPECT_GT(a["move"]["move_ms"].get<double>(), 500);
  json s = get("/api/state");
  EXPECT_EQ(s["state"], "moving");
  EXPECT_NEAR(s["pose"]["theta2_deg"][1].get<double>(), 30, 1e-4);
  for (const json& servo : s["servos"]) {
    const int i = servo["segment"], k = servo["tendon"];
    EXPECT_NEAR(servo["target_deg"].get<double>(),
                a["segments"][i]["tendons"][k]["servo_deg"].get<double>(), 1e-9);
  }
  post("/api/stop", json::object());
  const json held = get("/api/state");
  EXPECT_EQ(held["state"], "holding");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const json later = get("/api/state");
  for (size_t n = 0; n < held["servos"].size(); ++n)
    EXPECT_EQ(held["servos"][n]["angle_deg"], later["servos"][n]["angle_deg"]);
  EXPECT_FALSE(later["live"].is_null());
  post("/api/gripper", {{"action", "close"}});
  post("/api/relax", json::object());
  s = get("/api/state");
  EXPECT_EQ(s["state"], "relaxed");
  EXPECT_TRUE(s["pose"].is_null());
}

TEST_F(Serve, EventStreamDeliversStateAtTheRate) {
  startServer({"--rate", "20"});
  std::string received;
  int events = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto res = client->Get("/api/events", [&](const char* data, size_t length) {
    received.append(data, length);
    size_t at = 0;
    events = 0;
    while ((at = received.find("event: state\ndata: ", at)) != std::string::npos) {
      ++events;
      ++at;
    }
    return events < 5;  // then hang up, as a closed tab does
  });
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(events, 5);
  EXPECT_LT(seconds, 2.0);  // 5 events at 20 Hz: about 0.2 s
  const size_t data = received.find("data: ");
  const json first = json::parse(received.substr(data + 6, received.find('\n', data) - data - 6));
  EXPECT_EQ(first["mode"], "simulated");
  EXPECT_TRUE(first.contains("servos"));
  // The server still answers after the viewer left.
  EXPECT_EQ(get("/api/state")["mode"], "simulated");
}

TEST_F(Serve, DeadManStopsASilentTeleoperation) {
  startServer({"--deadman-ms", "200"});
  const json a = post("/api/pose", {{"theta1_deg", {0, 0, 0}},
                                    {"theta2_deg", {60, 60, 60}},
                                    {"teleop", true},
                                    {"speed_deg_per_s", 5}});
  EXPECT_GT(a["move"]["move_ms"].get<double>(), 2000);
  EXPECT_TRUE(get("/api/state")["teleop"].get<bool>());
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  const json s = get("/api/state");
  EXPECT_EQ(s["deadman_stops"].get<int>(), 1);
  EXPECT_FALSE(s["teleop"].get<bool>());
  EXPECT_EQ(s["state"], "holding");  // stopped on the way, not arrived
}

TEST_F(Serve, DeviceReadBackArrivesInTheState) {
  if (!exists(kTwin) || !exists(kFirmware)) GTEST_SKIP() << "endo-twin or its firmware not built";
  const std::string link = dir + "/tty";
  twin.start({kTwin, kFirmware, "--pty-link", link}, dir, "twin");
  for (int i = 0; i < 200 && !exists(link); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(exists(link)) << slurp(twin.err);
  startServer({"--device", link, "--rate", "5"});
  EXPECT_EQ(get("/api/robot")["mode"], "device");
  const std::vector<double> t1 = {0, 90, 180}, t2 = {20, 15, 10};
  const json a =
      post("/api/pose", {{"theta1_deg", t1}, {"theta2_deg", t2}, {"speed_deg_per_s", 200}});
  ASSERT_TRUE(a["moved"].get<bool>());
  endo::TendonPulls pulls{};
  ASSERT_EQ(endo::tendonPulls(mapping(), desc.core, pose(t1, t2), pulls), endo::MappingStatus::kOk);
  endo::ServoTargets targets{};
  endo::pullsToServoTargets(desc.core, pulls, targets);
  // The twin's firmware reads back the targets the host computes (0.01 deg resolution).
  json s;
  bool arrived = false;
  for (int i = 0; i < 100 && !arrived; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    s = get("/api/state");
    arrived = s["state"] == "holding";
  }
  ASSERT_TRUE(arrived) << s.dump();
  EXPECT_TRUE(s["connected"].get<bool>());
  EXPECT_NE(s["firmware"].get<std::string>().find("endo-fw"), std::string::npos);
  for (const json& servo : s["servos"]) {
    const int i = servo["segment"], k = servo["tendon"];
    EXPECT_NEAR(servo["target_deg"].get<double>(), targets.servo[i][k].angle_deg, 0.011);
    EXPECT_NEAR(servo["angle_deg"].get<double>(), targets.servo[i][k].angle_deg, 0.011);
  }
  EXPECT_EQ(s["i2c_errors"].get<long>(), 0);
  post("/api/stop", json::object());
  post("/api/relax", json::object());
  // The device goes away: the state says so, commands answer 503, the server stays up.
  twin.stop();
  bool lost = false;
  for (int i = 0; i < 100 && !lost; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    lost = !get("/api/state")["connected"].get<bool>();
  }
  EXPECT_TRUE(lost);
  EXPECT_FALSE(get("/api/state")["error"].get<std::string>().empty());
  post("/api/pose", {{"theta1_deg", t1}, {"theta2_deg", t2}}, 503);
}

}  // namespace
