// Integration: the real SerialControl firmware (examples/SerialControl), unmodified, in the
// twin, spoken to through its line protocol (docs/protocol.md), with assertions on the
// PCA9685's registers and the servos' angles. Skipped while the firmware is not in the tree
// (set ENDO_TWIN_SERIALCONTROL_ELF to run them against another build).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "endo/core/actuation.h"
#include "endo/core/controller.h"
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

/// "*HH" checksum of docs/protocol.md: XOR of every character before the '*'.
std::string withChecksum(const std::string& line) {
  unsigned x = 0;
  for (char c : line) x ^= static_cast<unsigned char>(c);
  char buf[8];
  std::snprintf(buf, sizeof buf, "*%02X", x);
  return line + buf;
}

class Firmware : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!exists(firmwareElf())) {
      GTEST_SKIP() << "SerialControl firmware not built in this tree (examples/SerialControl)";
    }
    desc = endo::host::loadRobotDescription(endo::host::defaultRobotPath());
    TwinOptions o;
    o.firmware_elf = firmwareElf();
    o.robot = desc.core;
    o.have_robot = true;
    twin = std::make_unique<Twin>(o);
    boot();
  }

  void boot() {
    ASSERT_TRUE(twin->runUntilOutput("ready", 3e6)) << twin->uartOutput();
    twin->runFor_us(20000);
    banner = twin->takeUartOutput();
  }

  /// Sends a line, runs until its ok/error line; notices go to `notices`.
  std::string command(const std::string& line, double max_us = 500000) {
    twin->writeUart(line + "\n");
    const double end_s = twin->time_s() + max_us * 1e-6;
    while (twin->time_s() < end_s) {
      twin->runFor_us(200);
      pending += twin->takeUartOutput();
      for (size_t nl; (nl = pending.find('\n')) != std::string::npos;) {
        std::string l = pending.substr(0, nl);
        pending.erase(0, nl + 1);
        if (!l.empty() && l.back() == '\r') l.pop_back();
        const ReplyLineKind kind = endo::host::classifyReplyLine(l);
        if (kind == ReplyLineKind::kOk || kind == ReplyLineKind::kError) return l;
        notices += l + "\n";
      }
    }
    ADD_FAILURE() << "no reply to " << line;
    return "";
  }

  /// Milliseconds of an "ok move N ms" reply.
  static double moveMs(const std::string& reply) {
    double ms = -1;
    std::sscanf(reply.c_str(), "ok move %lf ms", &ms);
    return ms;
  }

  std::array<uint32_t, 16> channels() const {
    std::array<uint32_t, 16> c{};
    for (int ch = 0; ch < 16; ++ch) {
      c[static_cast<size_t>(ch)] =
          (uint32_t{twin->pca().onCount(ch)} << 16) | twin->pca().offCount(ch);
    }
    return c;
  }

  /// Ticks the portable core computes for a pose in degrees (paper mapping, the default).
  endo::ServoTargets coreTargets(const std::array<float, 6>& deg) const {
    endo::Pose pose = endo::straightPose();
    for (int i = 0; i < 3; ++i) {
      pose.theta1_rad[i] = deg[2 * static_cast<size_t>(i)] * static_cast<float>(M_PI / 180);
      pose.theta2_rad[i] = deg[2 * static_cast<size_t>(i) + 1] * static_cast<float>(M_PI / 180);
    }
    endo::TendonPulls pulls{};
    EXPECT_EQ(endo::tendonPulls(endo::Mapping::kPaper, desc.core, pose, pulls),
              endo::MappingStatus::kOk);
    endo::ServoTargets targets{};
    endo::pullsToServoTargets(desc.core, pulls, targets);
    return targets;
  }

  /// Polls `status` every 50 ms of simulated time until the move is over; false on timeout.
  bool waitHolding(double max_s) {
    const double end_s = twin->time_s() + max_s;
    while (twin->time_s() < end_s) {
      if (command("status").find("state=holding") != std::string::npos) return true;
      twin->runFor_us(50000);
    }
    return false;
  }

  /// On-time in ticks of a channel as the PCA9685 outputs it.
  int ticks(int channel) const {
    return int(twin->pca().offCount(channel)) - int(twin->pca().onCount(channel));
  }

  /// The tendon servos' configurations, with their channels.
  std::vector<endo::ServoConfig> tendonServos() const {
    std::vector<endo::ServoConfig> out;
    for (int i = 0; i < desc.core.segment_count; ++i) {
      for (int k = 0; k < desc.core.segments[i].tendon_count; ++k) {
        out.push_back(desc.core.segments[i].tendons[k].servo);
      }
    }
    return out;
  }

  endo::host::RobotDescription desc;
  std::unique_ptr<Twin> twin;
  std::string banner, pending, notices;
};

}  // namespace

TEST_F(Firmware, BootsFindsThePcaAndStaysRelaxed) {
  EXPECT_NE(banner.find("info: endo-fw"), std::string::npos) << banner;
  EXPECT_EQ(banner.find("PCA9685 not found"), std::string::npos) << banner;
  const endo::Pca9685Config& pca = desc.core.pca9685;
  EXPECT_EQ(twin->pca().reg(0xFE), endo::pca9685Prescale(pca.oscillator_hz, pca.frame_hz));
  EXPECT_FALSE(twin->pca().sleeping());
  EXPECT_EQ(twin->pca().counters().restart_too_early, 0u);
  EXPECT_EQ(twin->pca().counters().prescale_writes_ignored, 0u);
  for (const ServoSlot& s : twin->servos()) {
    EXPECT_FALSE(s.servo.driven()) << s.name;  // relaxed: outputs off at power-up
  }
  EXPECT_EQ(command("version").rfind("ok endo-fw", 0), 0u);
}

