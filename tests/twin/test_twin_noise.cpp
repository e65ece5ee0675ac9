// The link under noise (firmware issue 14, section 3): the real SerialControl firmware in the
// twin, a host line that corrupts bytes and drops whole lines, and the host's ProtocolClient in
// strict mode streaming poses within the firmware's in-flight budget. Nothing damaged may be
// executed, no line may be executed twice or lost, no servo may pass its limits, and the
// firmware must never reset.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "endo/core/mapping.h"
#include "endo/host/protocol_client.hpp"
#include "endo/host/robot_description.hpp"
#include "firmware_image.hpp"
#include "running_twin.hpp"

using namespace endo::twin;
using endo::host::ClientOptions;
using endo::host::ProtocolClient;
using endo::host::Reply;
using endo::host::SerialPort;
using endo::twin::test::exists;
using endo::twin::test::firmwareElf;
using endo::twin::test::RunningTwin;

namespace {

struct SoakResult {
  long lines = 0, moves_ok = 0, refused = 0, answers_lost = 0;
  long resends = 0, stale = 0, resets = 0;
  double seconds = 0;
  std::vector<double> status_latency_ms;
  LineNoiseStats noise;
  std::string last_pose;                   ///< `pose` query at the end
  std::vector<double> expected_last_pose;  ///< the last pose streamed, deg
};

/// The i-th pose of the stream: every segment swept through directions and bends in range.
std::vector<double> poseNumber(long i) {
  std::vector<double> pose;
  for (int s = 0; s < 3; ++s) {
    pose.push_back(std::fmod(37.0 * static_cast<double>(i) + 120.0 * s, 360.0));
    pose.push_back(std::fmod(7.0 * static_cast<double>(i) + 11.0 * s, 60.0));
  }
  return pose;
}

std::string poseLine(const std::vector<double>& pose) {
  std::string line = "pose";
  for (double v : pose) line += " " + endo::host::formatNumber(v);
  return line;
}

/// Streams `count` lines (poses, every 50th a `status`) through a noisy link.
SoakResult soak(long count, double corrupt_per_byte, double drop_per_line, double pace) {
  const endo::host::RobotDescription desc =
      endo::host::loadRobotDescription(endo::host::defaultRobotPath());
  TwinOptions o;
  o.firmware_elf = firmwareElf();
  o.robot = desc.core;
  o.have_robot = true;
  o.input_noise.corrupt_per_byte = corrupt_per_byte;
  o.input_noise.drop_per_line = drop_per_line;
  o.input_noise.seed = 20261218;
  RunningTwin board(o, pace);
  SoakResult r;
  {
    SerialPort port = SerialPort::open(board.path());
    port.waitForBoot(300, 3000);
    ClientOptions co;
    co.strict = true;
    co.resends = 8;
    ProtocolClient client(port, co);
    client.call("speed 352.9");  // full speed: the stream, not the servos, sets the pace
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::chrono::steady_clock::time_point> submitted;
    std::vector<bool> is_status;
    long taken = 0;
    auto take = [&]() {
      const Reply reply = client.nextReply();
      const size_t k = static_cast<size_t>(taken++);
      for (const std::string& n : reply.notices)
        if (n.find("ready") != std::string::npos) ++r.resets;  // a boot banner: a reset
      if (reply.answer_lost) ++r.answers_lost;
      if (is_status[k]) {
        r.status_latency_ms.push_back(std::chrono::duration<double, std::milli>(
                                          std::chrono::steady_clock::now() - submitted[k])
                                          .count());
        EXPECT_TRUE(reply.ok) << reply.final_line;
      } else if (reply.ok && reply.data.rfind("move ", 0) == 0) {
        ++r.moves_ok;
      } else if (!reply.answer_lost) {
        ++r.refused;
        ADD_FAILURE() << "pose " << k << " answered `" << reply.final_line << "`";
      }
    };
    for (long i = 0; i < count; ++i) {
      const bool status = i % 50 == 49;
      const std::vector<double> pose = poseNumber(i);
      if (!status) r.expected_last_pose = pose;
      submitted.push_back(std::chrono::steady_clock::now());
      is_status.push_back(status);
      client.submit(status ? "status" : poseLine(pose));
      while (client.pending() > 2) take();  // keep a couple in flight, take answers as they come
    }
    while (client.pending() > 0) take();
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.last_pose = client.call("pose");
    r.lines = client.stats().lines;
    r.resends = client.stats().resends;
    r.stale = client.stats().stale_answers;
    client.close();
  }
  board.stopAndClose();
  r.noise = board.twin().noiseStats();
  return r;
}

void expectSurvived(const SoakResult& r, long count) {
  EXPECT_EQ(r.resets, 0) << "the firmware reset";
  EXPECT_EQ(r.refused, 0);
  EXPECT_EQ(r.moves_ok + r.answers_lost + static_cast<long>(r.status_latency_ms.size()), count)
      << "every line answered once, in order";
  // `pose` reads back the last commanded pose: none was lost or executed out of order.
  const std::vector<double>& want = r.expected_last_pose;
  std::vector<double> got;
  for (const char* p = r.last_pose.c_str(); *p;) {
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    if (end == p) break;
    got.push_back(v);
    p = end;
  }
  ASSERT_EQ(got.size(), want.size()) << r.last_pose;
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], 0.05) << i;
  std::vector<double> lat = r.status_latency_ms;
  std::sort(lat.begin(), lat.end());
  std::printf(
      "noise soak: %ld lines in %.1f s (%.0f lines/s); host sent %llu bytes, %llu corrupted, "
      "%llu of %llu lines dropped; %ld resends, %ld stale answers skipped, %ld answers lost; "
      "status latency median %.1f ms, max %.1f ms\n",
      count, r.seconds, static_cast<double>(count) / r.seconds,
      static_cast<unsigned long long>(r.noise.bytes),
      static_cast<unsigned long long>(r.noise.corrupted_bytes),
      static_cast<unsigned long long>(r.noise.dropped_lines),
      static_cast<unsigned long long>(r.noise.lines), r.resends, r.stale, r.answers_lost,
      lat.empty() ? 0.0 : lat[lat.size() / 2], lat.empty() ? 0.0 : lat.back());
}

}  // namespace

TEST(LinkNoise, StreamedPosesSurviveCorruptedBytesAndDroppedLines) {
  if (!exists(firmwareElf())) GTEST_SKIP() << "SerialControl firmware not built in this tree";
  // Three times the rates, so a short run meets every kind of damage many times.
  const long count = 1000;
  const SoakResult r = soak(count, 3e-3, 3e-3, 8);
  expectSurvived(r, count);
  EXPECT_GT(r.noise.corrupted_bytes, 30u);
  EXPECT_GE(r.noise.dropped_lines, 1u);
  EXPECT_GT(r.resends, 20);
}

// The soak: 100,000 lines, one byte in 1,000 corrupted, one line in 1,000 dropped, the
// twin in real time (latencies are real). About ten minutes: CTest `twin_noise_soak`, label
// slow (`ctest --test-dir build -R twin_noise_soak`).
TEST(LinkNoiseSoak, DISABLED_HundredThousandLines) {
  if (!exists(firmwareElf())) GTEST_SKIP() << "SerialControl firmware not built in this tree";
  const long count = 100000;
  const SoakResult r = soak(count, 1e-3, 1e-3, 1);
  expectSurvived(r, count);
}
