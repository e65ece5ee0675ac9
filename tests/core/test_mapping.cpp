// The paper's mapping and the constant-curvature mapping against hand computations.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "endo/core/mapping.h"
#include "endo/core/pulley.h"
#include "endo_like_robot.hpp"

namespace endo {
namespace {

constexpr float kDeg = 3.14159265f / 180.0f;

// Hand computation for ENDO (5 gaps per segment, tendon offset r = 5.5 mm, D = 2r = 11 mm),
// theta2 = 90 deg: each gap bends 18 deg, so per gap L - L1 = 2 D sin(9 deg)
// = 22 * 0.156434465 = 3.441558 mm, and the segment's pull S = 5 * 3.441558 = 17.207791 mm.
constexpr float kS90 = 17.207791f;
// The mappings compute in whole micrometres (fixed_point.h): a hand-computed pull is met to
// within one.
constexpr float kUm = 1e-3f;

TEST(PaperMapping, BoundaryPullsCardinalTendonAndHalvesNeighbours) {
  const RobotConfig robot = test::endoLikeRobot();
  float pull[kMaxTendons];
  paperSegmentPulls(robot.segments[0], 0.0f, 90 * kDeg, pull);
  EXPECT_NEAR(pull[0], kS90, kUm);         // L1 = L - 2 D sin(theta2/2), summed over gaps
  EXPECT_NEAR(pull[1], 0.5f * kS90, kUm);  // L2,4 = 0.5 L + 0.5 L1
  EXPECT_NEAR(pull[3], 0.5f * kS90, kUm);
  EXPECT_FLOAT_EQ(pull[2], 0.0f);  // L3 = L: the opposite tendon is unaltered
}

TEST(PaperMapping, BoundaryOnEveryCardinal) {
  const RobotConfig robot = test::endoLikeRobot();
  for (int k = 0; k < 4; ++k) {
    float pull[kMaxTendons];
    paperSegmentPulls(robot.segments[0], static_cast<float>(k) * 90 * kDeg, 90 * kDeg, pull);
    EXPECT_NEAR(pull[k], kS90, 1e-3) << "cardinal " << k;
    EXPECT_NEAR(pull[(k + 1) % 4], 0.5f * kS90, 1e-3);
    EXPECT_NEAR(pull[(k + 3) % 4], 0.5f * kS90, 1e-3);
    EXPECT_NEAR(pull[(k + 2) % 4], 0.0f, 1e-6);
  }
}

TEST(PaperMapping, BetweenBoundariesUsesSmoothedSquareWave) {
  // theta1 = 30 deg lies in quadrant 0; phi = 30 deg.
  // tendon 0: S atan(4 cos 30)/atan 4 = 17.207791 * atan(3.464102)/1.325818 = 16.739817
  // tendon 1: S atan(4 sin 30)/atan 4 = 17.207791 * atan(2)/1.325818 = 14.369686
  const RobotConfig robot = test::endoLikeRobot();
  float pull[kMaxTendons];
  paperSegmentPulls(robot.segments[0], 30 * kDeg, 90 * kDeg, pull);
  EXPECT_NEAR(pull[0], 16.739817f, 1e-3);
  EXPECT_NEAR(pull[1], 14.369686f, 1e-3);
  EXPECT_FLOAT_EQ(pull[2], 0.0f);
  EXPECT_FLOAT_EQ(pull[3], 0.0f);
}

TEST(PaperMapping, QuadrantReductionPicksTheBoundingTendons) {
  // theta1 = 210 deg: quadrant 2 (tendons 2 and 3), phi = 30 deg, same numbers as above.
  const RobotConfig robot = test::endoLikeRobot();
  float pull[kMaxTendons];
  paperSegmentPulls(robot.segments[0], 210 * kDeg, 90 * kDeg, pull);
  EXPECT_NEAR(pull[2], 16.739817f, 1e-3);
  EXPECT_NEAR(pull[3], 14.369686f, 1e-3);
  EXPECT_FLOAT_EQ(pull[0], 0.0f);
  EXPECT_FLOAT_EQ(pull[1], 0.0f);
  // theta1 = 315 deg: between tendon 3 (270) and tendon 0 (360 = 0): equal pulls at phi = 45.
  paperSegmentPulls(robot.segments[0], 315 * kDeg, 90 * kDeg, pull);
  EXPECT_NEAR(pull[3], pull[0], 1e-4);
  EXPECT_GT(pull[3], 0.0f);
}

TEST(PaperMapping, NegativeBendFlipsDirection) {
  const RobotConfig robot = test::endoLikeRobot();
  float a[kMaxTendons], b[kMaxTendons];
  paperSegmentPulls(robot.segments[0], 0.0f, -90 * kDeg, a);
  paperSegmentPulls(robot.segments[0], 180 * kDeg, 90 * kDeg, b);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(a[k], b[k], 1e-4);
}

TEST(PaperMapping, StraightPullsNothing) {
  const RobotConfig robot = test::endoLikeRobot();
  TendonPulls pulls{};
  ASSERT_EQ(paperTendonPulls(robot, straightPose(), pulls), MappingStatus::kOk);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 4; ++k) EXPECT_FLOAT_EQ(pulls.pull_mm[i][k], 0.0f);
}

TEST(PaperMapping, ProgressiveCompensationIsCumulativeAsPrinted) {
  // All three segments bend 90 deg towards +X: S_i = 17.207791 each.
  // psi_1 = S = 17.207791; psi_2 = S + psi_1 = 34.415582; psi_3 = S + psi_1 + psi_2 = 68.831164.
  const RobotConfig robot = test::endoLikeRobot();
  Pose pose = straightPose();
  for (int i = 0; i < 3; ++i) pose.theta2_rad[i] = 90 * kDeg;
  TendonPulls pulls{};
  ASSERT_EQ(paperTendonPulls(robot, pose, pulls), MappingStatus::kOk);
  EXPECT_NEAR(pulls.pull_mm[0][0], 17.207791f, 1e-3);
  EXPECT_NEAR(pulls.pull_mm[1][0], 34.415582f, 1e-3);
  EXPECT_NEAR(pulls.pull_mm[2][0], 68.831164f, 2e-3);
  EXPECT_NEAR(pulls.pull_mm[2][1], 0.5f * 68.831164f, 2e-3);
}

TEST(PaperMapping, DistalSegmentKeepsTensionWhenProximalMoves) {
  // Only segment 1 bends: segments 2 and 3 get psi_j = psi_1 on the same tendon position.
  const RobotConfig robot = test::endoLikeRobot();
  Pose pose = straightPose();
  pose.theta2_rad[0] = 90 * kDeg;
  TendonPulls pulls{};
  paperTendonPulls(robot, pose, pulls);
  EXPECT_NEAR(pulls.pull_mm[1][0], kS90, 1e-3);
  EXPECT_NEAR(pulls.pull_mm[2][0], 2 * kS90, 1e-3);
}

TEST(PaperMapping, RejectsUnequalTendonLayouts) {
  RobotConfig robot = test::endoLikeRobot();
  robot.segments[2].tendon_count = 3;
  TendonPulls pulls{};
  EXPECT_EQ(paperTendonPulls(robot, straightPose(), pulls), MappingStatus::kUnequalTendonCounts);
  robot.segments[2].tendon_count = 2;
  EXPECT_EQ(ccTendonPulls(robot, straightPose(), pulls), MappingStatus::kBadTendonCount);
  robot.segment_count = 0;
  EXPECT_EQ(ccTendonPulls(robot, straightPose(), pulls), MappingStatus::kBadSegmentCount);
}

TEST(PulleyRule, EquationOneHandComputed) {
  // R_i psi_max = sum_{j<=i} S_j,max with psi_max = pi: R = 17.207791 * i / pi.
  const RobotConfig robot = test::endoLikeRobot();
  EXPECT_NEAR(segmentMaxPull_mm(robot.segments[0]), kS90, kUm);
  // S is a whole number of micrometres (17208 um): the radii follow it within 1 um.
  EXPECT_NEAR(pulleyRadius_mm(robot, 0, 3.14159265f), 5.477410f, kUm);
  EXPECT_NEAR(pulleyRadius_mm(robot, 1, 3.14159265f), 10.954820f, kUm);
  EXPECT_NEAR(pulleyRadius_mm(robot, 2, 3.14159265f), 16.432230f, kUm);
}

TEST(CcMapping, HandComputedCouplingThroughProximalSegments) {
  // Every segment bends pi/2 towards +X. Tendon 0 of segment 3 runs through all three:
  // 3 * r * theta2 * cos(0) = 3 * 5.5 * pi/2 = 25.918139 mm; the opposite one lengthens as much;
  // the side tendons (cos 90 deg = 0) are unchanged.
  const RobotConfig robot = test::endoLikeRobot();
  Pose pose = straightPose();
  for (int i = 0; i < 3; ++i) pose.theta2_rad[i] = 90 * kDeg;
  TendonPulls pulls{};
  ASSERT_EQ(ccTendonPulls(robot, pose, pulls), MappingStatus::kOk);
  EXPECT_NEAR(pulls.pull_mm[2][0], 25.918139f, 1e-3);
  EXPECT_NEAR(pulls.pull_mm[2][2], -25.918139f, 1e-3);
  EXPECT_NEAR(pulls.pull_mm[2][1], 0.0f, 1e-4);
  EXPECT_NEAR(pulls.pull_mm[0][0], 25.918139f / 3, 1e-3);
}

TEST(CcMapping, BendVectorFormEqualsTheSumOverProximalSegments) {
  // ccTendonPulls sums the bend vector instead of one cosine per tendon and proximal segment;
  // check it against the definition, with a twisted layout (each segment's tendons rotated)
  // so that the per-angle cosine cache is exercised too.
  RobotConfig robot = test::endoLikeRobot();
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 4; ++k)
      robot.segments[i].tendons[k].angle_rad += 0.3f * static_cast<float>(i == 2);
  }
  uint32_t seed = 12345;
  auto uniform = [&seed](float lo, float hi) {
    seed = seed * 1664525u + 1013904223u;
    return lo + (hi - lo) * static_cast<float>(seed >> 8) / 16777216.0f;
  };
  double worst = 0.0;
  for (int n = 0; n < 2000; ++n) {
    Pose pose = straightPose();
    for (int i = 0; i < 3; ++i) {
      pose.theta1_rad[i] = uniform(-6.2f, 6.2f);
      pose.theta2_rad[i] = uniform(0.0f, 1.5f);
    }
    TendonPulls pulls{};
    ASSERT_EQ(ccTendonPulls(robot, pose, pulls), MappingStatus::kOk);
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 4; ++k) {
        const TendonConfig& t = robot.segments[i].tendons[k];
        double expected = 0.0;
        for (int j = 0; j <= i; ++j) {
          expected += t.offset_mm * pose.theta2_rad[j] * std::cos(pose.theta1_rad[j] - t.angle_rad);
        }
        worst = std::max(worst, std::fabs(pulls.pull_mm[i][k] - expected));
        EXPECT_NEAR(pulls.pull_mm[i][k], expected, 2 * kUm)
            << "pose " << n << " tendon " << i << "," << k;
      }
    }
  }
  RecordProperty("largest_difference_um", std::to_string(worst * 1000.0));
}