TEST_F(Firmware, PoseReachesTheCoresTicksTogetherWithoutAJump) {
  const std::array<float, 6> pose{0, 30, 90, 20, 180, 10};
  const std::string reply = command("pose 0 30 90 20 180 10");
  const double ms = moveMs(reply);
  ASSERT_GT(ms, 0) << reply;
  const endo::ServoTargets want = coreTargets(pose);
  // Sample the move: every moving servo's progress should be the same fraction at mid-move.
  twin->runFor_us(ms * 500);
  std::map<std::string, double> progress;
  for (const ServoSlot& s : twin->servos()) {
    if (s.segment < 0) continue;
    const auto& t = want.servo[s.segment][s.tendon];
    const double final_deg = s.servo.pulseToAngle_deg(
        endo::ticksToPulse_us(t.ticks, desc.core.pca9685.oscillator_hz, twin->pca().reg(0xFE)));
    const double start = desc.core.segments[s.segment].tendons[s.tendon].servo.zero_deg;
    if (std::fabs(final_deg - start) > 5)
      progress[s.name] = (s.servo.angle_deg() - start) / (final_deg - start);
  }
  ASSERT_GE(progress.size(), 4u);
  for (const auto& p : progress) {
    EXPECT_NEAR(p.second, progress.begin()->second, 0.1) << p.first;
  }
  twin->runFor_us(ms * 500 + 300000);
  for (const ServoSlot& s : twin->servos()) {
    if (s.segment < 0) continue;
    const auto& t = want.servo[s.segment][s.tendon];
    EXPECT_EQ(twin->pca().offCount(s.channel) - twin->pca().onCount(s.channel), t.ticks) << s.name;
    const double final_deg = s.servo.pulseToAngle_deg(
        endo::ticksToPulse_us(t.ticks, desc.core.pca9685.oscillator_hz, twin->pca().reg(0xFE)));
    EXPECT_NEAR(s.servo.angle_deg(), final_deg, 1e-4) << s.name;  // float vs double
    EXPECT_LT(s.servo.maxTargetStep_deg(), 2.0) << s.name;        // no jump, from power-up on
  }
}

TEST_F(Firmware, RejectedLinesChangeNothing) {
  ASSERT_GT(moveMs(command("pose 0 20 0 0 0 0")), 0);
  twin->runFor_us(3e6);
  const auto before = channels();
  EXPECT_EQ(command("pose 0 95 0 0 0 0"), "error: out of range (field 2)");
  EXPECT_EQ(command("pose 0 45 0 0 0"), "error: too few fields");
  EXPECT_EQ(command("segment 1 4o 40"), "error: bad number (field 2)");
  EXPECT_EQ(command("servo 0 200").rfind("error: out of range", 0), 0u);
  EXPECT_EQ(command("pose 10 10 10 10 10 10 " + std::string(80, '1')), "error: line too long");
  std::string bad = withChecksum("pose 0 40 0 0 0 0");
  bad.back() = bad.back() == '0' ? '1' : '0';
  EXPECT_EQ(command(bad), "error: bad checksum");
  EXPECT_EQ(command("fly"), "error: unknown command");
  twin->runFor_us(500000);
  EXPECT_EQ(channels(), before);
}

TEST_F(Firmware, ChecksummedLinesGetChecksummedAnswers) {
  const std::string reply = command(withChecksum("version"));
  ASSERT_EQ(reply.rfind("ok endo-fw", 0), 0u) << reply;
  const size_t star = reply.rfind('*');
  ASSERT_NE(star, std::string::npos) << reply;
  EXPECT_EQ(withChecksum(reply.substr(0, star)), reply);
}

TEST_F(Firmware, StopHoldsWhereTheServosAre) {
  ASSERT_EQ(command("duration 3000"), "ok");
  ASSERT_GT(moveMs(command("pose 0 60 0 0 0 0")), 2900);
  twin->runFor_us(1e6);
  ASSERT_EQ(command("stop"), "ok");
  twin->runFor_us(100000);  // the horns catch up with the last frame
  std::map<std::string, double> at_stop;
  for (const ServoSlot& s : twin->servos()) at_stop[s.name] = s.servo.angle_deg();
  ASSERT_GT(twin->servoOnChannel(0)->servo.angle_deg(), 1.0);  // it had been moving
  twin->runFor_us(2e6);
  for (const ServoSlot& s : twin->servos()) {
    EXPECT_NEAR(s.servo.angle_deg(), at_stop[s.name], 0.5) << s.name;
  }
}

TEST_F(Firmware, WatchdogSaysSoWhenTheHostFallsSilent) {
  ASSERT_EQ(command("watchdog 500 hold"), "ok");
  twin->runFor_us(800000);
  EXPECT_NE(twin->takeUartOutput().find("warning: watchdog: host silent for 500 ms, holding"),
            std::string::npos);
}

