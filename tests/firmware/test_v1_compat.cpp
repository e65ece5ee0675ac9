// The v1.0 Continuum class: its arithmetic, computed by hand from the v1.0 rules, and what
// reaches the PCA9685 (a register model on the fake Wire bus).
#include <gtest/gtest.h>

#include <cmath>

#include "EndoContinuumV1.h"
#include "Wire.h"
#include "fake_pca9685.h"

namespace {

class V1Test : public ::testing::Test {
 protected:
  void SetUp() override {
    Wire.reset();
    Wire.detachAll();
    Wire.attach(&chip);
    robo.pwmSetup();
  }
  void TearDown() override { Wire.detachAll(); }
  FakePca9685 chip;
  Continuum robo{0, 3};
};

TEST_F(V1Test, PwmSetupUsesV1sOscillatorAndFiftyHertz) {
  EXPECT_EQ(chip.reg[0xFE], 131);  // round(27 MHz / (4096 * 50 Hz)) - 1
  EXPECT_FALSE(chip.sleeping());
}

TEST_F(V1Test, PullIncrementFollowsV1Arithmetic) {
  // cardTuner 0.5, sectionTuner 0 (v1.0 defaults). pullIncrement(3, 90, 1):
  // segments 0 and 1 (i < 2): card 1 += 90, neighbours += 0.5 * 90 * 0;
  // segment 2: card 1 += 90 * 3 / 3, neighbours 0 and 2 += 45.
  robo.pullIncrement(3, 90, 1);
  // pullIncrement(1, 120, 3): i = 0: +120 / +60; i = 1: +60 / +30; i = 2: +40 / +20.
  robo.pullIncrement(1, 120, 3);
  const double expected[3][4] = {{60, 90, 60, 120}, {30, 90, 30, 60}, {65, 90, 65, 40}};
  for (int s = 1; s <= 3; ++s) {
    for (int c = 0; c < 4; ++c)
      EXPECT_DOUBLE_EQ(robo.currentAngle(s, c), expected[s - 1][c]) << s << c;
  }
}

TEST_F(V1Test, SectionTunerFeedsTheNeighboursBelow) {
  robo.setCardinalTuner(0.4);
  robo.setSectionTuner(0.5);
  robo.pullIncrement(2, 40, 0);
  // Segment 0 (below): card 0 += 40, cards 3 and 1 += 0.4 * 40 * 0.5 = 8.
  EXPECT_NEAR(robo.currentAngle(1, 0), 40, 1e-5);
  EXPECT_NEAR(robo.currentAngle(1, 1), 8, 1e-5);
  EXPECT_NEAR(robo.currentAngle(1, 3), 8, 1e-5);
  EXPECT_NEAR(robo.currentAngle(1, 2), 0, 1e-5);
  // Segment 1 (i = 1 = section - 1): 40 * 2 / 2 = 40, neighbours 16; segment 2: 80 / 3.
  EXPECT_NEAR(robo.currentAngle(2, 0), 40, 1e-5);
  EXPECT_NEAR(robo.currentAngle(2, 3), 16, 1e-5);
  EXPECT_NEAR(robo.currentAngle(3, 0), 80.0 / 3.0, 1e-5);
  EXPECT_NEAR(robo.currentAngle(3, 1), 0.4 * 80.0 / 3.0, 1e-5);
}

TEST_F(V1Test, PulseLengthIsArduinoMapOfTheTruncatedAngle) {
  EXPECT_EQ(robo.pulseLength(0), 120);
  EXPECT_EQ(robo.pulseLength(90), 310);    // 90 * 380 / 180 + 120
  EXPECT_EQ(robo.pulseLength(45.9), 215);  // truncated to 45: 45 * 380 / 180 = 95
  EXPECT_EQ(robo.pulseLength(1.99), 122);  // 1 * 380 / 180 = 2 (integer division)
  EXPECT_EQ(robo.pulseLength(-5), 120);    // below the band: constrained
  EXPECT_EQ(robo.pulseLength(200), 500);   // above: constrained
  robo.setPWMBounds(150, 600);
  EXPECT_EQ(robo.pulseLength(180), 600);
  EXPECT_EQ(robo.pulseLength(60), 300);  // 60 * 450 / 180 + 150
}

TEST_F(V1Test, StartPullWritesEveryServoAsV1Did) {
  double x[12] = {0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 180};
  Wire.reset();
  robo.setAngles(x);
  for (int ch = 0; ch < 12; ++ch) EXPECT_EQ(chip.ticks(ch), robo.pulseLength(x[ch])) << ch;
  EXPECT_EQ(chip.ticks(12), -1) << "channel 12 untouched (off)";
  // v1.0's setPWM(i, 0, ticks): one transaction per channel, register address and 4 bytes.
  ASSERT_EQ(Wire.log.size(), 12u) << "one transaction per servo";
  EXPECT_EQ(Wire.log[0].data.size(), 5u);
  EXPECT_FALSE(Wire.overflowed);
  robo.singleServoAdjust(2, 33, 3);
  EXPECT_EQ(chip.ticks(7), robo.pulseLength(33));
}

TEST_F(V1Test, EasyPullOnACardIsPullIncrement) {
  Continuum other(0, 3);
  robo.easyPull(2, 45, 90);
  other.pullIncrement(2, 45, 1);
  for (int s = 1; s <= 3; ++s) {
    for (int c = 0; c < 4; ++c) EXPECT_DOUBLE_EQ(robo.currentAngle(s, c), other.currentAngle(s, c));
  }
}

TEST_F(V1Test, EasyPullBetweenCardsUsesThePapersSmoothedWave) {
  robo.easyPull(1, 30, 45);
  // phi = 45 deg: both cards get 30 * atan(4 * sqrt(2) / 2) / atan(4).
  const double both = 30 * std::atan(4 * std::sqrt(0.5)) / std::atan(4.0);
  EXPECT_NEAR(robo.currentAngle(1, 0), both, 1e-4);
  EXPECT_NEAR(robo.currentAngle(1, 1), both, 1e-4);
  EXPECT_EQ(robo.currentAngle(1, 2), 0);
  EXPECT_EQ(robo.currentAngle(2, 0), 0) << "v1.0 moved only the section's own servos";
  robo.easyPull(1, 30, 350);  // 80 deg past card 3, towards card 0
  EXPECT_NEAR(robo.currentAngle(1, 3),
              30 * std::atan(4 * std::cos(80 * M_PI / 180)) / std::atan(4.0), 1e-4);
}

}  // namespace