// The paper's formulas in double precision, as printed (mapping.h gives our reading): the
// oracle for the integer mapping.
void referencePaperSegment(const SegmentConfig& segment, double theta1, double theta2,
                           double pull[kMaxTendons]) {
  const int n = segment.tendon_count;
  for (int k = 0; k < kMaxTendons; ++k) pull[k] = 0.0;
  if (theta2 < 0) {
    theta2 = -theta2;
    theta1 += M_PI;
  }
  theta1 = std::fmod(theta1, 2 * M_PI);
  if (theta1 < 0) theta1 += 2 * M_PI;
  if (theta2 == 0) return;
  const double gaps = segment.disc_count;
  const double factor = gaps * 2.0 * std::sin(theta2 / (2.0 * gaps));
  for (int k = 0; k < n; ++k) {
    const int next = (k + 1) % n;
    double width = segment.tendons[next].angle_rad - segment.tendons[k].angle_rad;
    if (width <= 0) width += 2 * M_PI;
    double from = theta1 - segment.tendons[k].angle_rad;
    if (from < 0) from += 2 * M_PI;
    if (from >= width) continue;
    const double phi = from / width * M_PI / 2;
    pull[k] =
        2 * segment.tendons[k].offset_mm * factor * std::atan(4 * std::cos(phi)) / std::atan(4.0);
    pull[next] = 2 * segment.tendons[next].offset_mm * factor * std::atan(4 * std::sin(phi)) /
                 std::atan(4.0);
    return;
  }
}

