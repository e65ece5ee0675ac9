// A variant robot through the whole chain a user takes: robot file -> `endo firmware-config`
// (run at build time, tests/CMakeLists.txt) -> generated header -> the controller and the
// protocol on the host. The board description in the header must be exactly what
// endo::boardConfig() makes of the RobotConfig beside it, and the robot must move within its
// own limits: 2 segments of 3 tendons off the cardinal axes, 270 deg servos, reversed horns,
// calibrated zeros, a 60 Hz frame on a 26.312 MHz chip, a gripper that closes towards 0 deg.
#include <gtest/gtest.h>

#include <cstring>

#include "helpers.h"
#include "variant_robot.h"

namespace endo {
namespace {

void expectSameServo(const BoardServo& a, const BoardServo& b, int s) {
  EXPECT_EQ(a.pulse_q4_per_um_q16, b.pulse_q4_per_um_q16) << s;
  EXPECT_EQ(a.min_pulse_us, b.min_pulse_us) << s;
  EXPECT_EQ(a.max_pulse_us, b.max_pulse_us) << s;
  EXPECT_EQ(a.range_cdeg, b.range_cdeg) << s;
  EXPECT_EQ(a.zero_cdeg, b.zero_cdeg) << s;
  EXPECT_EQ(a.min_cdeg, b.min_cdeg) << s;
  EXPECT_EQ(a.max_cdeg, b.max_cdeg) << s;
  EXPECT_EQ(a.deg_per_pulse_q4_q20, b.deg_per_pulse_q4_q20) << s;
  EXPECT_EQ(a.channel, b.channel) << s;
  EXPECT_EQ(a.direction, b.direction) << s;
}

TEST(VariantRobot, TheGeneratedBoardIsTheConversionOfTheGeneratedRobot) {
  BoardConfig expected;
  ASSERT_EQ(boardConfig(kVariantRobot, expected), MappingStatus::kOk);
  const BoardConfig& got = kVariantBoard;
  ASSERT_EQ(got.geometry.segment_count, 2);
  for (int i = 0; i < 2; ++i) {
    const SegmentGeometry& g = got.geometry.segments[i];
    const SegmentGeometry& e = expected.geometry.segments[i];
    EXPECT_EQ(g.gap_count, e.gap_count);
    EXPECT_EQ(g.half_gap_reciprocal_q24, e.half_gap_reciprocal_q24);
    EXPECT_EQ(g.tendon_count, 3);
    EXPECT_EQ(g.max_bend, e.max_bend);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(g.tendons[k].angle, e.tendons[k].angle);
      EXPECT_EQ(g.tendons[k].offset_um, 7250);
    }
    EXPECT_EQ(got.segment_length_um[i], expected.segment_length_um[i]);
  }
  EXPECT_EQ(got.tendon_servo_count, 6);
  EXPECT_EQ(got.servo_count, 7);
  for (int s = 0; s < 7; ++s) expectSameServo(got.servos[s], expected.servos[s], s);
  EXPECT_EQ(got.servos[1].zero_cdeg, 2150);  // calibrated zero 21.5 deg
  EXPECT_EQ(got.servos[4].direction, -1);    // reversed horn
  EXPECT_EQ(got.gripper_open_cdeg, 12000);
  EXPECT_EQ(got.gripper_closed_cdeg, 3550);
  EXPECT_EQ(got.i2c_address, 0x41);
  EXPECT_EQ(got.oscillator_hz, 26312000UL);
  EXPECT_EQ(got.frame_centihz, 6000UL);
  EXPECT_EQ(got.servo_speed_cdeg_per_s, 30000UL);
  EXPECT_EQ(kVariantMapping, Mapping::kConstantCurvature);
}

TEST(VariantRobot, TheControllerDrivesItWithinItsLimits) {
  test::RecordingBus bus;
  Controller c(&kVariantBoard, bus, kVariantMapping);
  ASSERT_EQ(c.begin(0), Status::kOk);
  // round(26.312e6 / (4096 * 60)) - 1 = 106
  EXPECT_EQ(bus.prescales.back(), 106);
  EXPECT_EQ(c.segmentCount(), 2);
  EXPECT_EQ(c.servoCount(), 7);
  // Every direction and the largest bends: each write stays within every servo's limits.
  const int32_t bend0 = c.maxBend(0);
  const int32_t bend1 = c.maxBend(1);
  uint32_t now = 0;
  for (uint32_t t1 = 0; t1 < 65536; t1 += 4096) {
    FixedPose pose = FixedPose();
    pose.theta1[0] = static_cast<BinaryAngle>(t1);
    pose.theta2[0] = bend0;
    pose.theta1[1] = static_cast<BinaryAngle>(65535 - t1);
    pose.theta2[1] = bend1;
    ASSERT_EQ(c.setPose(pose, now), Status::kOk);
    for (uint32_t end = now + c.moveDuration() + 40; now < end; now += 20) {
      c.update(now);
      for (uint8_t s = 0; s < c.servoCount(); ++s) {
        BoardServo servo;
        c.boardServo(s, servo);
        const int32_t angle = c.servoAngle_cdeg(s, now);
        ASSERT_GE(angle, servo.min_cdeg - 1) << int(s);
        ASSERT_LE(angle, servo.max_cdeg + 1) << int(s);
      }
    }
  }
  // The gripper: open, close, nothing past either.
  EXPECT_EQ(c.setGripper_cdeg(c.gripperPosition_cdeg(false), now), Status::kOk);
  EXPECT_EQ(c.servoTarget_cdeg(6), 3550);
  EXPECT_EQ(c.setGripper_cdeg(3549, now), Status::kOutOfRange);
  EXPECT_EQ(c.setGripper_cdeg(12001, now), Status::kOutOfRange);
  // A raw angle on a 270 deg servo, exactly as typed.
  EXPECT_EQ(c.setServoAngle_cdeg(9, 25999, now), Status::kOk);
  EXPECT_EQ(c.servoTarget_cdeg(4), 25999);
  EXPECT_EQ(c.setServoAngle_cdeg(9, 26001, now), Status::kOutOfRange);
}

TEST(VariantRobot, TheProtocolSpeaksItsUnits) {
  test::RecordingBus bus;
  test::StringSink out;
  test::RamStore store;
  Controller c(&kVariantBoard, bus, kVariantMapping);
  Protocol p(c, out, &store, 0);
  p.begin(0);
  out.take();
  const auto send = [&](const char* line) {
    p.handleLine(line, static_cast<uint8_t>(strlen(line)), 0);
    return out.take();
  };
  EXPECT_EQ(send("version"), "ok endo-fw " ENDO_FIRMWARE_VERSION
                             " protocol 2 segments 2 servos 7 inflight 62 queue 0 options "
                             "strict,watchdog,eeprom,gripper\r\n");
  EXPECT_EQ(send("limits 4"), "ok ch=4 min=10.0 max=260.0 zero=21.50 dir=1\r\n");
  EXPECT_EQ(send("limits 15"), "ok ch=15 min=35.5 max=120.0 zero=120.00 dir=1\r\n");
  EXPECT_EQ(send("cal show"), "ok osc=26312000 prescale=106 cal=defaults\r\n");
  EXPECT_EQ(send("pose 0 30 90").rfind("error: too few fields", 0), 0u);  // 2 segments: 4
  EXPECT_EQ(send("pose 30 45 270 60 0 0").rfind("error: too many fields", 0), 0u);
  EXPECT_EQ(send("pose 30 45 270 60").rfind("ok move ", 0), 0u);
  EXPECT_EQ(send("pose"), "ok 30.00 45.00 270.00 60.00\r\n");
}

}  // namespace
}  // namespace endo
