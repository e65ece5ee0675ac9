// The controller's state machine on the default ENDO: energising from rest, synchronized
// moves, speed and duration, stop, relax, limits, watchdog, bus errors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "helpers.h"

namespace endo {
namespace {

using test::RecordingBus;
using test::ticksAt;

const float kDeg = 0.0174532925f;
// Servo positions are pulses in 1/16 us: 10.3 us per degree on ENDO's servos, so a read-back
// angle is within half a step, 0.003 deg, of the commanded one.
const float kPulseStep_deg = 0.004f;

class ControllerTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(c.begin(0), Status::kOk); }
  // Runs update() every ms from..to and returns the last event seen that is not kNone.
  Event run(uint32_t from, uint32_t to) {
    Event last = Event::kNone;
    for (uint32_t t = from; t <= to; ++t) {
      const Event e = c.update(t);
      if (e != Event::kNone) last = e;
    }
    return last;
  }
  RecordingBus bus;
  Controller c{&kEndoBoard, bus, Mapping::kPaper};
};

TEST_F(ControllerTest, StartsRelaxedWithOutputsOffAndThePrescaleSet) {
  EXPECT_EQ(c.state(), MotionState::kRelaxed);
  EXPECT_EQ(bus.all_off, 1);
  ASSERT_EQ(bus.prescales.size(), 1u);
  EXPECT_EQ(bus.prescales[0], 121);  // round(25 MHz / (4096 * 50 Hz)) - 1
  EXPECT_EQ(bus.writes, 0);
  EXPECT_EQ(c.servoCount(), 13);
  EXPECT_TRUE(c.hasGripper());
  run(0, 1000);
  EXPECT_EQ(bus.writes, 0) << "nothing is driven until a command";
}

TEST_F(ControllerTest, FirstMoveEnergisesAtRestThenMovesSlowly) {
  ASSERT_EQ(c.setSegment(0, 0.0f, 90.0f * kDeg, 100), Status::kOk);
  // Energised at the rest pose (every tendon servo at zero, gripper open) before moving.
  for (int ch = 0; ch < 13; ++ch) EXPECT_EQ(bus.ticks[ch], ticksAt(0.0f)) << ch;
  EXPECT_EQ(c.state(), MotionState::kMoving);
  // Largest travel 180 deg (the pulled tendon of segment 0) at the start-up speed; the
  // degrees-per-pulse factor is rounded up, so the limit holds at the price of a millisecond.
  const uint32_t nominal =
      static_cast<uint32_t>(1.5f * 180.0f / (kStartupSpeed_cdeg_per_s / 100.0f) * 1000.0f) + 1;
  EXPECT_GE(c.moveDuration(), nominal);
  EXPECT_LE(c.moveDuration(), nominal + 2);
  EXPECT_EQ(run(100, 100 + c.moveDuration()), Event::kArrived);
  EXPECT_EQ(c.state(), MotionState::kHolding);
}

TEST_F(ControllerTest, PaperMappingBendsSegmentZeroAsComputedByHand) {
  // theta1 = 0 (+X), theta2 = 90 deg on segment 0. Pull S = gaps * 2 D sin(theta2 / 2 gaps)
  // with D = 2 * 5.5 mm; pulley R_0 = S_max / pi (eq. 1), so the pulled servo turns 180 deg,
  // its neighbours half that, the opposite one not at all. Progressive compensation carries
  // psi_0 into segments 1 (R_1 = 2 R_0: 90 deg) and 2 (psi_0 + psi_1 = 2 psi_0, R_2 = 3 R_0:
  // 120 deg).
  ASSERT_EQ(c.setSegment(0, 0.0f, 90.0f * kDeg, 0), Status::kOk);
  run(0, c.moveDuration() + 1);
  const float expected[12] = {180, 90, 0, 90, 90, 45, 0, 45, 120, 60, 0, 60};
  for (uint8_t s = 0; s < 12; ++s) {
    EXPECT_NEAR(c.servoTarget_deg(s), expected[s], 0.01f) << "servo " << int(s);
    // 120 deg is 373.50 ticks: a pulse 0.003 deg either side rounds either way.
    EXPECT_NEAR(bus.ticks[s], ticksAt(expected[s]), expected[s] == 120 ? 1 : 0)
        << "servo " << int(s);
  }
  EXPECT_EQ(bus.ticks[0], 500);  // the v1.0 library's SERVOMAX at 180 deg
  EXPECT_EQ(bus.ticks[2], 120);  // and SERVOMIN at 0
  EXPECT_EQ(c.lastClamped(), 0);
}

