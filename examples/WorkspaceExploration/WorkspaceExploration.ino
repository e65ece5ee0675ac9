// WorkspaceExploration: the paper's exploration of the workspace (section "Evaluation"),
// 1728 motions, without blocking.
//
// Every segment takes 12 states: bending direction theta1 in {0, 90, 180, 270} deg (the four
// cardinal tendons) times bending angle theta2 in {1/3, 2/3, 1} x its largest bend; segments
// are nested loops, base segment outermost, so 12^3 = 1728 motions, the same sequence as
// `endo workspace` on the host. A motion whose spine would dip below the base plane (z < 0,
// checked on the constant-curvature backbone by the core's rule, endo::crossesBasePlane, the same
// 16 points per segment as the host) is skipped, as the
// paper restricted its robot from hitting the base. Each motion is held 500 ms after arriving
// (v1.0's delay(500), here a timer) and reported as "motion INDEX t1 t2 t1 t2 t1 t2" so a
// tracking system can be synchronised with it.
#include <EndoContinuum.h>

endo::EndoRobot robot;

const uint8_t kStates = 12;  // 4 directions x 3 bends
const uint16_t kMotions = 1728;
const uint32_t kHold_ms = 500;

uint16_t motion = 0;
uint16_t skipped = 0;
uint32_t arrived_ms = 0;
bool holding = false;

// theta1, theta2 (rad) of a segment in state k (0..11).
void segmentState(uint8_t segment, uint8_t k, endo::Pose& pose) {
  pose.theta1_rad[segment] = static_cast<float>(k / 3) * (endo::kPiF / 2);
  pose.theta2_rad[segment] =
      static_cast<float>(k % 3 + 1) / 3.0f * robot.controller().maxBend_rad(segment);
}

// Commands the next motion that stays above the base; false when the exploration is done.
bool commandNext() {
  float length_mm[3];
  for (uint8_t i = 0; i < 3; ++i) {
    length_mm[i] = static_cast<float>(robot.controller().segmentLength_um(i)) / 1000.0f;
  }
  while (motion < kMotions) {
    const uint16_t index = motion++;
    endo::Pose pose = endo::straightPose();
    segmentState(0, static_cast<uint8_t>(index / (kStates * kStates)), pose);
    segmentState(1, static_cast<uint8_t>(index / kStates % kStates), pose);
    segmentState(2, static_cast<uint8_t>(index % kStates), pose);
    if (endo::crossesBasePlane(3, length_mm, pose, nullptr)) {
      ++skipped;
      continue;
    }
    robot.controller().setPose(pose, millis());
    Serial.print(F("motion "));
    Serial.print(index);
    for (uint8_t i = 0; i < 3; ++i) {
      Serial.print(' ');
      Serial.print(pose.theta1_rad[i] * endo::kDegPerRadF, 0);
      Serial.print(' ');
      Serial.print(pose.theta2_rad[i] * endo::kDegPerRadF, 0);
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