TEST_F(Firmware, CalibrationSurvivesAReset) {
  // Regression: a firmware-branch build of 2026-12-14 about 00:30 UTC restarted the MCU on
  // every calibration change (cal osc, cal dir, cal zero) before answering; the twin showed it.
  EXPECT_NE(banner.find("warning: calibration"), std::string::npos) << banner;  // empty EEPROM
  const uint8_t prescale_26mhz = endo::pca9685Prescale(26000000, desc.core.pca9685.frame_hz);
  ASSERT_EQ(command("cal osc 26000000"), "ok prescale=" + std::to_string(prescale_26mhz));
  ASSERT_EQ(command("cal save").rfind("ok saved", 0), 0u);
  twin->resetMcu();  // what the Uno's DTR line does when a client opens the port
  boot();
  EXPECT_EQ(banner.find("warning: calibration"), std::string::npos) << banner;
  EXPECT_EQ(twin->pca().reg(0xFE), prescale_26mhz);  // the board was set up from EEPROM
  EXPECT_NE(command("cal show").find("osc=26000000"), std::string::npos);
  EXPECT_NE(command("status").find("cal=load"), std::string::npos);
}

TEST_F(Firmware, CalZeroRecordsTheZeroWithoutResetting) {
  // Regression: that build made the MCU run into flash data on `cal zero` (simavr: "Invalid
  // Opcode", then a crash or a restart).
  ASSERT_EQ(command("cal jog 0 5"), "ok angle=5.00");
  const std::string reply = command("cal zero 0");
  EXPECT_EQ(reply.rfind("ok zero=5", 0), 0u) << reply;
  EXPECT_EQ(notices.find("info: endo-fw"), std::string::npos) << "the firmware restarted";
  EXPECT_NE(command("cal show 0").find("zero=5"), std::string::npos);
}

// ---- The rest of the twin issue's integration list (section 4) ---------------------------

namespace {

/// Servo targets the portable core computes for a pose in degrees with any robot and mapping.
endo::ServoTargets targetsFor(const endo::RobotConfig& robot, endo::Mapping mapping,
                              const std::array<float, 6>& deg) {
  endo::Pose pose = endo::straightPose();
  for (size_t i = 0; i < 3; ++i) {
    pose.theta1_rad[i] = deg[2 * i] * static_cast<float>(M_PI / 180);
    pose.theta2_rad[i] = deg[2 * i + 1] * static_cast<float>(M_PI / 180);
  }
  endo::TendonPulls pulls{};
  EXPECT_EQ(endo::tendonPulls(mapping, robot, pose, pulls), endo::MappingStatus::kOk);
  endo::ServoTargets targets{};
  endo::pullsToServoTargets(robot, pulls, targets);
  return targets;
}

}  // namespace

TEST_F(Firmware, SegmentCommandMovesOnlyItsSegment) {
  ASSERT_GT(moveMs(command("pose 0 30 90 20 180 10")), 0);
  ASSERT_TRUE(waitHolding(20));
  const auto before = channels();
  const double ms = moveMs(command("segment 1 45 40"));
  ASSERT_GT(ms, 0);
  twin->runFor_us(ms * 1000 + 100000);
  ASSERT_TRUE(waitHolding(5));
  EXPECT_EQ(command("segment 1"), "ok 45.00 40.00");
  EXPECT_EQ(command("pose"), "ok 0.00 30.00 45.00 40.00 180.00 10.00");
  // Every channel is where the core puts the composed pose. The paper's mapping compensates a
  // distal segment's tendons for the bends they run through, so segment 2's servos may follow
  // segment 1's change; a channel whose target the core leaves alone must not move at all.
  const endo::ServoTargets want = coreTargets({0, 30, 45, 40, 180, 10});
  const endo::ServoTargets old_pose = coreTargets({0, 30, 90, 20, 180, 10});
  int changed = 0, unchanged = 0;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < desc.core.segments[i].tendon_count; ++k) {
      const int ch = desc.core.segments[i].tendons[k].servo.channel;
      EXPECT_EQ(ticks(ch), want.servo[i][k].ticks) << "segment " << i << " tendon " << k;
      if (want.servo[i][k].ticks == old_pose.servo[i][k].ticks) {
        EXPECT_EQ(channels()[size_t(ch)], before[size_t(ch)])
            << "channel " << ch << " of segment " << i;
        ++unchanged;
      } else if (i == 1 && channels()[size_t(ch)] != before[size_t(ch)]) {
        ++changed;
      }
    }
  }
  EXPECT_GE(unchanged, 4);  // segment 0 at least keeps every servo
  EXPECT_GE(changed, 2);    // the command did move segment 1
  // A segment the robot does not have, or a bend past its maximum, changes nothing.
  const auto after = channels();
  EXPECT_EQ(command("segment 3 0 10"), "error: out of range (field 1)");
  EXPECT_EQ(command("segment 0 0 95"), "error: out of range (field 3)");
  twin->runFor_us(300000);
  EXPECT_EQ(channels(), after);
}

