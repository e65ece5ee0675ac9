// Configurations: the paper's demonstration poses (Fig. "Configurations"), one after another.
//
// a) the layered design: segment 1 bends, then segment 2 joins while 1 keeps its bend, then 3;
// b) 3-segment configurations reaching around the workspace.
// Each pose is given as theta1 (bending direction) and theta2 (bending angle) per segment, in
// degrees, base segment first. The sketch never blocks: loop() runs the motion and a small
// timer decides when to go to the next pose (each is held for 2 s after arriving).
#include <EndoContinuum.h>

endo::EndoRobot robot;

// theta1, theta2 for segments 0, 1, 2.
const float kPoses[][6] PROGMEM = {
    {0, 0, 0, 0, 0, 0},         // straight
    {0, 60, 0, 0, 0, 0},        // a) segment 0 towards +X
    {0, 60, 90, 60, 0, 0},      // a) segment 1 joins, towards +Y
    {0, 60, 90, 60, 180, 60},   // a) segment 2 joins, towards -X
    {45, 40, 225, 60, 45, 80},  // b) an S-curve reaching back over the base
    {90, 80, 90, 40, 90, 20},   // b) a wide arc towards +Y
    {270, 30, 0, 70, 135, 50},  // b) a point inside the workspace, not on its surface
    {0, 0, 0, 0, 0, 0},         // back to straight
};
const uint8_t kPoseCount = sizeof kPoses / sizeof kPoses[0];
const uint32_t kHold_ms = 2000;

uint8_t next_pose = 0;
uint32_t arrived_ms = 0;
bool waiting = false;

void setup() {
  Serial.begin(115200);
  if (!robot.begin()) Serial.println(F("PCA9685 not found: check wiring and address"));
  robot.controller().setMaxSpeed(60.0f);
}

void loop() {
  const endo::Event event = robot.update();
  if (event == endo::Event::kArrived) {
    arrived_ms = millis();
    waiting = true;
  }
  const bool idle = robot.controller().state() != endo::MotionState::kMoving;
  if (idle && (!waiting || millis() - arrived_ms >= kHold_ms) && next_pose < kPoseCount) {
    float pose[6];
    memcpy_P(pose, kPoses[next_pose], sizeof pose);
    if (robot.setPose_deg(pose) == endo::Status::kOk) {
      Serial.print(F("pose "));
      Serial.println(next_pose);
    }
    ++next_pose;
    waiting = false;
  }
}
