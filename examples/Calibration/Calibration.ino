// Calibration: guided tendon zeroing, stored in EEPROM for SerialControl and your sketches.
//
// The paper names manual tendon zeroing as a main source of error. This walks through the 12
// tendon servos one by one. For each, jog it until its tendon is just taut (no slack, the
// spine not yet bending), then press z. Open the Serial Monitor at 115200 baud and send one
// key per line:
//   + / -   jog 1 degree          ] / [   jog 5 degrees
//   z       this angle is the zero (tendon just taut), go to the next servo
//   r       reverse this servo's direction (a horn mounted the other way)
//   s       save everything to EEPROM and relax
// The same procedure works over the protocol with `cal jog`, `cal zero`, `cal dir`, `cal save`
// (docs/protocol.md). Jogging never passes a servo's configured limits.
#include <EndoContinuum.h>

endo::EndoRobot robot;
endo::EepromStore eeprom;
uint8_t servo = 0;

void prompt() {
  Serial.print(F("servo "));
  Serial.print(servo);
  Serial.print(F(" at "));
  Serial.print(robot.controller().servoTarget_deg(servo), 1);
  Serial.println(F(" deg: +/- ]/[ to jog, z zero, r reverse, s save"));
}

void jog(float delta_deg) {
  endo::BoardServo config;
  robot.controller().boardServo(servo, config);
  const float target = robot.controller().servoTarget_deg(servo) + delta_deg;
  if (robot.controller().setServoAngle(config.channel, target, millis()) != endo::Status::kOk) {
    Serial.println(F("limit reached"));
  }
  prompt();
}

void setup() {
  Serial.begin(115200);
  if (!robot.begin()) Serial.println(F("PCA9685 not found: check wiring and address"));
  endo::Calibration stored;
  const endo::CalibrationStatus status = robot.controller().readCalibration(eeprom, 0, stored);
  if (status == endo::CalibrationStatus::kOk) {
    robot.controller().setCalibration(stored, millis());
    Serial.println(F("starting from the calibration in EEPROM"));
  } else {
    Serial.println(F("no valid calibration in EEPROM: starting from the robot file's zeros"));
  }
  robot.controller().setMaxSpeed(30.0f);  // slow: a person is watching the tendons
  jog(0.0f);                              // energise servo 0 at its zero, slowly
}

void loop() {
  robot.update();
  if (!Serial.available()) return;
  const char key = static_cast<char>(Serial.read());
  endo::Calibration c = robot.controller().calibration();
  switch (key) {
    case '+':
      jog(1.0f);
      break;
    case '-':
      jog(-1.0f);
      break;
    case ']':
      jog(5.0f);
      break;
    case '[':
      jog(-5.0f);
      break;
    case 'r':
      c.direction[servo] = static_cast<int8_t>(-c.direction[servo]);
      robot.controller().setCalibration(c, millis());
      Serial.println(c.direction[servo] > 0 ? F("direction +1") : F("direction -1"));
      break;
    case 'z':
      c.zero_cdeg[servo] = static_cast<uint16_t>(robot.controller().servoTarget_cdeg(servo));
      robot.controller().setCalibration(c, millis());
      Serial.print(F("zero of servo "));
      Serial.print(servo);
      Serial.print(F(" = "));
      Serial.println(c.zero_cdeg[servo] / 100.0f, 2);
      if (++servo >= robot.controller().tendonServoCount()) servo = 0;
      jog(0.0f);
      break;
    case 's':
      endo::saveCalibration(eeprom, 0, c);
      robot.relax();
      Serial.println(F("saved to EEPROM; relaxed"));
      break;
    default:
      break;  // line endings and other keys
  }
}
