#include "base_plane.h"

#include <math.h>
#include <string.h>

namespace endo {

float lowestBackboneZ_mm(uint8_t segment_count, const float segment_length_mm[], const Pose& pose,
                         uint8_t samples) {
  float r[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};  // frame at the start of the segment
  float p[3] = {0, 0, 0};
  float lowest = 0.0f;
  if (samples < 1) samples = 1;
  for (uint8_t i = 0; i < segment_count; ++i) {
    const float theta1 = pose.theta1_rad[i], theta2 = pose.theta2_rad[i];
    const float c1 = cosf(theta1), s1 = sinf(theta1);
    for (uint8_t q = 1; q <= samples; ++q) {
      const float fraction = static_cast<float>(q) / static_cast<float>(samples);
      const float a = theta2 * fraction;
      const float l = segment_length_mm[i] * fraction;
      // The point on the arc in the segment's frame: radial l/a (1 - cos a) towards theta1,
      // axial l/a sin a (the straight limit below a microradian).
      const float radial = fabsf(a) > 1e-6f ? l / a * (1.0f - cosf(a)) : 0.0f;
      const float axial = fabsf(a) > 1e-6f ? l / a * sinf(a) : l;
      const float local[3] = {radial * c1, radial * s1, axial};
      const float z = p[2] + r[2][0] * local[0] + r[2][1] * local[1] + r[2][2] * local[2];
      if (z < lowest) lowest = z;
      if (q == samples) {
        for (uint8_t row = 0; row < 3; ++row) {
          p[row] += r[row][0] * local[0] + r[row][1] * local[1] + r[row][2] * local[2];
        }
      }
    }
    // Carry the frame to the segment's end: R = R Rz(t1) Ry(t2) Rz(-t1).
    const float c2 = cosf(theta2), s2 = sinf(theta2);
    const float m[3][3] = {{c1 * c1 * c2 + s1 * s1, c1 * s1 * (c2 - 1), c1 * s2},
                           {c1 * s1 * (c2 - 1), s1 * s1 * c2 + c1 * c1, s1 * s2},
                           {-c1 * s2, -s1 * s2, c2}};
    float n[3][3];
    for (uint8_t a = 0; a < 3; ++a) {
      for (uint8_t b = 0; b < 3; ++b) {
        n[a][b] = r[a][0] * m[0][b] + r[a][1] * m[1][b] + r[a][2] * m[2][b];
      }
    }
    memcpy(r, n, sizeof r);
  }
  return lowest;
}

float basePlaneTolerance_mm(uint8_t segment_count, const float segment_length_mm[]) {
  float spine_mm = 0.0f;
  for (uint8_t i = 0; i < segment_count; ++i) spine_mm += segment_length_mm[i];
  return 1e-5f * spine_mm;
}

bool crossesBasePlane(uint8_t segment_count, const float segment_length_mm[], const Pose& pose,
                      float* lowest_z_mm) {
  const float lowest =
      lowestBackboneZ_mm(segment_count, segment_length_mm, pose, kBasePlaneSamples);
  if (lowest_z_mm) *lowest_z_mm = lowest;
  return lowest < -basePlaneTolerance_mm(segment_count, segment_length_mm);
}

}  // namespace endo