TEST_F(Firmware, MovesAreSmoothAndEveryServoArrivesTogether) {
  // The first move after power-up is the slow 20 deg/s start; measure the second one.
  ASSERT_GT(moveMs(command("pose 0 20 0 20 0 20")), 0);
  ASSERT_TRUE(waitHolding(20));
  ASSERT_EQ(command("speed 200"), "ok");
  const double ms = moveMs(command("pose 90 60 180 45 270 70"));
  ASSERT_GT(ms, 200);
  // Sample every servo horn every 2 ms until well after the announced end.
  std::map<int, std::vector<double>> series;
  std::vector<double> time_ms;
  const double t0 = twin->time_s();
  while ((twin->time_s() - t0) * 1000 < ms + 300) {
    twin->runFor_us(2000);
    time_ms.push_back((twin->time_s() - t0) * 1000);
    for (const endo::ServoConfig& servo : tendonServos()) {
      series[servo.channel].push_back(twin->servoOnChannel(servo.channel)->servo.angle_deg());
    }
  }
  // Arrival: the time a servo has covered 90% of its travel. The profile is shared, so
  // synchronized servos cross that mark together whatever their travel (near the very end the
  // PCA9685's 0.44 deg ticks make small moves stop early, so the mark is not set at 100%); the
  // move's end is the last sample at which any horn still changed.
  std::vector<double> arrival_ms;
  double last_change_ms = 0;
  for (const auto& entry : series) {
    const std::vector<double>& a = entry.second;
    const double first = a.front(), last = a.back();
    if (std::fabs(last - first) < 20) continue;  // small moves: quantized by ticks
    const double sign = last > first ? 1 : -1;
    for (size_t j = 1; j < a.size(); ++j) {
      ASSERT_GE(sign * (a[j] - a[j - 1]), -1e-9)
          << "channel " << entry.first << " reversed at " << time_ms[j] << " ms";
      if (a[j] != a[j - 1]) last_change_ms = std::max(last_change_ms, time_ms[j]);
    }
    size_t j = 0;
    while (std::fabs(a[j] - last) > 0.1 * std::fabs(last - first)) ++j;
    arrival_ms.push_back(time_ms[j]);
  }
  ASSERT_GE(arrival_ms.size(), 4u);
  const auto [lo, hi] = std::minmax_element(arrival_ms.begin(), arrival_ms.end());
  EXPECT_LT(*hi - *lo, 25.0) << "servos arrived " << *lo << " .. " << *hi << " ms into the move";
  EXPECT_NEAR(last_change_ms, ms, 40.0);  // the move ends at the announced time
}

TEST_F(Firmware, ClampedPosesNeverDriveAChannelPastItsLimit) {
  ASSERT_EQ(command("mapping cc"), "ok");
  ASSERT_EQ(command("speed 352.9"), "ok");
  const std::array<float, 6> pose{90, 30, 90, 30, 90, 30};
  const endo::ServoTargets want = targetsFor(desc.core, endo::Mapping::kConstantCurvature, pose);
  ASSERT_GT(want.clamped_count, 0) << "this pose must ask for more than a pulley gives";
  const std::string reply = command("pose 90 30 90 30 90 30");
  ASSERT_NE(reply.find("clamped " + std::to_string(want.clamped_count)), std::string::npos)
      << reply;
  const double ms = moveMs(reply);
  std::map<int, std::pair<int, int>> seen;  // channel -> min, max ticks over the move
  const double t0 = twin->time_s();
  while ((twin->time_s() - t0) * 1000 < ms + 300) {
    twin->runFor_us(5000);
    for (const endo::ServoConfig& servo : tendonServos()) {
      auto it = seen.emplace(servo.channel, std::make_pair(1 << 16, -1)).first;
      it->second.first = std::min(it->second.first, ticks(servo.channel));
      it->second.second = std::max(it->second.second, ticks(servo.channel));
    }
  }
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < desc.core.segments[i].tendon_count; ++k) {
      const endo::ServoConfig& servo = desc.core.segments[i].tendons[k].servo;
      const int lo =
          endo::servoAngleToTicks(servo, desc.core.pca9685, servo.min_angle_deg, nullptr);
      const int hi =
          endo::servoAngleToTicks(servo, desc.core.pca9685, servo.max_angle_deg, nullptr);
      EXPECT_GE(seen[servo.channel].first, std::min(lo, hi)) << "channel " << int(servo.channel);
      EXPECT_LE(seen[servo.channel].second, std::max(lo, hi)) << "channel " << int(servo.channel);
      if (want.servo[i][k].limit != 0) {  // a clamped servo sits exactly at its bound
        EXPECT_TRUE(ticks(servo.channel) == lo || ticks(servo.channel) == hi)
            << "channel " << int(servo.channel);
      }
    }
  }
  // Raw commands past a limit are refused outright.
  const auto before = channels();
  const endo::ServoConfig& s0 = desc.core.segments[0].tendons[0].servo;
  char line[48];
  std::snprintf(line, sizeof line, "pulse %d %d", int(s0.channel), int(s0.max_pulse_us) + 50);
  EXPECT_EQ(std::string(command(line)).rfind("error: out of range", 0), 0u);
  std::snprintf(line, sizeof line, "servo %d %.1f", int(s0.channel),
                double(s0.max_angle_deg) + 0.5);
  EXPECT_EQ(std::string(command(line)).rfind("error: out of range", 0), 0u);
  twin->runFor_us(300000);
  EXPECT_EQ(channels(), before);
}

TEST_F(Firmware, MalformedAndOversizedLinesAreRefusedAndTheNextLineWorks) {
  ASSERT_GT(moveMs(command("pose 0 20 90 10 0 0")), 0);
  ASSERT_TRUE(waitHolding(20));
  const auto before = channels();
  EXPECT_EQ(command("pose 0 20 0 0 0 0 0"), "error: too many fields");
  EXPECT_EQ(command("pose 0 2\x01 0 0 0 0"), "error: bad character");
  EXPECT_EQ(command("pose 0 1e1 0 0 0 0"), "error: bad number (field 2)");
  EXPECT_EQ(command("pose 0 nan 0 0 0 0"), "error: bad number (field 2)");
  EXPECT_EQ(command("pose 0 1234567890 0 0 0 0"), "error: bad number (field 2)");
  // 80 characters is the limit: a query padded to exactly 80 is answered, 81 is refused.
  const std::string query = "pose" + std::string(76, ' ');
  ASSERT_EQ(query.size(), 80u);
  EXPECT_EQ(command(query), "ok 0.00 20.00 90.00 10.00 0.00 0.00");
  EXPECT_EQ(command(query + " "), "error: line too long");
  // A 2000-character line is one error, and the line after it is read from its start.
  pending.clear();
  EXPECT_EQ(command("pose 0 40 0 0 0 0 " + std::string(1982, '7'), 2e6), "error: line too long");
  EXPECT_EQ(command("version").rfind("ok endo-fw", 0), 0u);
  EXPECT_EQ(pending, "");
  twin->runFor_us(300000);
  EXPECT_EQ(channels(), before);
  EXPECT_EQ(command("pose"), "ok 0.00 20.00 90.00 10.00 0.00 0.00");
}