TEST_F(ControllerTest, MovesAreSynchronizedAndRespectTheSpeedLimit) {
  ASSERT_EQ(c.setSegment(0, 0.0f, 30.0f * kDeg, 0), Status::kOk);
  run(0, c.moveDuration() + 1);
  ASSERT_EQ(c.setMaxSpeed(50.0f), Status::kOk);
  const uint32_t t0 = 100000;
  float start[13];
  for (uint8_t s = 0; s < 13; ++s) start[s] = c.servoAngle_deg(s, t0);
  ASSERT_EQ(c.setSegment(1, 45.0f * kDeg, 60.0f * kDeg, t0), Status::kOk);
  const uint32_t d = c.moveDuration();
  float largest = 0.0f;
  for (uint8_t s = 0; s < 13; ++s)
    largest = std::max(largest, std::fabs(c.servoTarget_deg(s) - start[s]));
  EXPECT_EQ(d, static_cast<uint32_t>(1.5f * largest * 1000.0f / 50.0f) + 1);
  // Halfway in time every moving servo is halfway in angle.
  for (uint8_t s = 0; s < 13; ++s) {
    const float travel = c.servoTarget_deg(s) - start[s];
    if (std::fabs(travel) < 1e-3f) continue;
    EXPECT_NEAR((c.servoAngle_deg(s, t0 + d / 2) - start[s]) / travel, 0.5f, 2e-3f) << int(s);
  }
  // Writes happen once per PCA9685 frame, not on every update.
  const int before = bus.writes;
  run(t0, t0 + 200);
  EXPECT_LE(bus.writes - before, 11 * 2);
  EXPECT_GE(bus.writes - before, 10);
}

TEST_F(ControllerTest, DurationStretchesAMove) {
  ASSERT_EQ(c.setDuration(8000), Status::kOk);
  ASSERT_EQ(c.setServoAngle(5, 1.0f, 0), Status::kOk);
  EXPECT_EQ(c.moveDuration(), 8000u);
  EXPECT_EQ(c.setDuration(kMaxDuration_ms + 1), Status::kOutOfRange);
  EXPECT_EQ(c.setMaxSpeed(0.0f), Status::kOutOfRange);
  EXPECT_EQ(c.setMaxSpeed(1000.0f), Status::kOutOfRange) << "faster than an MG996R";
}

TEST_F(ControllerTest, StopHoldsAtOnceWhereTheServosAre) {
  ASSERT_EQ(c.setServoAngle(4, 100.0f, 0), Status::kOk);
  const uint32_t mid = c.moveDuration() / 2;
  run(0, mid);
  const int writes = bus.writes;
  ASSERT_EQ(c.stop(mid), Status::kOk);
  EXPECT_EQ(bus.writes, writes + 1) << "written at once, not at the next update";
  EXPECT_EQ(c.state(), MotionState::kHolding);
  const int held = bus.ticks[4];
  EXPECT_GT(held, ticksAt(0.0f));
  EXPECT_LT(held, ticksAt(100.0f));
  run(mid, mid + 20000);
  EXPECT_EQ(bus.ticks[4], held);
  EXPECT_NEAR(c.servoAngle_deg(4, mid + 20000), c.servoTarget_deg(4), 1e-6f);
}

