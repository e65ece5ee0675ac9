// v1_register_replay: a sketch written for the v1.0 library, for the twin's register-replay
// test (tests/twin/test_twin_firmware.cpp, FirmwareV1.RegistersAfterEveryCallAreV1s).
//
// It uses v1.0's own header name and v1.0's implicit constructor, so it also proves that an old
// sketch compiles unchanged. After every library call it prints "step NAME" and waits for one
// byte from the host, so the test can compare every PCA9685 register and every register write
// of that call against v1.0's values before the sketch goes on.
#include <Endo-Continuum-Robot.h>
#include <Wire.h>

Continuum robo = 0;  // v1.0 allowed the one-argument constructor to convert

static void step(const char* name) {
  Serial.print(F("step "));
  Serial.println(name);
  Serial.flush();
  while (Serial.read() < 0) {
  }
}

void setup() {
  Serial.begin(115200);
  step("boot");
  robo.pwmSetup();
  Serial.print(F("twbr "));
  Serial.println(TWBR);  // Wire's bit rate register: 72 is 100 kHz at 16 MHz
  step("pwmSetup");
  double zero[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  robo.setAngles(zero);
  step("setAngles");
  robo.pullIncrement(3, 90, 1);
  robo.pullIncrement(1, 120, 3);
  robo.startPull();
  step("pullIncrement");
  robo.singleServoAdjust(2, 33.9, 2);
  step("singleServoAdjust");
  robo.easyPull(1, 30, 180);
  step("easyPull");
  robo.setPWMBounds(0, 4200);
  double edges[12] = {0, 180, 90, 200, -10, 45, 179.9, 0.5, 1, 120, 60, 30};
  robo.setAngles(edges);
  step("edges");
  robo.pwmSetup();  // a second setup: the servos keep their pulses
  step("pwmSetup again");
}

void loop() {}
