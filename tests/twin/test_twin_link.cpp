// The real SerialControl firmware in the twin, tried as an adversarial host would (firmware
// issue 14, section 0): bursts with and without the in-flight budget, sequence numbers after
// every kind of refusal, raw and gripper commands during a move, and the minor items
// (separator-only lines, a tripped watchdog in status, pose after a calibration change).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "endo/core/actuation.h"
#include "endo/core/mapping.h"
#include "endo/host/protocol_client.hpp"
#include "endo/host/robot_description.hpp"
#include "endo/twin/twin.hpp"
#include "firmware_image.hpp"

using namespace endo::twin;
using endo::host::ReplyLineKind;

namespace {

using endo::twin::test::exists;
using endo::twin::test::firmwareElf;

class Link : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!exists(firmwareElf())) GTEST_SKIP() << "SerialControl firmware not built in this tree";
    desc = endo::host::loadRobotDescription(endo::host::defaultRobotPath());
    TwinOptions o;
    o.firmware_elf = firmwareElf();
    o.robot = desc.core;
    o.have_robot = true;
    twin = std::make_unique<Twin>(o);
    ASSERT_TRUE(twin->runUntilOutput("ready", 3e6)) << twin->uartOutput();
    twin->runFor_us(20000);
    banner = twin->takeUartOutput();
  }

  /// Complete lines the firmware sent since the last call (notices in `notices`).
  std::vector<std::string> finals() {
    pending += twin->takeUartOutput();
    std::vector<std::string> out;
    for (size_t nl; (nl = pending.find('\n')) != std::string::npos;) {
      std::string l = pending.substr(0, nl);
      pending.erase(0, nl + 1);
      if (!l.empty() && l.back() == '\r') l.pop_back();
      const ReplyLineKind kind = endo::host::classifyReplyLine(l);
      if (kind == ReplyLineKind::kOk || kind == ReplyLineKind::kError) {
        out.push_back(l);
      } else {
        notices += l + "\n";
      }
    }
    return out;
  }

  /// Sends a line, runs until its ok/error line.
  std::string command(const std::string& line, double max_us = 500000) {
    twin->writeUart(line + "\n");
    const double end_s = twin->time_s() + max_us * 1e-6;
    while (twin->time_s() < end_s) {
      twin->runFor_us(200);
      const std::vector<std::string> got = finals();
      if (!got.empty()) {
        EXPECT_EQ(got.size(), 1u) << line;
        return got.front();
      }
    }
    ADD_FAILURE() << "no reply to " << line;
    return "";
  }

  /// Runs until the firmware has been silent for quiet_us; returns every final line.
  std::vector<std::string> drain(double quiet_us = 100000) {
    std::vector<std::string> out;
    double quiet = 0;
    while (quiet < quiet_us) {
      twin->runFor_us(1000);
      const std::vector<std::string> got = finals();
      quiet = got.empty() && twin->pendingUartInput() == 0 ? quiet + 1000 : 0;
      out.insert(out.end(), got.begin(), got.end());
    }
    return out;
  }

  /**
   * Streams lines the way a program that keeps to the budget does: a line goes out only while
   * the bytes sent and not yet answered stay within `budget` (one at a time when nothing is
   * in flight). Returns the replies in order.
   */
  std::vector<std::string> stream(const std::vector<std::string>& lines, size_t budget) {
    std::vector<std::string> replies;
    std::deque<size_t> inflight;  // byte counts of the lines awaiting their answers
    size_t bytes = 0, next = 0;
    const double end_s = twin->time_s() + 60;
    while (replies.size() < lines.size() && twin->time_s() < end_s) {
      while (next < lines.size() &&
             (inflight.empty() || bytes + lines[next].size() + 1 <= budget)) {
        twin->writeUart(lines[next] + "\n");
        inflight.push_back(lines[next].size() + 1);
        bytes += lines[next].size() + 1;
        max_inflight = std::max(max_inflight, bytes);
        ++next;
      }
      twin->runFor_us(100);
      for (const std::string& r : finals()) {
        replies.push_back(r);
        if (!inflight.empty()) {
          bytes -= inflight.front();
          inflight.pop_front();
        }
      }
    }
    return replies;
  }

  /// The burst of the issue: `speed 126.4`, three `servo 3`, `speed`, repeated.
  static std::vector<std::string> burst(size_t n) {
    const char* const pattern[] = {"speed 126.4", "servo 3", "servo 3",
                                   "servo 3",     "speed",   "status"};
    std::vector<std::string> lines;
    for (size_t i = 0; i < n; ++i) lines.push_back(pattern[i % 6]);
    return lines;
  }

  /// Ticks the portable core computes for a pose in degrees (paper mapping, the default).
  endo::ServoTargets coreTargets(const std::array<float, 6>& deg) const {
    endo::Pose pose = endo::straightPose();
    for (size_t i = 0; i < 3; ++i) {
      pose.theta1_rad[i] = deg[2 * i] * static_cast<float>(M_PI / 180);
      pose.theta2_rad[i] = deg[2 * i + 1] * static_cast<float>(M_PI / 180);
    }
    endo::TendonPulls pulls{};
    EXPECT_EQ(endo::tendonPulls(endo::Mapping::kPaper, desc.core, pose, pulls),
              endo::MappingStatus::kOk);
    endo::ServoTargets targets{};
    endo::pullsToServoTargets(desc.core, pulls, targets);
    return targets;
  }

  int ticks(int channel) const {
    return int(twin->pca().offCount(channel)) - int(twin->pca().onCount(channel));
  }

  endo::host::RobotDescription desc;
  std::unique_ptr<Twin> twin;
  std::string banner, pending, notices;
  size_t max_inflight = 0;
};