TEST(PaperMapping, IntegerFormIsThePapersFormulasWithinFourMicrometres) {
  // Between the boundaries (theta1 more than 3e-4 rad from a tendon: the model jumps there,
  // and the boundary test is 1 binary-angle unit, 9.6e-5 rad, instead of 1e-4 rad). Most of
  // the difference is theta1's rounding to a binary angle (up to 4.8e-5 rad), times the
  // wave's steepest slope (3 per radian of phi) and S (17.2 mm at 90 deg): up to 2.5 um; the
  // wave's table adds up to 1 um. A servo tick on ENDO's smallest pulley is 46 um.
  const RobotConfig robot = test::endoLikeRobot();
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> direction(-6.28f, 6.28f);
  std::uniform_real_distribution<float> bend(0.0f, 1.5707963f);
  double worst = 0.0;
  int compared = 0;
  for (int n = 0; n < 20000; ++n) {
    const float theta1 = direction(rng);
    const float theta2 = bend(rng);
    const double wrapped =
        std::fmod(std::fmod(static_cast<double>(theta1), M_PI / 2) + M_PI / 2, M_PI / 2);
    if (wrapped < 3e-4 || wrapped > M_PI / 2 - 3e-4) continue;
    float pull[kMaxTendons];
    double expected[kMaxTendons];
    paperSegmentPulls(robot.segments[0], theta1, theta2, pull);
    referencePaperSegment(robot.segments[0], theta1, theta2, expected);
    for (int k = 0; k < 4; ++k) {
      worst = std::max(worst, std::fabs(pull[k] - expected[k]));
      ASSERT_NEAR(pull[k], expected[k], 4 * kUm) << theta1 << " " << theta2 << " tendon " << k;
    }
    ++compared;
  }
  EXPECT_GT(compared, 19000);
  RecordProperty("largest_difference_um", std::to_string(worst * 1000.0));
}

