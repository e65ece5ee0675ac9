// WorkspaceExploration: the paper's exploration of the workspace (section "Evaluation"),
// 1728 motions, without blocking.
//
// Every segment takes 12 states: bending direction theta1 in {0, 90, 180, 270} deg (the four
// cardinal tendons) times bending angle theta2 in {1/3, 2/3, 1} x its largest bend; segments
// are nested loops, base segment outermost, so 12^3 = 1728 motions, the same sequence as
// `endo workspace` on the host. A motion whose spine would dip below the base plane (z < 0,
// checked on the constant-curvature backbone at 4 points per segment) is skipped, as the
// paper restricted its robot from hitting the base. Each motion is held 500 ms after arriving
// (v1.0's delay(500), here a timer) and reported as "motion INDEX t1 t2 t1 t2 t1 t2" so a
// tracking system can be synchronised with it.
#include <EndoContinuum.h>
#include <math.h>

endo::EndoRobot robot;

const uint8_t kStates = 12;  // 4 directions x 3 bends
const uint16_t kMotions = 1728;
const uint32_t kHold_ms = 500;

uint16_t motion = 0;
uint16_t skipped = 0;
uint32_t arrived_ms = 0;
bool holding = false;

// theta1, theta2 (rad) of a segment in state k (0..11).
void segmentState(uint8_t segment, uint8_t k, float& theta1, float& theta2) {
  theta1 = static_cast<float>(k / 3) * static_cast<float>(M_PI / 2);
  theta2 = static_cast<float>(k % 3 + 1) / 3.0f * robot.controller().maxBend_rad(segment);
}

// Lowest z of the constant-curvature backbone: each segment is an arc of length L bent by
// theta2 towards theta1, its frame carried on by the rotation Rz(t1) Ry(t2) Rz(-t1).
float lowestZ_mm(const float* theta1, const float* theta2) {
  float r[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  float p[3] = {0, 0, 0};
  float lowest = 0.0f;
  for (uint8_t i = 0; i < robot.controller().segmentCount(); ++i) {
    const float length = static_cast<float>(robot.controller().segmentLength_um(i)) / 1000.0f;
    const float c1 = cosf(theta1[i]), s1 = sinf(theta1[i]);
    for (uint8_t q = 1; q <= 4; ++q) {
      const float a = theta2[i] * static_cast<float>(q) / 4.0f;
      const float l = length * static_cast<float>(q) / 4.0f;
      // Point on the arc in the segment's frame.
      const float radial = a > 1e-6f ? l / a * (1.0f - cosf(a)) : 0.0f;
      const float local[3] = {radial * c1, radial * s1, a > 1e-6f ? l / a * sinf(a) : l};
      const float z = p[2] + r[2][0] * local[0] + r[2][1] * local[1] + r[2][2] * local[2];
      if (z < lowest) lowest = z;
      if (q == 4) {
        for (uint8_t row = 0; row < 3; ++row) {
          p[row] += r[row][0] * local[0] + r[row][1] * local[1] + r[row][2] * local[2];
        }
      }
    }
    // Carry the frame: R = R * Rz(t1) Ry(t2) Rz(-t1).
    const float c2 = cosf(theta2[i]), s2 = sinf(theta2[i]);
    const float m[3][3] = {{c1 * c1 * c2 + s1 * s1, c1 * s1 * (c2 - 1), c1 * s2},
                           {c1 * s1 * (c2 - 1), s1 * s1 * c2 + c1 * c1, s1 * s2},
                           {-c1 * s2, -s1 * s2, c2}};
    float n[3][3];
    for (uint8_t a = 0; a < 3; ++a) {
      for (uint8_t b = 0; b < 3; ++b)
        n[a][b] = r[a][0] * m[0][b] + r[a][1] * m[1][b] + r[a][2] * m[2][b];
    }
    memcpy(r, n, sizeof r);
  }
  return lowest;
}

// Commands the next motion that stays above the base; false when the exploration is done.
bool commandNext() {
  while (motion < kMotions) {
    const uint16_t index = motion++;
    float theta1[3], theta2[3];
    segmentState(0, static_cast<uint8_t>(index / (kStates * kStates)), theta1[0], theta2[0]);
    segmentState(1, static_cast<uint8_t>(index / kStates % kStates), theta1[1], theta2[1]);
    segmentState(2, static_cast<uint8_t>(index % kStates), theta1[2], theta2[2]);
    if (lowestZ_mm(theta1, theta2) < 0.0f) {
      ++skipped;
      continue;
    }
    endo::Pose pose = endo::straightPose();
    for (uint8_t i = 0; i < 3; ++i) {
      pose.theta1_rad[i] = theta1[i];
      pose.theta2_rad[i] = theta2[i];
    }
    robot.controller().setPose(pose, millis());
    Serial.print(F("motion "));
    Serial.print(index);
    for (uint8_t i = 0; i < 3; ++i) {
      Serial.print(' ');
      Serial.print(theta1[i] * 57.29578f, 0);
      Serial.print(' ');
      Serial.print(theta2[i] * 57.29578f, 0);
    }
    Serial.println();
    return true;
  }
  return false;
}

void setup() {
  Serial.begin(115200);
  if (!robot.begin()) Serial.println(F("PCA9685 not found: check wiring and address"));
  robot.controller().setMaxSpeed(120.0f);
  commandNext();
}

void loop() {
  if (robot.update() == endo::Event::kArrived) {
    arrived_ms = millis();
    holding = true;
  }
  if (holding && millis() - arrived_ms >= kHold_ms) {
    holding = false;
    if (!commandNext()) {
      Serial.print(F("done, skipped below the base: "));
      Serial.println(skipped);
      robot.setPose_deg((const float[6]){0, 0, 0, 0, 0, 0});
    }
  }
}
