// VariantRobot: SerialControl for another robot (tests/firmware_config/variant_robot.toml: 2
// segments of 3 tendons, 270 deg servos, a PCA9685 at 0x41), from the header that
// `endo firmware-config` generates at build time (tests/CMakeLists.txt). CTest builds it for
// the Uno and boots it in simavr: a generated board description compiles and runs on the chip.
#include <EndoContinuum.h>

#include "variant_robot.h"

endo::SerialRobot robot(Serial, &kVariantBoard, kVariantMapping);

void setup() {
  Serial.begin(115200);
  robot.begin();
}

void loop() { robot.update(); }