/// The reply `servo 3` gives at rest, and `status` starts with.
bool plausible(const std::string& line, const std::string& sent) {
  if (sent == "speed 126.4") return line == "ok";
  if (sent == "speed") return line == "ok 126.4";
  if (sent == "servo 3") return line.rfind("ok angle=", 0) == 0;
  return line.rfind("ok state=", 0) == 0;
}

}  // namespace

TEST_F(Link, TheCapabilityLineStatesTheBudget) {
  const endo::host::Capabilities boot =
      endo::host::parseCapabilities(banner.substr(banner.find("info: endo-fw")));
  const endo::host::Capabilities asked = endo::host::parseCapabilities(command("version"));
  EXPECT_EQ(boot.line, asked.line);
  EXPECT_EQ(asked.segments, 3);
  EXPECT_EQ(asked.servos, 13);
  // The Arduino core's 64-byte ring holds 63 bytes; the budget is one less.
  EXPECT_EQ(asked.inflight_bytes, 62);
  EXPECT_EQ(asked.queue, 0);
  EXPECT_TRUE(asked.has("strict") && asked.has("eeprom") && asked.has("gripper")) << asked.line;
}

TEST_F(Link, ABurstWithinTheBudgetIsAnsweredLineByLine) {
  ASSERT_EQ(command("speed 126.4"), "ok");
  const std::vector<std::string> lines = burst(300);
  const std::vector<std::string> replies = stream(lines, 62);
  ASSERT_EQ(replies.size(), lines.size());
  int errors = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    EXPECT_TRUE(plausible(replies[i], lines[i])) << i << ": " << lines[i] << " -> " << replies[i];
    errors += replies[i].rfind("error", 0) == 0;
  }
  EXPECT_EQ(errors, 0);
  EXPECT_LE(max_inflight, 62u);
  EXPECT_EQ(drain(), std::vector<std::string>()) << "nothing answered twice";
  std::printf(
      "[ burst ] within the budget: %zu lines, %zu replies, %d errors, %zu bytes in flight "
      "at most\n",
      lines.size(), replies.size(), errors, max_inflight);
}

TEST_F(Link, ABurstPastTheBudgetLosesBytesButNeverObeysADamagedLine) {
  ASSERT_EQ(command("speed 126.4"), "ok");
  const std::vector<std::string> lines = burst(300);
  std::string all;
  for (const std::string& l : lines) all += l + "\n";
  twin->writeUart(all);  // back to back, no waiting at all
  const std::vector<std::string> replies = drain(300000);
  int lost = 0, ok = 0;
  for (const std::string& r : replies) {
    if (r == "error: input lost") {
      ++lost;
      continue;
    }
    // Anything else is the right answer to one of the lines sent: never a value not sent
    // ("ok 126.0"), never an error about a merged line.
    EXPECT_TRUE(r == "ok" || r == "ok 126.4" || r.rfind("ok angle=", 0) == 0 ||
                r.rfind("ok state=", 0) == 0)
        << r;
    ++ok;
  }
  EXPECT_GT(lost, 0) << "the burst overran the buffer: the loss must be reported";
  EXPECT_LE(replies.size(), lines.size());
  EXPECT_EQ(command("speed"), "ok 126.4");
  std::printf("[ burst ] past the budget: %zu lines, %zu replies (%d ok, %d input lost)\n",
              lines.size(), replies.size(), ok, lost);
}

TEST_F(Link, PosesStreamedWithinTheBudgetAreAllAnswered) {
  std::vector<std::string> lines;
  for (int i = 0; i < 60; ++i) {
    char line[64];
    std::snprintf(line, sizeof line, "pose %d %d %d %d %d %d", (i * 37) % 360, (i * 7) % 90,
                  (i * 53) % 360, (i * 11) % 90, (i * 71) % 360, (i * 13) % 90);
    lines.push_back(line);
  }
  const std::vector<std::string> replies = stream(lines, 62);
  ASSERT_EQ(replies.size(), lines.size());
  for (size_t i = 0; i < replies.size(); ++i) {
    EXPECT_EQ(replies[i].rfind("ok move ", 0), 0u) << lines[i] << " -> " << replies[i];
  }
  EXPECT_EQ(command("pose"), "ok 23.00 53.00 247.00 19.00 229.00 47.00");
}