TEST(PaperMapping, IntegerFormHoldsForOtherLayouts) {
  // Variants users build: 3 tendons at 120 deg, 5 uneven ones, one long gap or eight short
  // ones, larger offsets and bends. The bound, per tendon of offset r:
  // - 1 um: the pulls are whole micrometres;
  // - 2 r (2 gaps 8e-6 + 5e-5): theta2's rounding to a binary angle (4.8e-5 rad), and the sine
  //   table's absolute rounding (7.6e-6), which the boundary factor multiplies by 2 gaps;
  // - 3e-4 S (S the tendon's full boundary pull): theta1's and the tendon angles' roundings
  //   times the wave's slope, and the wave table.
  struct Layout {
    uint8_t discs;
    std::vector<float> angles_deg;
    std::vector<float> offsets_mm;
    float max_bend_deg;
  };
  const std::vector<Layout> layouts = {
      {5, {0, 120, 240}, {6, 6, 6}, 90},
      {1, {10, 80, 150, 220, 290}, {4, 5, 6, 7, 8}, 180},
      {8, {45, 135, 225, 315}, {12, 12, 12, 12}, 120},
  };
  std::mt19937 rng(5);
  for (const Layout& layout : layouts) {
    SegmentConfig segment = test::endoLikeRobot().segments[0];
    segment.disc_count = layout.discs;
    segment.tendon_count = static_cast<uint8_t>(layout.angles_deg.size());
    segment.max_bend_rad = layout.max_bend_deg * kDeg;
    for (size_t k = 0; k < layout.angles_deg.size(); ++k) {
      segment.tendons[k].angle_rad = layout.angles_deg[k] * kDeg;
      segment.tendons[k].offset_mm = layout.offsets_mm[k];
    }
    std::uniform_real_distribution<float> direction(-6.28f, 6.28f);
    std::uniform_real_distribution<float> bend(0.0f, segment.max_bend_rad);
    double worst_fraction = 0.0;
    int compared = 0;
    for (int n = 0; n < 5000; ++n) {
      const float theta1 = direction(rng);
      const float theta2 = bend(rng);
      bool near_boundary = false;
      for (float a : layout.angles_deg) {
        const double d = std::remainder(static_cast<double>(theta1) - a * kDeg, 2 * M_PI);
        near_boundary = near_boundary || std::fabs(d) < 3e-4;
      }
      if (near_boundary) continue;
      float pull[kMaxTendons];
      double expected[kMaxTendons];
      paperSegmentPulls(segment, theta1, theta2, pull);
      referencePaperSegment(segment, theta1, theta2, expected);
      for (int k = 0; k < segment.tendon_count; ++k) {
        const double s = 2.0 * segment.tendons[k].offset_mm * layout.discs * 2.0 *
                         std::sin(theta2 / (2.0 * layout.discs));
        const double r = segment.tendons[k].offset_mm;
        const double floor_mm = kUm + 2 * r * (2 * layout.discs * 8e-6 + 5e-5);
        const double difference = std::fabs(pull[k] - expected[k]);
        if (s > 1.0) worst_fraction = std::max(worst_fraction, (difference - floor_mm) / s);
        ASSERT_NEAR(pull[k], expected[k], floor_mm + 3e-4 * s)
            << int(segment.tendon_count) << " tendons, theta1 " << theta1 << " theta2 " << theta2
            << " tendon " << k;
      }
      ++compared;
    }
    EXPECT_GT(compared, 4900);
    RecordProperty("largest_fraction_" + std::to_string(segment.tendon_count),
                   std::to_string(worst_fraction));
  }
}

