#include "mapping.h"

#include <math.h>

#include "angles.h"
#include "progmem.h"

namespace endo {

namespace {
// pi / 2 * 65536: binary-angle units (65536 per turn) to radians * 2^14, as a Q16 factor.
const int32_t kRadQ14PerBinaryQ16 = 102944;

// The tendon after k going counter-clockwise, and the one before (no division: a modulo by a
// variable costs about 100 cycles on the AVR).
uint8_t nextTendon(uint8_t k, uint8_t n) { return static_cast<uint8_t>(k + 1 == n ? 0 : k + 1); }
uint8_t previousTendon(uint8_t k, uint8_t n) {
  return static_cast<uint8_t>(k == 0 ? n - 1 : k - 1);
}

// Width of the sector from tendon k to tendon k+1 going counter-clockwise (the last wraps to
// the first), in binary-angle units: 1..65536.
uint32_t sectorWidth(const SegmentGeometry& segment, uint8_t k) {
  const uint8_t next = nextTendon(k, segment.tendon_count);
  const uint16_t width =
      static_cast<uint16_t>(segment.tendons[next].angle - segment.tendons[k].angle);
  return width == 0 ? 65536UL : width;
}

// The full boundary pull S = 2 r * factor (eq. 4 summed over the gaps), in micrometres.
int32_t boundaryPull_um(const TendonGeometry& tendon, int32_t factor_q16) {
  return mulShift16(2 * static_cast<int32_t>(tendon.offset_um), factor_q16);
}
}  // namespace

const char* mappingName(Mapping mapping) { return mapping == Mapping::kPaper ? "paper" : "cc"; }

float wrapAngle_rad(float angle_rad) {
  // One turn either side needs no fmodf (about a thousand cycles on the AVR).
  float a = angle_rad;
  if (a < 0.0f) a += kTwoPiF;
  if (a >= kTwoPiF) a -= kTwoPiF;
  if (a < 0.0f || a >= kTwoPiF) {
    a = fmodf(angle_rad, kTwoPiF);
    if (a < 0.0f) a += kTwoPiF;
  }
  if (a >= kTwoPiF) a = 0.0f;  // rounding can land exactly on 2 pi
  return a;
}

Pose straightPose() {
  Pose pose;
  for (uint8_t i = 0; i < kMaxSegments; ++i) {
    pose.theta1_rad[i] = 0.0f;
    pose.theta2_rad[i] = 0.0f;
  }
  return pose;
}

MappingStatus checkCounts(const RobotConfig& robot) {
  if (robot.segment_count < 1 || robot.segment_count > kMaxSegments) {
    return MappingStatus::kBadSegmentCount;
  }
  for (uint8_t i = 0; i < robot.segment_count; ++i) {
    const uint8_t n = robot.segments[i].tendon_count;
    if (n < kMinTendons || n > kMaxTendons) return MappingStatus::kBadTendonCount;
  }
  return MappingStatus::kOk;
}

MappingStatus robotGeometry(const RobotConfig& robot, RobotGeometry& out) {
  const MappingStatus counts = checkCounts(robot);
  if (counts != MappingStatus::kOk) return counts;
  out.segment_count = robot.segment_count;
  for (uint8_t i = 0; i < robot.segment_count; ++i) {
    const SegmentConfig& segment = robot.segments[i];
    SegmentGeometry& g = out.segments[i];
    if (segment.disc_count < 1 || !(segment.max_bend_rad <= kMaxBend_rad)) {
      return MappingStatus::kBadGeometry;
    }
    g.gap_count = gapCount(segment);
    const uint32_t half_gaps = 2UL * g.gap_count;
    g.half_gap_reciprocal_q24 = static_cast<int32_t>((0x1000000UL + half_gaps / 2) / half_gaps);
    g.tendon_count = segment.tendon_count;
    g.max_bend = static_cast<BinaryAngle>(binaryFromRadians(segment.max_bend_rad));
    for (uint8_t k = 0; k < segment.tendon_count; ++k) {
      const TendonConfig& tendon = segment.tendons[k];
      if (!(tendon.offset_mm > 0.0f && tendon.offset_mm <= kMaxTendonOffset_mm)) {
        return MappingStatus::kBadGeometry;
      }
      g.tendons[k].angle =
          static_cast<BinaryAngle>(binaryFromRadians(wrapAngle_rad(tendon.angle_rad)));
      g.tendons[k].offset_um = static_cast<uint16_t>(roundToInt(tendon.offset_mm * 1000.0f));
    }
  }
  return MappingStatus::kOk;
}

FixedPose fixedPose(const Pose& pose) {
  FixedPose out;
  for (uint8_t i = 0; i < kMaxSegments; ++i) {
    out.theta1[i] = static_cast<BinaryAngle>(binaryFromRadians(pose.theta1_rad[i]));
    int32_t theta2 = binaryFromRadians(pose.theta2_rad[i]);
    if (theta2 > kHalfTurn) theta2 = kHalfTurn;
    if (theta2 < -static_cast<int32_t>(kHalfTurn)) theta2 = -static_cast<int32_t>(kHalfTurn);
    out.theta2[i] = theta2;
  }
  return out;
}

int32_t paperBoundaryFactorQ16(const SegmentGeometry& segment, int32_t theta2) {
  if (theta2 < 0) theta2 = -theta2;
  if (theta2 > kHalfTurn) theta2 = kHalfTurn;
  // Each gap bends by theta2 / gaps; its chord term is 2 sin(theta2 / (2 gaps)). The angle in
  // BinaryAngle32 units is theta2 * 2^16 / (2 gaps) = (theta2 * 2^8) * (2^24 / (2 gaps)) / 2^16:
  // a product with the segment's rounded reciprocal (relative error below 3e-7) instead of a
  // division (620 cycles on the AVR).
  const BinaryAngle32 half_gap_angle =
      static_cast<BinaryAngle32>(mulShift16(theta2 << 8, segment.half_gap_reciprocal_q24));
  return 2 * static_cast<int32_t>(segment.gap_count) * sinQ16(half_gap_angle);
}

// Out of line: inlined into the controller's pose path it took 352 bytes more flash on the AVR
// (measured; the cycles are the same).
ENDO_NOINLINE void paperSegmentPulls(const SegmentGeometry& segment, BinaryAngle theta1,
                                     int32_t theta2, int32_t pull_um[kMaxTendons]) {
  const uint8_t n = segment.tendon_count;
  for (uint8_t k = 0; k < n; ++k) pull_um[k] = 0;
  if (theta2 < 0) {
    theta2 = -theta2;
    theta1 = static_cast<BinaryAngle>(theta1 + kHalfTurn);
  }
  if (theta2 == 0) return;

  // Find the sector [beta_k, beta_k+1) that holds theta1 (differences wrap by themselves).
  uint8_t sector = 0;
  uint32_t from_start = 0;
  for (uint8_t k = 0; k < n; ++k) {
    const uint16_t from_k = static_cast<uint16_t>(theta1 - segment.tendons[k].angle);
    if (from_k < sectorWidth(segment, k)) {
      sector = k;
      from_start = from_k;
      break;
    }
  }
  const uint8_t next = nextTendon(sector, n);
  const uint32_t width = sectorWidth(segment, sector);
  const int32_t factor_q16 = paperBoundaryFactorQ16(segment, theta2);

  // Boundary actuation: theta1 within one unit (9.6e-5 rad) of a tendon's direction.
  const bool on_start = from_start <= 1;
  const bool on_end = width - from_start <= 1;
  if (on_start || on_end) {
    const uint8_t k = on_start ? sector : next;
    const int32_t s = boundaryPull_um(segment.tendons[k], factor_q16);
    pull_um[k] = s;  // L1 = L - 2 D sin(theta2/2)
    // Neighbours: L2,4 = 0.5 L + 0.5 L1, i.e. half the pull (paper eq. 5), rounded.
    const int32_t half = (s + 1) / 2;
    pull_um[nextTendon(k, n)] = half;
    pull_um[previousTendon(k, n)] = half;
    return;
  }

  // Between boundaries: the two tendons bounding the sector, smoothed square wave, with
  // phi = offset in the sector scaled to a quarter turn, in 1/65536 of it: exact for quarter
  // sectors (no division), and a quarter of a binary-angle unit for the others.
  const uint32_t phi =
      width == kQuarterTurn ? from_start << 2 : ((from_start << 16) + width / 2) / width;
  // S * wave_q15 / 2^15 = 2 S * wave_q15 / 2^16.
  pull_um[sector] =
      mulShift16(2 * boundaryPull_um(segment.tendons[sector], factor_q16), smoothedWaveQ15(phi));
  pull_um[next] = mulShift16(2 * boundaryPull_um(segment.tendons[next], factor_q16),
                             smoothedWaveQ15(kWaveQuarter - phi));
}

MappingStatus paperTendonPulls(const RobotGeometry& robot, const FixedPose& pose,
                               TendonPullsUm& out) {
  const uint8_t n = robot.segments[0].tendon_count;
  for (uint8_t i = 1; i < robot.segment_count; ++i) {
    if (robot.segments[i].tendon_count != n) return MappingStatus::kUnequalTendonCounts;
  }
  for (uint8_t i = 0; i < robot.segment_count; ++i) {
    int32_t s_um[kMaxTendons];
    paperSegmentPulls(robot.segments[i], pose.theta1[i], pose.theta2[i], s_um);
    for (uint8_t k = 0; k < n; ++k) {
      // psi_i = S_i + sum_{j<i} psi_j (paper eq. 8), per tendon position.
      int32_t psi = s_um[k];
      for (uint8_t j = 0; j < i; ++j) psi += out.pull_um[j][k];
      out.pull_um[i][k] = psi;
    }
  }
  return MappingStatus::kOk;
}

MappingStatus ccTendonPulls(const RobotGeometry& robot, const FixedPose& pose, TendonPullsUm& out) {
  // theta2 in radians * 2^14 (|theta2| <= pi fits in 16 bits, times a Q15 cosine in 32).
  int32_t theta2_q14[kMaxSegments];
  for (uint8_t j = 0; j < robot.segment_count; ++j) {
    theta2_q14[j] = mulShift16(pose.theta2[j], kRadQ14PerBinaryQ16);
  }
  // bend[k]: sum_{j<=i} theta2_j cos(theta1_j - beta_k) in radians * 2^16. Segments usually
  // share their layout: then tendon k of segment i adds one term to segment i-1's sum.
  int32_t bend[kMaxTendons];
  for (uint8_t i = 0; i < robot.segment_count; ++i) {
    const SegmentGeometry& segment = robot.segments[i];
    const SegmentGeometry* previous = i > 0 ? &robot.segments[i - 1] : 0;
    for (uint8_t k = 0; k < segment.tendon_count; ++k) {
      const BinaryAngle beta = segment.tendons[k].angle;
      const bool shared =
          previous != 0 && k < previous->tendon_count && previous->tendons[k].angle == beta;
      uint8_t j = shared ? i : 0;
      if (!shared) bend[k] = 0;
      for (; j <= i; ++j) {
        // cos in Q15 (from Q16) keeps theta2 * cos within 31 bits.
        const int32_t c = (cosQ16(widen(static_cast<BinaryAngle>(pose.theta1[j] - beta))) + 1) >> 1;
        bend[k] += (theta2_q14[j] * c + 4096) >> 13;
      }
      out.pull_um[i][k] = mulShift16(bend[k], segment.tendons[k].offset_um);
    }
  }
  return MappingStatus::kOk;
}

MappingStatus tendonPulls(Mapping mapping, const RobotGeometry& robot, const FixedPose& pose,
                          TendonPullsUm& out) {
  return mapping == Mapping::kPaper ? paperTendonPulls(robot, pose, out)
                                    : ccTendonPulls(robot, pose, out);
}

// --- Float edges ------------------------------------------------------------------------------

namespace {
const float kMmPerUm = 0.001f;

MappingStatus toMillimetres(MappingStatus status, uint8_t segment_count, const TendonPullsUm& pulls,
                            TendonPulls& out) {
  if (status != MappingStatus::kOk) return status;
  for (uint8_t i = 0; i < segment_count; ++i) {
    for (uint8_t k = 0; k < kMaxTendons; ++k) {
      out.pull_mm[i][k] = static_cast<float>(pulls.pull_um[i][k]) * kMmPerUm;
    }
  }
  return MappingStatus::kOk;
}

// One segment as a one-segment robot geometry (pulls of a segment on its own).
bool segmentGeometry(const SegmentConfig& segment, SegmentGeometry& out) {
  RobotConfig robot = RobotConfig();
  robot.segment_count = 1;
  robot.segments[0] = segment;
  RobotGeometry geometry;
  if (robotGeometry(robot, geometry) != MappingStatus::kOk) return false;
  out = geometry.segments[0];
  return true;
}
}  // namespace

void paperSegmentPulls(const SegmentConfig& segment, float theta1_rad, float theta2_rad,
                       float pull_mm[kMaxTendons]) {
  for (uint8_t k = 0; k < kMaxTendons; ++k) pull_mm[k] = 0.0f;
  SegmentGeometry g;
  if (!segmentGeometry(segment, g)) return;
  Pose pose = straightPose();
  pose.theta1_rad[0] = theta1_rad;
  pose.theta2_rad[0] = theta2_rad;
  const FixedPose fixed = fixedPose(pose);
  int32_t pull_um[kMaxTendons];
  paperSegmentPulls(g, fixed.theta1[0], fixed.theta2[0], pull_um);
  for (uint8_t k = 0; k < segment.tendon_count; ++k) {
    pull_mm[k] = static_cast<float>(pull_um[k]) * kMmPerUm;
  }
}

float paperBoundaryPull_mm(const SegmentConfig& segment, uint8_t tendon, float theta2_rad) {
  SegmentGeometry g;
  if (!segmentGeometry(segment, g) || tendon >= g.tendon_count) return 0.0f;
  const int32_t factor = paperBoundaryFactorQ16(g, binaryFromRadians(theta2_rad));
  return static_cast<float>(boundaryPull_um(g.tendons[tendon], factor)) * kMmPerUm;
}

MappingStatus paperTendonPulls(const RobotConfig& robot, const Pose& pose, TendonPulls& out) {
  return tendonPulls(Mapping::kPaper, robot, pose, out);
}

MappingStatus ccTendonPulls(const RobotConfig& robot, const Pose& pose, TendonPulls& out) {
  return tendonPulls(Mapping::kConstantCurvature, robot, pose, out);
}

MappingStatus tendonPulls(Mapping mapping, const RobotConfig& robot, const Pose& pose,
                          TendonPulls& out) {
  RobotGeometry geometry;
  const MappingStatus status = robotGeometry(robot, geometry);
  if (status != MappingStatus::kOk) return status;
  TendonPullsUm pulls = {};
  return toMillimetres(tendonPulls(mapping, geometry, fixedPose(pose), pulls), robot.segment_count,
                       pulls, out);
}

}  // namespace endo
