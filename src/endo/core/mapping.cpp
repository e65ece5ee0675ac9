#include "mapping.h"

#include <math.h>

namespace endo {

namespace {
const float kPi = 3.14159265358979f;
const float kTwoPi = 6.28318530717959f;
const float kHalfPi = 1.57079632679490f;
// atan(4): normalises the smoothed square wave so that it reaches 1 on the boundaries.
const float kAtan4 = 1.32581766366803f;

// Angle from tendon k to tendon k+1 going counter-clockwise (the last wraps to the first).
float sectorWidth_rad(const SegmentConfig& segment, uint8_t k) {
  const uint8_t next = static_cast<uint8_t>((k + 1) % segment.tendon_count);
  float width = segment.tendons[next].angle_rad - segment.tendons[k].angle_rad;
  if (width <= 0.0f) width += kTwoPi;
  return width;
}

// Makes theta2 non-negative by flipping the bending direction.
void normaliseBend(float& theta1_rad, float& theta2_rad) {
  if (theta2_rad < 0.0f) {
    theta2_rad = -theta2_rad;
    theta1_rad += kPi;
  }
  theta1_rad = wrapAngle_rad(theta1_rad);
}
}  // namespace

const char* mappingName(Mapping mapping) { return mapping == Mapping::kPaper ? "paper" : "cc"; }

float wrapAngle_rad(float angle_rad) {
  // One turn either side needs no fmodf (about a thousand cycles on the AVR).
  float a = angle_rad;
  if (a < 0.0f) a += kTwoPi;
  if (a >= kTwoPi) a -= kTwoPi;
  if (a < 0.0f || a >= kTwoPi) {
    a = fmodf(angle_rad, kTwoPi);
    if (a < 0.0f) a += kTwoPi;
  }
  if (a >= kTwoPi) a = 0.0f;  // rounding can land exactly on 2 pi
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

namespace {
// The tendon-independent part of the boundary pull: gaps * 2 sin(theta2_gap / 2), so that
// S_k = 2 offset_k * boundaryFactor (one sinf per segment, not per tendon).
float boundaryFactor(const SegmentConfig& segment, float theta2_rad) {
  if (theta2_rad < 0.0f) theta2_rad = -theta2_rad;
  const float gaps = static_cast<float>(gapCount(segment));
  return gaps * 2.0f * sinf(0.5f * theta2_rad / gaps);
}
}  // namespace

float paperBoundaryPull_mm(const SegmentConfig& segment, uint8_t tendon, float theta2_rad) {
  // D: pulled tendon to the opposite pivot edge, across the spine.
  const float d_mm = 2.0f * segment.tendons[tendon].offset_mm;
  // Per gap L - L1 = 2 D sin(theta2_gap / 2) (paper eq. 4), summed over the gaps.
  return d_mm * boundaryFactor(segment, theta2_rad);
}

void paperSegmentPulls(const SegmentConfig& segment, float theta1_rad, float theta2_rad,
                       float pull_mm[kMaxTendons]) {
  const uint8_t n = segment.tendon_count;
  for (uint8_t k = 0; k < n; ++k) pull_mm[k] = 0.0f;
  normaliseBend(theta1_rad, theta2_rad);
  if (theta2_rad == 0.0f) return;

  // Find the sector [beta_k, beta_k+1) that holds theta1.
  uint8_t sector = 0;
  float offset_in_sector = 0.0f;
  for (uint8_t k = 0; k < n; ++k) {
    // Both angles lie in [0, 2 pi): one correction wraps their difference.
    float from_k = theta1_rad - segment.tendons[k].angle_rad;
    if (from_k < 0.0f) from_k += kTwoPi;
    if (from_k < sectorWidth_rad(segment, k)) {
      sector = k;
      offset_in_sector = from_k;
      break;
    }
  }
  const uint8_t next = static_cast<uint8_t>((sector + 1) % n);
  const float width = sectorWidth_rad(segment, sector);
  const float factor = boundaryFactor(segment, theta2_rad);

  // Boundary actuation: theta1 on a tendon's direction (either end of the sector).
  const bool on_start = offset_in_sector <= kBoundaryTolerance_rad;
  const bool on_end = width - offset_in_sector <= kBoundaryTolerance_rad;
  if (on_start || on_end) {
    const uint8_t k = on_start ? sector : next;
    const float s = 2.0f * segment.tendons[k].offset_mm * factor;
    pull_mm[k] = s;  // L1 = L - 2 D sin(theta2/2)
    // Neighbours: L2,4 = 0.5 L + 0.5 L1, i.e. half the pull (paper eq. 5).
    pull_mm[(k + 1) % n] = 0.5f * s;
    pull_mm[(k + n - 1) % n] = 0.5f * s;
    return;
  }

  // Between boundaries: the two tendons bounding the sector, smoothed square wave.
  const float phi = offset_in_sector / width * kHalfPi;
  const float cos_phi = cosf(phi);
  const float sin_phi = sqrtf(1.0f - cos_phi * cos_phi);  // phi in (0, pi/2): sin >= 0
  const float scale = 2.0f * factor / kAtan4;
  pull_mm[sector] = segment.tendons[sector].offset_mm * scale * atanf(4.0f * cos_phi);
  pull_mm[next] = segment.tendons[next].offset_mm * scale * atanf(4.0f * sin_phi);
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

MappingStatus paperTendonPulls(const RobotConfig& robot, const Pose& pose, TendonPulls& out) {
  const MappingStatus counts = checkCounts(robot);
  if (counts != MappingStatus::kOk) return counts;
  const uint8_t n = robot.segments[0].tendon_count;
  for (uint8_t i = 1; i < robot.segment_count; ++i) {
    if (robot.segments[i].tendon_count != n) return MappingStatus::kUnequalTendonCounts;
  }
  for (uint8_t i = 0; i < robot.segment_count; ++i) {
    float s_mm[kMaxTendons];
    paperSegmentPulls(robot.segments[i], pose.theta1_rad[i], pose.theta2_rad[i], s_mm);
    for (uint8_t k = 0; k < n; ++k) {
      // psi_i = S_i + sum_{j<i} psi_j (paper eq. 8), per tendon position.
      float psi = s_mm[k];
      for (uint8_t j = 0; j < i; ++j) psi += out.pull_mm[j][k];
      out.pull_mm[i][k] = psi;
    }
  }
  return MappingStatus::kOk;
}

MappingStatus ccTendonPulls(const RobotConfig& robot, const Pose& pose, TendonPulls& out) {
  const MappingStatus counts = checkCounts(robot);
  if (counts != MappingStatus::kOk) return counts;
  // sum_{j<=i} r_k theta2_j cos(theta1_j - beta_k) = r_k (cos beta_k X_i + sin beta_k Y_i),
  // where (X_i, Y_i) = sum_{j<=i} theta2_j (cos theta1_j, sin theta1_j) is the bend vector
  // accumulated up to segment i: one cosf/sinf pair per segment and per distinct tendon
  // angle, instead of one cosf per tendon and proximal segment (24 for ENDO).
  float x = 0.0f;
  float y = 0.0f;
  float cos_beta[kMaxTendons];
  float sin_beta[kMaxTendons];
  for (uint8_t i = 0; i < robot.segment_count; ++i) {
    x += pose.theta2_rad[i] * cosf(pose.theta1_rad[i]);
    y += pose.theta2_rad[i] * sinf(pose.theta1_rad[i]);
    const SegmentConfig& segment = robot.segments[i];
    for (uint8_t k = 0; k < segment.tendon_count; ++k) {
      const TendonConfig& tendon = segment.tendons[k];
      // Segments usually share their layout: keep the previous segment's cos/sin at k.
      const SegmentConfig* previous = i > 0 ? &robot.segments[i - 1] : 0;
      if (previous == 0 || k >= previous->tendon_count ||
          previous->tendons[k].angle_rad != tendon.angle_rad) {
        cos_beta[k] = cosf(tendon.angle_rad);
        sin_beta[k] = sinf(tendon.angle_rad);
      }
      out.pull_mm[i][k] = tendon.offset_mm * (cos_beta[k] * x + sin_beta[k] * y);
    }
  }
  return MappingStatus::kOk;
}

MappingStatus tendonPulls(Mapping mapping, const RobotConfig& robot, const Pose& pose,
                          TendonPulls& out) {
  return mapping == Mapping::kPaper ? paperTendonPulls(robot, pose, out)
                                    : ccTendonPulls(robot, pose, out);
}

}  // namespace endo