TEST_F(Firmware, SequenceNumbersReportASkippedOrRepeatedLine) {
  EXPECT_EQ(command("#0 speed 120"), "ok #0");
  const auto before = channels();
  EXPECT_EQ(command("#2 pose 0 40 0 0 0 0"), "error: #2 sequence: expected #1");
  twin->runFor_us(300000);
  EXPECT_EQ(channels(), before);  // the line after the lost one changed nothing
  EXPECT_EQ(command("pose"), "ok 0.00 0.00 0.00 0.00 0.00 0.00");
  EXPECT_EQ(command("#1 pose 0 40 0 0 0 0").rfind("ok #1 move", 0), 0u);
  EXPECT_EQ(command("#1 speed"), "error: #1 sequence: expected #2");  // a repeated line
  EXPECT_EQ(command("status").find("next_seq=2") != std::string::npos, true);
  EXPECT_EQ(command("#2 speed"), "ok #2 120.0");
  // Strict: a line without its number and checksum is refused.
  EXPECT_EQ(command("strict on"), "ok");
  EXPECT_EQ(command("pose 0 10 0 0 0 0"), "error: strict: checksum and sequence required");
  EXPECT_EQ(command(withChecksum("#3 pose")), withChecksum("ok #3 0.00 40.00 0.00 0.00 0.00 0.00"));
}

TEST_F(Firmware, StopFreezesTheOutputsAtOnce) {
  ASSERT_EQ(command("duration 3000"), "ok");
  const std::array<float, 6> pose{0, 60, 0, 0, 0, 0};
  ASSERT_GT(moveMs(command("pose 0 60 0 0 0 0")), 2900);
  twin->runFor_us(1.2e6);
  ASSERT_EQ(command("stop"), "ok");
  twin->runFor_us(5000);  // well inside one 20 ms frame: nothing of the move may follow
  const auto at_stop = channels();
  EXPECT_NE(command("status").find("state=holding"), std::string::npos);
  twin->runFor_us(2e6);
  EXPECT_EQ(channels(), at_stop);
  // It stopped part-way, where it was, and holds there (the servos still get pulses).
  const endo::ServoTargets want = coreTargets(pose);
  const endo::ServoConfig& s0 = desc.core.segments[0].tendons[0].servo;
  const int start = endo::servoAngleToTicks(s0, desc.core.pca9685, s0.zero_deg, nullptr);
  const int end = want.servo[0][0].ticks;
  ASSERT_GT(std::abs(end - start), 20);
  EXPECT_GT((ticks(s0.channel) - start) * (end - start), 0);
  EXPECT_LT(std::abs(ticks(s0.channel) - start), std::abs(end - start));
  EXPECT_TRUE(twin->servoOnChannel(s0.channel)->servo.driven());
}

TEST_F(Firmware, WatchdogHoldsOrRelaxesAsConfigured) {
  ASSERT_EQ(command("duration 4000"), "ok");
  ASSERT_EQ(command("watchdog 300 hold"), "ok");
  ASSERT_GT(moveMs(command("pose 0 60 0 0 0 0")), 3900);
  // Fed every 150 ms it stays quiet and the move goes on (any line feeds it but `status`).
  for (int i = 0; i < 8; ++i) {
    twin->runFor_us(150000);
    ASSERT_EQ(command("duration"), "ok 4000");
    ASSERT_EQ(command("status").rfind("ok state=moving", 0), 0u);
  }
  EXPECT_EQ(notices.find("watchdog"), std::string::npos) << notices;
  const auto fed = channels();
  twin->runFor_us(400000);  // silent past 300 ms: hold where it is
  const std::string out = twin->takeUartOutput();
  ASSERT_NE(out.find("warning: watchdog: host silent for 300 ms, holding"), std::string::npos)
      << out;
  const auto held = channels();
  EXPECT_NE(held, fed);  // it had moved on until the watchdog fired
  twin->runFor_us(1e6);
  EXPECT_EQ(channels(), held);  // and has not moved since
  for (const endo::ServoConfig& servo : tendonServos()) {
    EXPECT_TRUE(twin->servoOnChannel(servo.channel)->servo.driven()) << int(servo.channel);
  }
  // relax: every output off, the servos get no pulse at all.
  ASSERT_EQ(command("watchdog 300 relax"), "ok");
  ASSERT_GT(moveMs(command("pose 90 60 0 0 0 0")), 3900);
  twin->runFor_us(600000);
  ASSERT_NE(twin->takeUartOutput().find("warning: watchdog: host silent for 300 ms, relaxed"),
            std::string::npos);
  for (const ServoSlot& s : twin->servos()) EXPECT_FALSE(s.servo.driven()) << s.name;
  EXPECT_EQ(command("status").rfind("ok state=relaxed", 0), 0u);
}