TEST_F(ControllerTest, RelaxSwitchesOffAndTheNextMoveStartsFromRest) {
  ASSERT_EQ(c.setServoAngle(0, 60.0f, 0), Status::kOk);
  run(0, c.moveDuration() + 1);
  ASSERT_EQ(c.relax(), Status::kOk);
  EXPECT_EQ(c.state(), MotionState::kRelaxed);
  for (int ch = 0; ch < 16; ++ch) EXPECT_EQ(bus.ticks[ch], -1);
  EXPECT_EQ(c.servoAngle_deg(0, 0), 0.0f);
  ASSERT_EQ(c.setServoAngle(1, 10.0f, 50000), Status::kOk);
  EXPECT_EQ(bus.ticks[0], ticksAt(0.0f)) << "servo 0 re-energised at rest, not at 60 deg";
}

TEST_F(ControllerTest, RejectedCommandsChangeNothing) {
  ASSERT_EQ(c.setServoAngle(3, 20.0f, 0), Status::kOk);
  run(0, c.moveDuration() + 1);
  const int writes = bus.writes;
  EXPECT_EQ(c.setServoAngle(3, 180.5f, 10), Status::kOutOfRange);
  EXPECT_EQ(c.setServoAngle(3, -0.5f, 10), Status::kOutOfRange);
  EXPECT_EQ(c.setServoAngle(3, NAN, 10), Status::kOutOfRange);
  EXPECT_EQ(c.setServoAngle(14, 10.0f, 10), Status::kNoSuchServo);
  EXPECT_EQ(c.setServoPulse(3, 400.0f, 10), Status::kOutOfRange);
  EXPECT_EQ(c.setGripper(91.0f, 10), Status::kOutOfRange) << "past closed_deg";
  Pose p = straightPose();
  p.theta2_rad[2] = 91.0f * kDeg;
  EXPECT_EQ(c.setPose(p, 10), Status::kOutOfRange);
  p.theta2_rad[2] = -1.0f * kDeg;
  EXPECT_EQ(c.setPose(p, 10), Status::kOutOfRange);
  EXPECT_EQ(c.setSegment(3, 0.0f, 0.1f, 10), Status::kNoSuchSegment);
  EXPECT_EQ(c.state(), MotionState::kHolding);
  EXPECT_NEAR(c.servoTarget_deg(3), 20.0f, kPulseStep_deg);
  run(10, 5000);
  EXPECT_EQ(bus.writes, writes);
}

TEST_F(ControllerTest, NoWriteEverLeavesTheLimits) {
  // Random poses in both mappings, raw moves and stops: every tick written stays within the
  // ticks of [min_angle_deg, max_angle_deg].
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> t1(-360.0f, 360.0f), t2(0.0f, 90.0f), a(-20.0f, 200.0f);
  const int lo = ticksAt(0.0f), hi = ticksAt(180.0f);
  uint32_t t = 0;
  for (int i = 0; i < 300; ++i) {
    c.setMapping(i % 2 ? Mapping::kConstantCurvature : Mapping::kPaper);
    Pose p = straightPose();
    for (int s = 0; s < 3; ++s) {
      p.theta1_rad[s] = t1(rng) * kDeg;
      p.theta2_rad[s] = t2(rng) * kDeg;
    }
    if (i % 5 == 3) {
      c.setServoAngle(static_cast<uint8_t>(i % 12), a(rng), t);
    } else if (i % 7 == 0) {
      c.stop(t);
    } else {
      ASSERT_EQ(c.setPose(p, t), Status::kOk);
    }
    for (uint32_t k = 0; k < 400; k += 7) {
      c.update(t + k);
      for (int ch = 0; ch < 12; ++ch) {
        if (bus.ticks[ch] < 0) continue;
        ASSERT_GE(bus.ticks[ch], lo);
        ASSERT_LE(bus.ticks[ch], hi);
      }
    }
    t += 400;
  }
}

