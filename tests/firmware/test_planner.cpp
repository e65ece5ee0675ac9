// Motion planner: synchronized smoothstep moves in pulses (1/16 us), speed limit, minimum
// duration, freeze.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "endo/core/motion_planner.h"

namespace endo {
namespace {

TEST(Smoothstep, IsTheRoundedCurveAndNeverDecreases) {
  EXPECT_EQ(smoothstepQ16(0), 0u);
  EXPECT_EQ(smoothstepQ16(32768), 32768u);
  EXPECT_EQ(smoothstepQ16(65536), 65536u);
  EXPECT_EQ(smoothstepQ16(1000000), 65536u);
  uint32_t last = 0;
  for (uint32_t u = 0; u <= 65536; ++u) {
    // exact: 65536 s(u / 65536) = u^2 (3 * 65536 - 2u) / 2^32, in 64 bits; halves up below
    // the middle, and mirrored above it
    const uint64_t low = std::min<uint64_t>(u, 65536 - u);
    const uint64_t nearest = (low * low * (3 * 65536 - 2 * low) + (1ULL << 31)) >> 32;
    const uint32_t s = smoothstepQ16(u);
    ASSERT_EQ(s, u <= 32768 ? nearest : 65536 - nearest) << u;
    ASSERT_GE(s, last) << u;
    last = s;
  }
}

// Degrees in the planner's Q20 travel unit.
uint32_t q20(double deg) { return static_cast<uint32_t>(deg * 1048576.0 + 0.5); }

TEST(MoveDuration, FollowsTheSpeedLimitAndTheMinimum) {
  // Peak smoothstep speed is 1.5 x mean: 1.5 * 90 / 60 deg/s = 2.25 s, +1 ms.
  EXPECT_EQ(moveDuration_ms(q20(90), 6000, 0), 2251u);
  EXPECT_EQ(moveDuration_ms(q20(10), 10000, 5000), 5000u);  // slower, never faster
  EXPECT_EQ(moveDuration_ms(q20(100), 1000, 100), 15001u);
  EXPECT_EQ(moveDuration_ms(0, 6000, 0), 0u);  // nothing moves: arrive at once
  EXPECT_EQ(moveDuration_ms(0, 6000, 300), 300u);
  EXPECT_EQ(moveDuration_ms(q20(90), 0, 0), 0u);  // no speed: no move
  // Against the formula, truncated: within a millisecond for travels and speeds of every size.
  for (double deg = 0.01; deg < 1500.0; deg *= 1.37) {
    for (uint32_t cdeg_per_s = 10; cdeg_per_s < 100000; cdeg_per_s = cdeg_per_s * 3 + 7) {
      const double exact = std::floor(1.5 * deg * 1000.0 / (cdeg_per_s / 100.0)) + 1.0;
      ASSERT_NEAR(static_cast<double>(moveDuration_ms(q20(deg), cdeg_per_s, 0)), exact, 1.0)
          << deg << " deg at " << cdeg_per_s << " cdeg/s";
    }
  }
}

TEST(MotionPlanner, TheLimitHoldsOverTheWholeMove) {
  // 1440 units of 1/16 us at 16 units per degree: 90 degrees.
  MotionPlanner p;
  p.place(0, 10000);
  p.place(1, 20000);
  p.freeze(1000);
  p.setTarget(0, 11440);
  p.setTarget(1, 19520);
  EXPECT_EQ(p.travel(0), 1440);
  EXPECT_EQ(p.travel(1), 480);
  const uint32_t d = moveDuration_ms(q20(90), 6000, 0);
  p.start(1000, d);
  // Measured peak speed, sampled every ms, stays within the limit.
  float peak = 0.0f;
  for (uint32_t t = 1000; t < 1000 + d; ++t) {
    const float step = std::fabs(static_cast<float>(p.pulse(0, p.progress(t + 1))) -
                                 static_cast<float>(p.pulse(0, p.progress(t))));
    peak = std::max(peak, step / 16.0f * 1000.0f);  // deg/s
  }
  // One unit of rounding per sample is 62.5 deg/s at 1 ms steps: compare over 100 ms
  // windows, where it is 0.6 deg/s (and the smoothstep's curvature less than that).
  float peak100 = 0.0f;
  for (uint32_t t = 1000; t + 100 < 1000 + d; ++t) {
    const float step = std::fabs(static_cast<float>(p.pulse(0, p.progress(t + 100))) -
                                 static_cast<float>(p.pulse(0, p.progress(t))));
    peak100 = std::max(peak100, step / 16.0f * 10.0f);
  }
  EXPECT_LE(peak100, 60.0f + 0.7f);
  EXPECT_GT(peak100, 59.0f);
  EXPECT_LE(peak, 62.5f + 60.0f);
}

TEST(MotionPlanner, AllServosArriveTogether) {
  MotionPlanner p;
  for (uint8_t i = 0; i < 4; ++i) p.place(i, 16000);
  p.freeze(0);
  p.setTarget(0, 16000 + 9000);
  p.setTarget(1, 16000 + 1000);
  p.setTarget(2, 16000 - 4500);
  const uint32_t d = 900;
  p.start(0, d);
  for (uint32_t t = 1; t < d; t += d / 7) {
    const uint32_t s = p.progress(t);
    // Same fraction of the way for every moving servo: they share one profile.
    const double f0 = (p.pulse(0, s) - 16000) / 9000.0;
    const double f1 = (p.pulse(1, s) - 16000) / 1000.0;
    const double f2 = (16000 - p.pulse(2, s)) / 4500.0;
    EXPECT_NEAR(f0, f1, 1e-3);
    EXPECT_NEAR(f2, f1, 1e-3);
    EXPECT_EQ(p.pulse(3, s), 16000);
    EXPECT_TRUE(p.moving(t));
  }
  EXPECT_FALSE(p.moving(d));
  EXPECT_EQ(p.pulse(0, p.progress(d)), 25000);
  EXPECT_EQ(p.pulse(2, p.progress(d)), 11500);
  EXPECT_EQ(p.remaining_ms(d), 0u);
  EXPECT_EQ(p.progress(0), 0u);  // the first write of a move is its start
  EXPECT_EQ(p.progress(d), kProgressDone);
}

TEST(MotionPlanner, FreezeStopsWhereTheServosAre) {
  MotionPlanner p;
  p.place(0, 10000);
  p.freeze(0);
  p.setTarget(0, 30000);
  p.start(0, 2000);
  const uint16_t at = p.pulse(0, p.progress(1000));
  EXPECT_NEAR(at, 20000, 1);  // smoothstep is half way at half the time
  p.freeze(1000);
  EXPECT_FALSE(p.moving(1000));
  EXPECT_EQ(p.pulse(0, p.progress(1000 + 10000)), at);
  EXPECT_EQ(p.target(0), at);
  EXPECT_EQ(p.travel(0), 0);
}

TEST(MotionPlanner, InterpolationStaysBetweenTheEnds) {
  MotionPlanner p;
  p.place(0, 65535);
  p.place(1, 0);
  p.freeze(0);
  p.setTarget(0, 0);
  p.setTarget(1, 65535);
  p.start(0, 1000);
  uint16_t last0 = 65535;
  uint16_t last1 = 0;
  for (uint32_t t = 0; t <= 1000; ++t) {
    const uint32_t s = p.progress(t);
    EXPECT_LE(p.pulse(0, s), last0);
    EXPECT_GE(p.pulse(1, s), last1);
    last0 = p.pulse(0, s);
    last1 = p.pulse(1, s);
  }
  EXPECT_EQ(last0, 0);
  EXPECT_EQ(last1, 65535);
}

TEST(MotionPlanner, ProgressFollowsTheCurveOnLongMoves) {
  // Moves longer than 65.5 s scale elapsed time and duration down before dividing.
  MotionPlanner p;
  p.place(0, 0);
  p.freeze(0);
  p.setTarget(0, 60000);
  const uint32_t d = 600000;  // the longest move the controller takes
  p.start(0, d);
  for (uint32_t t = 0; t < d; t += 997) {
    const double x = static_cast<double>(t) / d;
    ASSERT_NEAR(static_cast<double>(p.progress(t)), 65536.0 * x * x * (3.0 - 2.0 * x), 6.0) << t;
  }
}

TEST(MotionPlanner, SurvivesMillisWrapAround) {
  MotionPlanner p;
  p.place(0, 0);
  const uint32_t t0 = 0xFFFFFF00u;
  p.freeze(t0);
  p.setTarget(0, 480);
  const uint32_t d = 751;
  p.start(t0, d);
  EXPECT_TRUE(p.moving(t0 + d / 2));  // wraps past zero
  EXPECT_FALSE(p.moving(t0 + d));
  EXPECT_GT(p.pulse(0, p.progress(t0 + d / 2)), 0);
}

}  // namespace
}  // namespace endo