TEST_F(Firmware, ZeroAndDirectionCalibrationSurviveAResetAndDriveThePose) {
  ASSERT_EQ(command("cal zero 1 12.5"), "ok zero=12.50");
  ASSERT_EQ(command("cal zero 2 150"), "ok zero=150.00");
  ASSERT_EQ(command("cal dir 2 -1"), "ok");
  ASSERT_EQ(command("cal save").rfind("ok saved", 0), 0u);
  ASSERT_EQ(command("cal reset"), "ok");  // the RAM copy back to the robot file's values
  twin->resetMcu();
  boot();
  EXPECT_EQ(banner.find("warning: calibration"), std::string::npos) << banner;
  EXPECT_NE(command("cal show 1").find("zero=12.50 dir=1"), std::string::npos);
  EXPECT_NE(command("cal show 2").find("zero=150.00 dir=-1"), std::string::npos);
  // Segment 0 bends towards tendon 2 (180 deg), so the reversed servo really pulls.
  const std::array<float, 6> pose{180, 30, 90, 20, 180, 10};
  ASSERT_GT(moveMs(command("pose 180 30 90 20 180 10")), 0);
  ASSERT_TRUE(waitHolding(30));
  endo::RobotConfig calibrated = desc.core;
  calibrated.segments[0].tendons[1].servo.zero_deg = 12.5f;
  calibrated.segments[0].tendons[2].servo.zero_deg = 150.0f;
  endo::RobotConfig zero_only = calibrated;
  calibrated.segments[0].tendons[2].servo.direction = -1;
  const endo::ServoTargets want = targetsFor(calibrated, endo::Mapping::kPaper, pose);
  // The check can tell a lost direction from a lost zero.
  ASSERT_NE(want.servo[0][2].ticks,
            targetsFor(zero_only, endo::Mapping::kPaper, pose).servo[0][2].ticks);
  ASSERT_NE(want.servo[0][1].ticks, coreTargets(pose).servo[0][1].ticks);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < desc.core.segments[i].tendon_count; ++k) {
      EXPECT_EQ(ticks(desc.core.segments[i].tendons[k].servo.channel), want.servo[i][k].ticks)
          << "segment " << i << " tendon " << k;
    }
  }
}

TEST_F(Firmware, FirstMoveAfterPowerUpIsSlowEvenAtFullSpeed) {
  // The fastest settings the protocol allows, then a large pose straight from power-up.
  ASSERT_EQ(command("speed 352.9"), "ok");
  ASSERT_EQ(command("duration 0"), "ok");
  const std::array<float, 6> pose{0, 90, 0, 90, 0, 90};
  const endo::ServoTargets want = coreTargets(pose);
  double travel_deg = 0;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < desc.core.segments[i].tendon_count; ++k) {
      travel_deg = std::max(travel_deg, std::fabs(double(want.servo[i][k].angle_deg) -
                                                  desc.core.segments[i].tendons[k].servo.zero_deg));
    }
  }
  const double ms = moveMs(command("pose 0 90 0 90 0 90"));
  EXPECT_GE(ms, 0.95 * 1.5 * travel_deg / 20.0 * 1000) << "the first move must run at 20 deg/s";
  twin->runFor_us(ms * 1000 + 500000);
  // From power-up on, no servo's commanded angle ever stepped by more than 20 deg/s allows
  // (the first pulse is compared with where the horn stood at power-up). A servo sees one
  // pulse per PWM frame (19.99 ms here) and the firmware writes every 20 ms of millis(), which
  // steps by 1 or 2 ms: now and then a value lasts less than a frame and the servo never sees
  // it, so one frame's step spans two writes, each rounded to whole ticks. The bound is that:
  // two writes' travel at 20 deg/s plus a tick (0.47 deg); a move at the full 352.9 deg/s
  // steps 7 deg.
  const double write_s = 2 * endo::kUpdatePeriod_ms * 1e-3;
  const double tick_us = twin->pca().framePeriod_us() / 4096.0;
  for (const endo::ServoConfig& servo : tendonServos()) {
    const double tick_deg = servo.range_deg * tick_us / (servo.max_pulse_us - servo.min_pulse_us);
    const Servo& horn = twin->servoOnChannel(servo.channel)->servo;
    EXPECT_GT(horn.pulsesAccepted(), 0u) << int(servo.channel);
    EXPECT_LT(horn.maxTargetStep_deg(), 20.0 * write_s + tick_deg + 0.01) << int(servo.channel);
  }
}

// ---- The v1.0-compatibility sketch (examples/V1Compatibility) ----------------------------

namespace {

std::string v1Elf() {
  const char* env = std::getenv("ENDO_TWIN_V1_ELF");
  return env && *env ? env : ENDO_TWIN_V1_ELF;
}

/// v1.0's arithmetic as the firmware issue (section 5) states it, written independently of the
/// library: 4 servos per section, card 0..3, Arduino's long map() truncating the angle.
struct V1Arithmetic {
  double angle[12] = {0};
  double card_tuner = 0.5;
  double section_tuner = 0;

  void pullIncrement(int section, double inc, int card) {
    const int left = (card + 3) % 4, right = (card + 1) % 4;
    for (int i = 0; i < 3; ++i) {
      if (i < section - 1) {
        angle[4 * i + card] += inc;
        angle[4 * i + left] += card_tuner * inc * section_tuner;
        angle[4 * i + right] += card_tuner * inc * section_tuner;
      } else {
        const double share = inc * section / (i + 1);
        angle[4 * i + card] += share;
        angle[4 * i + left] += card_tuner * share;
        angle[4 * i + right] += card_tuner * share;
      }
    }
  }
  /// pulseLength(): map(long(angle), 0, 180, 120, 500) constrained to [120, 500].
  static int ticks(double a) {
    const long x = static_cast<long>(a);
    const long t = (x - 0) * (500 - 120) / (180 - 0) + 120;
    return static_cast<int>(std::min(500L, std::max(120L, t)));
  }
};

}  // namespace