TEST_F(ControllerTest, ClampsArePerformedAndCounted) {
  // cc mapping, all three segments bent the same way: the distal tendons need more rotation
  // than the pulleys give (and the opposite ones would pay out below zero).
  c.setMapping(Mapping::kConstantCurvature);
  Pose p = straightPose();
  for (int s = 0; s < 3; ++s) p.theta2_rad[s] = 90.0f * kDeg;
  ASSERT_EQ(c.setPose(p, 0), Status::kOk);
  EXPECT_GT(c.lastClamped(), 0);
  for (uint8_t s = 0; s < 12; ++s) {
    EXPECT_GE(c.servoTarget_deg(s), 0.0f);
    EXPECT_LE(c.servoTarget_deg(s), 180.0f);
  }
}

TEST_F(ControllerTest, WatchdogHoldsOrRelaxesWhenTheHostGoesSilent) {
  ASSERT_EQ(c.setServoAngle(0, 90.0f, 0), Status::kOk);
  c.setWatchdog(500, SafeAction::kHold, 0);
  EXPECT_EQ(run(0, 400), Event::kNone);
  c.feedWatchdog(400);
  EXPECT_NE(run(401, 900), Event::kWatchdog);
  EXPECT_EQ(c.update(901), Event::kWatchdog);
  EXPECT_TRUE(c.watchdogTripped());
  EXPECT_EQ(c.state(), MotionState::kHolding) << "held where it was, mid-move";
  EXPECT_LT(c.servoTarget_deg(0), 90.0f);
  EXPECT_EQ(run(902, 5000), Event::kNone) << "fires once";
  c.feedWatchdog(5000);
  c.setWatchdog(300, SafeAction::kRelax, 5000);
  EXPECT_EQ(run(5000, 5301), Event::kWatchdog);
  EXPECT_EQ(c.state(), MotionState::kRelaxed);
  c.setWatchdog(0, SafeAction::kHold, 6000);
  EXPECT_EQ(run(6000, 100000), Event::kNone);
}

TEST_F(ControllerTest, BusErrorsAreReported) {
  bus.fail = true;
  ASSERT_EQ(c.setServoAngle(0, 10.0f, 0), Status::kOk);
  EXPECT_EQ(c.update(0), Event::kBusError);
  EXPECT_GT(c.busErrors(), 0);
  EXPECT_EQ(c.relax(), Status::kBusError);
}

TEST_F(ControllerTest, CalibrationShiftsTheZeroAndRetimesTheOscillator) {
  Calibration cal = c.calibration();
  cal.zero_cdeg[0] = 1000;  // 10 deg
  cal.direction[2] = -1;
  cal.oscillator_hz = 27000000UL;  // the v1.0 library's setting
  ASSERT_EQ(c.setCalibration(cal, 0), Status::kOk);
  ASSERT_EQ(bus.prescales.back(), 131);  // round(27e6 / 204800) - 1
  ASSERT_EQ(c.setSegment(0, 0.0f, 45.0f * kDeg, 0), Status::kOk);
  RobotConfig robot = kEndoRobot;
  applyCalibration(c.calibration(), robot);
  const float pull = paperBoundaryPull_mm(robot.segments[0], 0, 45.0f * kDeg);
  // A pose's angle is kept as a pulse (within 0.003 deg) and read back to 0.01 deg.
  EXPECT_NEAR(c.servoTarget_deg(0),
              10.0f + pull / robot.segments[0].tendons[0].servo.pulley_radius_mm / kDeg, 0.0085f);
  cal.zero_cdeg[0] = 18100;
  EXPECT_EQ(c.setCalibration(cal, 0), Status::kOutOfRange);
  EXPECT_EQ(c.calibration().zero_cdeg[0], 1000);
}

}  // namespace
}  // namespace endo