TEST(CcMapping, ContinuousInTheta1) {
  // |d pull / d theta1| <= sum_j r theta2_j: a 0.001 rad step can change no pull by more than
  // 0.001 * 3 * 5.5 * theta2. Sweep the full circle, across every boundary.
  const RobotConfig robot = test::endoLikeRobot();
  Pose pose = straightPose();
  for (int i = 0; i < 3; ++i) pose.theta2_rad[i] = 80 * kDeg;
  TendonPulls previous{}, current{};
  const float step = 0.001f;
  const float bound = step * 3 * 5.5f * 80 * kDeg * 1.01f + 2 * kUm;
  for (int n = 0; n <= 6284; ++n) {
    for (int i = 0; i < 3; ++i)
      pose.theta1_rad[i] = static_cast<float>(n) * step * static_cast<float>(i + 1);
    ccTendonPulls(robot, pose, current);
    if (n > 0) {
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 4; ++k) {
          ASSERT_LE(std::fabs(current.pull_mm[i][k] - previous.pull_mm[i][k]),
                    bound * static_cast<float>(i + 1) * 3)
              << "theta1 step " << n;
        }
    }
    previous = current;
  }
}

TEST(CcMapping, PaperIsDiscontinuousAtTheBoundaryWhereCcIsNot) {
  // The paper's model jumps at a cardinal (neighbours 0.5 S on it, 0 just off it); documented.
  const RobotConfig robot = test::endoLikeRobot();
  float on[kMaxTendons], off[kMaxTendons];
  paperSegmentPulls(robot.segments[0], 0.0f, 90 * kDeg, on);
  paperSegmentPulls(robot.segments[0], 0.01f, 90 * kDeg, off);
  EXPECT_GT(std::fabs(on[3] - off[3]), 0.4f * kS90);
}

TEST(Mapping, Dispatch) {
  const RobotConfig robot = test::endoLikeRobot();
  Pose pose = straightPose();
  pose.theta2_rad[0] = 45 * kDeg;
  TendonPulls a{}, b{};
  tendonPulls(Mapping::kPaper, robot, pose, a);
  paperTendonPulls(robot, pose, b);
  EXPECT_FLOAT_EQ(a.pull_mm[0][0], b.pull_mm[0][0]);
  tendonPulls(Mapping::kConstantCurvature, robot, pose, a);
  ccTendonPulls(robot, pose, b);
  EXPECT_FLOAT_EQ(a.pull_mm[0][0], b.pull_mm[0][0]);
  EXPECT_STREQ(mappingName(Mapping::kPaper), "paper");
  EXPECT_STREQ(mappingName(Mapping::kConstantCurvature), "cc");
}

TEST(Mapping, WrapAngle) {
  EXPECT_NEAR(wrapAngle_rad(-0.5f), 6.2831853f - 0.5f, 1e-5);
  EXPECT_NEAR(wrapAngle_rad(7.0f), 7.0f - 6.2831853f, 1e-5);
  EXPECT_GE(wrapAngle_rad(-1e-9f), 0.0f);
  EXPECT_LT(wrapAngle_rad(-1e-9f), 6.2831853f);
}

}  // namespace
}  // namespace endo