TEST(FirmwareV1, CompatibilitySketchProducesV1ServoPulses) {
  if (!exists(v1Elf())) GTEST_SKIP() << "V1Compatibility sketch not built in this tree";
  const endo::host::RobotDescription desc =
      endo::host::loadRobotDescription(endo::host::defaultRobotPath());
  TwinOptions o;
  o.firmware_elf = v1Elf();
  o.robot = desc.core;
  o.have_robot = true;
  Twin twin(o);
  std::string out;
  // Runs until the sketch prints its next line (it prints after every step's startPull()).
  auto nextLine = [&]() {
    for (int i = 0; i < 5000; ++i) {
      twin.runFor_us(1000);
      out += twin.takeUartOutput();
      const size_t nl = out.find('\n');
      if (nl != std::string::npos) {
        std::string line = out.substr(0, nl);
        out.erase(0, nl + 1);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        return line;
      }
    }
    ADD_FAILURE() << "the sketch printed nothing for 5 s";
    return std::string();
  };
  V1Arithmetic v1;
  auto expectChannels = [&](const char* step) {
    twin.runFor_us(60000);  // a few PWM frames for the servos to take the new pulses
    const double frame_us = twin.pca().framePeriod_us();
    for (int ch = 0; ch < 12; ++ch) {
      const int on = int(twin.pca().offCount(ch)) - int(twin.pca().onCount(ch));
      EXPECT_EQ(on, V1Arithmetic::ticks(v1.angle[ch]))
          << step << ": channel " << ch << " v1 angle " << v1.angle[ch];
      const ServoSlot* slot = twin.servoOnChannel(ch);
      ASSERT_NE(slot, nullptr);
      // v1.0's SERVOMAX (500 ticks, for a 27 MHz oscillator) is past an MG996R's band on a
      // 25 MHz chip: such a servo gets no pulse it obeys, exactly as on the bench.
      const double pulse_us = on * frame_us / 4096.0;
      EXPECT_EQ(slot->servo.driven(), slot->servo.inBand(pulse_us)) << step << ": channel " << ch;
      if (slot->servo.inBand(pulse_us)) {
        // The servo takes the angle that pulse means (its target; the horn follows at its speed).
        EXPECT_NEAR(slot->servo.target_deg(), slot->servo.pulseToAngle_deg(pulse_us), 1e-6)
            << step << ": " << ch;
      }
    }
  };
  twin.runFor_us(1e6);  // setup(): setAngles(all 0)
  expectChannels("setup");
  v1.pullIncrement(3, 90, 1);
  v1.pullIncrement(1, 120, 3);
  EXPECT_NEAR(std::stod(nextLine()), v1.angle[1], 0.005);  // currentAngle(1, 1)
  expectChannels("configuration 2");
  v1.pullIncrement(1, -120, 3);
  v1.pullIncrement(3, -90, 1);
  EXPECT_NEAR(std::stod(nextLine()), v1.angle[1], 0.005);
  expectChannels("back to zero");
  v1.pullIncrement(3, 90, 1);
  v1.pullIncrement(2, 90, 1);
  v1.pullIncrement(1, 90, 1);
  EXPECT_NEAR(std::stod(nextLine()), v1.angle[1], 0.005);
  expectChannels("configuration 4");
  ASSERT_GT(v1.angle[1], 180);  // this step saturates: the band limit is part of the check
}

// ---- v1.0 register for register (twin/test_sketches/v1_register_replay.ino) ---------------

namespace {

/// A register's byte as the chip keeps it (ON_H/OFF_H bits 7:5 are reserved and read 0).
uint8_t chipByte(const RegisterWrite& w) {
  const bool led_high = w.reg >= 0x06 && w.reg <= 0x45 && ((w.reg - 0x06) & 1) != 0;
  return led_high ? static_cast<uint8_t>(w.value & 0x1F) : w.value;
}

/// v1.0's startPull(): setPWM(i, 0, ticks) for every servo, the 16-bit value as it is.
std::vector<RegisterWrite> v1StartPullWrites(const V1Arithmetic& v1, long lo, long hi) {
  std::vector<RegisterWrite> out;
  for (int ch = 0; ch < 12; ++ch) {
    const long x = static_cast<long>(v1.angle[ch]);  // map() takes longs: truncation
    const long t = std::min(hi, std::max(lo, (x - 0) * (hi - lo) / (180 - 0) + lo));
    const auto off = static_cast<uint16_t>(t);
    const uint8_t reg = static_cast<uint8_t>(0x06 + 4 * ch);
    out.push_back({0, reg, 0});
    out.push_back({0, static_cast<uint8_t>(reg + 1), 0});
    out.push_back({0, static_cast<uint8_t>(reg + 2), static_cast<uint8_t>(off & 0xFF)});
    out.push_back({0, static_cast<uint8_t>(reg + 3), static_cast<uint8_t>(off >> 8)});
  }
  return out;
}

/// v1.0's pwmSetup(): Adafruit's begin() (reset, 1 kHz at 25 MHz) then setPWMFreq(50) at the
/// 27 MHz v1.0 assumed; MODE1 reads 0x00 after the reset and 0x20 after the first restart.
const std::vector<RegisterWrite> kV1PwmSetupWrites = {
    {0, 0x00, 0x80}, {0, 0x00, 0x10}, {0, 0xFE, 0x05}, {0, 0x00, 0x00}, {0, 0x00, 0xA0},
    {0, 0x00, 0x30}, {0, 0xFE, 0x83}, {0, 0x00, 0x20}, {0, 0x00, 0xA0},
};

}  // namespace