TEST_F(Link, EveryRefusalOfAnIntactNumberedLineUsesUpItsNumber) {
  ASSERT_EQ(command("#0 speed"), "ok #0 60.0");
  const char* const refused[] = {
      "fly",              // unknown command
      "speed abc",        // bad number
      "speed 1 2",        // too many fields
      "pose 0 45 0 0 0",  // too few fields
      "servo 0 200",      // out of range
  };
  int seq = 1;
  for (const char* line : refused) {
    const std::string n = "#" + std::to_string(seq++);
    const std::string reply = command(n + " " + line);
    EXPECT_EQ(reply.rfind("error: " + n + " ", 0), 0u) << line << " -> " << reply;
    EXPECT_EQ(reply.find("sequence"), std::string::npos) << line << " -> " << reply;
  }
  EXPECT_EQ(command("strict on"), "ok");
  // Without its checksum a numbered line may be a fragment: refused as damaged, number kept.
  const std::string n = "#" + std::to_string(seq);
  EXPECT_EQ(command(n + " speed"), "error: strict: checksum and sequence required");
  const std::string next = "#" + std::to_string(seq);
  EXPECT_EQ(command(endo::host::withChecksum(next + " speed")),
            endo::host::withChecksum("ok " + next + " 60.0"));
}

TEST_F(Link, AGripperCommandDuringAPoseLetsThePoseArrive) {
  const std::array<float, 6> pose{0, 60, 90, 30, 180, 20};
  ASSERT_EQ(command("pose 0 60 90 30 180 20").rfind("ok move", 0), 0u);
  twin->runFor_us(100000);
  ASSERT_EQ(command("gripper close").rfind("ok move", 0), 0u);
  // The first move from rest runs at 20 deg/s: give it all the time it needs.
  twin->runFor_us(12e6);
  EXPECT_EQ(command("pose"), "ok 0.00 60.00 90.00 30.00 180.00 20.00");
  EXPECT_EQ(command("status").rfind("ok state=holding", 0), 0u);
  const endo::ServoTargets want = coreTargets(pose);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < desc.core.segments[i].tendon_count; ++k) {
      EXPECT_EQ(ticks(desc.core.segments[i].tendons[k].servo.channel), want.servo[i][k].ticks)
          << "segment " << i << " tendon " << k;
    }
  }
  EXPECT_EQ(command("gripper"), "ok angle=90.00 target=90.00");
  EXPECT_NEAR(twin->servoOnChannel(12)->servo.angle_deg(), 90.0, 0.5);
}

TEST_F(Link, ARawServoCommandLetsTheOtherServosMoveOn) {
  ASSERT_EQ(command("servo 0 150").rfind("ok move", 0), 0u);
  twin->runFor_us(100000);
  ASSERT_EQ(command("servo 4 20").rfind("ok move", 0), 0u);
  twin->runFor_us(12e6);
  EXPECT_EQ(command("servo 0").rfind("ok angle=150.00 target=150.00", 0), 0u);
  EXPECT_EQ(command("servo 4").rfind("ok angle=20.00 target=20.00", 0), 0u);
  EXPECT_NEAR(twin->servoOnChannel(0)->servo.angle_deg(), 150.0, 0.5);
  EXPECT_NEAR(twin->servoOnChannel(4)->servo.angle_deg(), 20.0, 0.5);
  EXPECT_EQ(command("pose"), "error: pose unknown after raw servo moves");
}

TEST_F(Link, MinorItems) {
  // Separators only: spaces and tabs are a blank line (no answer), commas are not.
  twin->writeUart("  \t \n");
  EXPECT_EQ(drain(), std::vector<std::string>());
  EXPECT_EQ(command(",,,"), "error: unknown command");
  // cal zero and cal reset make no raw move: pose says why it is unknown.
  ASSERT_EQ(command("pose 0 20 0 0 0 0").rfind("ok move", 0), 0u);
  EXPECT_EQ(command("cal reset"), "ok");
  EXPECT_EQ(command("pose"), "ok 0.00 20.00 0.00 0.00 0.00 0.00");
  EXPECT_EQ(command("cal zero 5 12").rfind("ok zero=12", 0), 0u);
  EXPECT_EQ(command("pose"), "error: pose unknown after a calibration change");
  EXPECT_EQ(command("cal reset"), "ok");
  EXPECT_EQ(command("pose"), "error: pose unknown after a calibration change");
  // status shows a tripped watchdog, and polling status does not reset it.
  ASSERT_EQ(command("watchdog 200 hold"), "ok");
  twin->runFor_us(300000);
  EXPECT_NE(command("status").find("watchdog=200,hold tripped"), std::string::npos);
  twin->runFor_us(100000);
  EXPECT_NE(command("status").find("watchdog=200,hold tripped"), std::string::npos);
  EXPECT_NE(notices.find("warning: watchdog: host silent for 200 ms, holding"), std::string::npos)
      << notices;
  EXPECT_EQ(command("speed"), "ok 60.0");
  EXPECT_EQ(command("status").find("tripped"), std::string::npos);
}
