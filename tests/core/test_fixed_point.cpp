// The pose path's integer primitives against their defining formulas (portable forms; the
// AVR-only assembly is checked on the simulated chip by tests/avr/FixedPointCheck).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "endo/core/fixed_point.h"

namespace endo {
namespace {

constexpr double kPi = 3.14159265358979323846;

int32_t referenceMulShift16(int32_t a, int32_t b) {
  return static_cast<int32_t>(static_cast<uint32_t>((static_cast<int64_t>(a) * b + 0x8000) >> 16));
}

TEST(FixedPoint, MulShift16IsTheRounded64BitProduct) {
  const int32_t edges[] = {0,      1,       -1,       0x7FFF,     0x8000,    -0x8000,
                           0xFFFF, 0x10000, -0x10000, 0x7FFFFFFF, INT32_MIN, -0x7FFFFFFF,
                           113034, -113034, 102944,   12216795};
  for (int32_t a : edges) {
    for (int32_t b : edges) EXPECT_EQ(mulShift16(a, b), referenceMulShift16(a, b)) << a << " " << b;
  }
  std::mt19937 rng(7);
  for (int n = 0; n < 200000; ++n) {
    const int bits_a = 1 + static_cast<int>(rng() % 32);
    const int bits_b = 1 + static_cast<int>(rng() % 32);
    const int32_t a = static_cast<int32_t>(rng() >> (32 - bits_a)) * ((rng() & 1) ? -1 : 1);
    const int32_t b = static_cast<int32_t>(rng() >> (32 - bits_b)) * ((rng() & 1) ? -1 : 1);
    ASSERT_EQ(mulShift16(a, b), referenceMulShift16(a, b)) << a << " " << b;
  }
  // Rounds to nearest, halves up.
  EXPECT_EQ(mulShift16(3, 0x8000), 2);    // 1.5 -> 2
  EXPECT_EQ(mulShift16(-3, 0x8000), -1);  // -1.5 -> -1
}

TEST(FixedPoint, MulHigh16IsTheRoundedHighHalf) {
  std::mt19937 rng(11);
  int checked = 0;
  for (int n = 0; n < 200000; ++n) {
    const uint16_t a = static_cast<uint16_t>(rng());
    const uint32_t b = static_cast<uint32_t>(rng()) >> (rng() % 32);
    const uint64_t exact = (static_cast<uint64_t>(a) * b + 0x80000000ULL) >> 32;
    if (exact > 0xFFFF) continue;
    ++checked;
    ASSERT_EQ(mulHigh16(a, b), exact) << a << " " << b;
  }
  EXPECT_GT(checked, 100000);
}

TEST(FixedPoint, SineTableIsTheSineWithinThirtyFiveMillionths) {
  double worst = 0.0;
  for (uint32_t n = 0; n < 1u << 20; ++n) {
    const BinaryAngle32 a = n << 12;  // 2^20 angles over one turn
    const double exact = std::sin(2.0 * kPi * static_cast<double>(a) / 4294967296.0);
    worst = std::max(worst, std::fabs(sinQ16(a) / 65536.0 - exact));
    ASSERT_NEAR(cosQ16(a) / 65536.0, std::cos(2.0 * kPi * static_cast<double>(a) / 4294967296.0),
                3.5e-5);
  }
  EXPECT_LE(worst, 3.5e-5);
  RecordProperty("largest_difference", std::to_string(worst));
  // Exact on the quarter turns, where the mappings' boundary cases live.
  EXPECT_EQ(sinQ16(0), 0);
  EXPECT_EQ(sinQ16(0x40000000UL), kOneQ16);
  EXPECT_EQ(sinQ16(0x80000000UL), 0);
  EXPECT_EQ(sinQ16(0xC0000000UL), -65536);
  EXPECT_EQ(cosQ16(0), 65536);
  // Small angles keep their relative precision (the paper's factor divides them by 2 gaps).
  const BinaryAngle32 small = 43201331UL;  // 0.0632 rad
  EXPECT_NEAR(sinQ16(small) / 65536.0, std::sin(2.0 * kPi * small / 4294967296.0), 1e-5);
}

TEST(FixedPoint, SmoothedWaveIsThePapersWithinSevenHundredThousandths) {
  const double atan4 = std::atan(4.0);
  double worst = 0.0;
  for (uint32_t q = 0; q <= kWaveQuarter; ++q) {
    const double phi = kPi / 2.0 * q / kWaveQuarter;
    const double exact = std::atan(4.0 * std::cos(phi)) / atan4;
    worst = std::max(worst, std::fabs(smoothedWaveQ15(q) / 32768.0 - exact));
  }
  EXPECT_LE(worst, 7e-5);
  RecordProperty("largest_difference", std::to_string(worst));
  EXPECT_EQ(smoothedWaveQ15(0), kOneQ15);       // 1 on the start boundary
  EXPECT_EQ(smoothedWaveQ15(kWaveQuarter), 0);  // 0 on the end boundary
}

TEST(FixedPoint, DegreesAsTypedBecomeTheNearestBinaryAngle) {
  // Every millidegree over +-1000 degrees, against the exact rational rounding.
  for (int32_t mdeg = -1000000; mdeg <= 1000000; ++mdeg) {
    int32_t got = 0;
    ASSERT_TRUE(binaryFromDegrees(mdeg, 3, got));
    // nearest of mdeg * 65536 / 360000, halves up
    const int64_t num = static_cast<int64_t>(mdeg) * 65536;
    const int64_t expected = static_cast<int64_t>(
        std::floor((static_cast<double>(num) + 180000.0) / 360000.0));  // never a tie
    ASSERT_EQ(got, expected) << mdeg;
  }
  int32_t v = 0;
  ASSERT_TRUE(binaryFromDegrees(90, 0, v));
  EXPECT_EQ(v, 16384);
  ASSERT_TRUE(binaryFromDegrees(-3600, 1, v));  // -360.0
  EXPECT_EQ(v, -65536);
  ASSERT_TRUE(binaryFromDegrees(1250, 2, v));  // 12.50 deg = 2275.56 units
  EXPECT_EQ(v, 2276);
  ASSERT_TRUE(binaryFromDegrees(450001, 4, v));  // 45.0001 deg: more decimals are rounded
  EXPECT_EQ(v, 8192);
  ASSERT_TRUE(binaryFromDegrees(12345678, 5, v));  // 123.45678 deg -> 123.457 -> 22475.4
  EXPECT_EQ(v, 22475);
  ASSERT_TRUE(binaryFromDegrees(-999999999, 9, v));  // -0.999999999 deg -> -1.000
  EXPECT_EQ(v, -182);
  ASSERT_TRUE(binaryFromDegrees(10000, 1, v));  // 1000.0 deg: the limit itself
  EXPECT_FALSE(binaryFromDegrees(10001, 1, v));
  EXPECT_FALSE(binaryFromDegrees(100001, 2, v));
  EXPECT_FALSE(binaryFromDegrees(1001, 0, v));  // beyond 1000 degrees
  EXPECT_FALSE(binaryFromDegrees(-999999999, 0, v));
}

TEST(FixedPoint, CentidegreesOfABinaryAngleAreTheNearestAndGiveBackWhatWasTyped) {
  // Every binary angle over +-16 turns, against the exact rational rounding (halves away
  // from zero, on the magnitude).
  for (int32_t b = -(1L << 20) + 1; b < (1L << 20); ++b) {
    const int64_t magnitude = b < 0 ? -static_cast<int64_t>(b) : b;
    const int64_t nearest = (magnitude * 36000 + 32768) / 65536;
    ASSERT_EQ(centidegreesFromBinary(b), b < 0 ? -nearest : nearest) << b;
  }
  // A binary step is under half a centidegree: every angle typed with two decimals (here
  // +-720 deg) comes back as typed after its rounding to binary.
  for (int32_t cdeg = -72000; cdeg <= 72000; ++cdeg) {
    int32_t b = 0;
    ASSERT_TRUE(binaryFromDegrees(cdeg, 2, b));
    ASSERT_EQ(centidegreesFromBinary(b), cdeg) << cdeg;
  }
  EXPECT_EQ(centidegreesFromBinary(16384), 9000);
  EXPECT_EQ(centidegreesFromBinary(-32768), -18000);
}

TEST(FixedPoint, RadiansBecomeTheNearestBinaryAngle) {
  EXPECT_EQ(binaryFromRadians(0.0f), 0);
  EXPECT_EQ(binaryFromRadians(static_cast<float>(kPi / 2)), 16384);
  EXPECT_EQ(binaryFromRadians(static_cast<float>(-kPi)), -32768);
  EXPECT_EQ(binaryFromRadians(static_cast<float>(2 * kPi)), 65536);
  for (int n = -6000; n <= 6000; ++n) {
    const float rad = static_cast<float>(n) * 1e-3f;
    const double exact = static_cast<double>(rad) * 65536.0 / (2.0 * kPi);
    EXPECT_LE(std::fabs(binaryFromRadians(rad) - exact), 0.5 + 1e-3) << rad;
  }
  EXPECT_NEAR(radiansFromBinary(-16384), -kPi / 2, 1e-6);
}

}  // namespace
}  // namespace endo