TEST(FirmwareV1, RegistersAfterEveryCallAreV1s) {
  const std::string elf =
      std::string(ENDO_TWIN_SKETCH_DIR) + "/v1_register_replay/v1_register_replay.elf";
  if (!exists(elf)) GTEST_SKIP() << "v1_register_replay sketch not built in this tree";
  TwinOptions o;
  o.firmware_elf = elf;
  Twin twin(o);
  std::string out;
  uint64_t mark = 0;
  std::array<uint8_t, 256> before{};
  auto snapshot = [&]() {
    for (int r = 0; r < 256; ++r)
      before[static_cast<size_t>(r)] = twin.pca().reg(static_cast<uint8_t>(r));
  };
  // Runs the sketch to its next "step NAME" line; returns what it printed before it.
  auto runToStep = [&](const std::string& name) {
    const std::string needle = "step " + name + "\r\n";
    for (int i = 0; i < 3000 && out.find(needle) == std::string::npos; ++i) {
      twin.runFor_us(1000);
      out += twin.takeUartOutput();
    }
    const size_t at = out.find(needle);
    if (at == std::string::npos) {
      ADD_FAILURE() << "the sketch never reached step " << name << "; it printed: " << out;
      return std::string();
    }
    std::string printed = out.substr(0, at);
    out.erase(0, at + needle.size());
    return printed;
  };
  // Checks that the writes since the last step are exactly `expected`, that every register
  // they touched holds the written byte, and that no other register changed.
  auto expectWrites = [&](const std::string& step, const std::vector<RegisterWrite>& expected) {
    const std::vector<RegisterWrite> got = twin.pca().writesSince(mark);
    EXPECT_EQ(got.size(), expected.size()) << step;
    for (size_t i = 0; i < std::min(got.size(), expected.size()); ++i) {
      EXPECT_EQ(int(got[i].reg), int(expected[i].reg)) << step << ": write " << i;
      EXPECT_EQ(int(got[i].value), int(expected[i].value))
          << step << ": write " << i << " to register " << int(got[i].reg);
    }
    std::array<uint8_t, 256> want = before;
    for (const RegisterWrite& w : expected) want[w.reg] = chipByte(w);
    want[0x00] &= static_cast<uint8_t>(~0x80);  // MODE1.RESTART reads 0 once the PWM restarted
    for (int r = 0; r < 0xFA; ++r) {  // ALL_LED (0xFA-0xFD) always reads 0; PRESCALE below
      EXPECT_EQ(int(twin.pca().reg(static_cast<uint8_t>(r))), int(want[static_cast<size_t>(r)]))
          << step << ": register 0x" << std::hex << r;
    }
    EXPECT_EQ(int(twin.pca().reg(0xFE)), int(want[0xFE])) << step << ": PRESCALE";
    mark = twin.pca().writeCount();
    snapshot();
    twin.writeUart("g");  // on to the next call
  };

  runToStep("boot");
  EXPECT_EQ(twin.pca().writeCount(), 0u) << "nothing may touch the board before pwmSetup()";
  snapshot();
  expectWrites("boot", {});

  const std::string printed = runToStep("pwmSetup");
  EXPECT_NE(printed.find("twbr 72"), std::string::npos)
      << "Wire must stay at its default 100 kHz, as v1.0 left it: " << printed;
  expectWrites("pwmSetup", kV1PwmSetupWrites);
  EXPECT_EQ(int(twin.pca().reg(0x00)), 0x20) << "MODE1: auto-increment, All-Call off";

  V1Arithmetic v1;
  runToStep("setAngles");
  expectWrites("setAngles", v1StartPullWrites(v1, 120, 500));

  v1.pullIncrement(3, 90, 1);
  v1.pullIncrement(1, 120, 3);
  runToStep("pullIncrement");
  expectWrites("pullIncrement", v1StartPullWrites(v1, 120, 500));

  v1.angle[4 * 1 + 2] = 33.9;
  runToStep("singleServoAdjust");
  expectWrites("singleServoAdjust", v1StartPullWrites(v1, 120, 500));

  v1.pullIncrement(1, 30, 2);  // easyPull at 180 deg is card 2
  runToStep("easyPull");
  expectWrites("easyPull", v1StartPullWrites(v1, 120, 500));

  const double edges[12] = {0, 180, 90, 200, -10, 45, 179.9, 0.5, 1, 120, 60, 30};
  for (int i = 0; i < 12; ++i) v1.angle[i] = edges[i];
  runToStep("edges");
  const std::vector<RegisterWrite> edge_writes = v1StartPullWrites(v1, 0, 4200);
  expectWrites("edges", edge_writes);
  // 0 ticks: ON = OFF = 0 (no pulse); 4200: OFF_H's full-off bit (0x1068).
  EXPECT_EQ(int(twin.pca().reg(0x06 + 4 * 0 + 3)), 0x00);
  EXPECT_EQ(int(twin.pca().reg(0x06 + 4 * 1 + 2)), 0x68);
  EXPECT_EQ(int(twin.pca().reg(0x06 + 4 * 1 + 3)), 0x10);

  runToStep("pwmSetup again");
  expectWrites("pwmSetup again", kV1PwmSetupWrites);  // the channels keep their pulses
}
