// V1Compatibility: a sketch written for the v1.0 library, unchanged but for its include.
//
// v1.0 sketches include <Endo-Continuum-Robot.h>, v1.0's header, which this library also
// offers, so they compile unchanged; <EndoContinuumV1.h> is the same class. The PCA9685
// registers written are v1.0's (see EndoContinuumV1.h for the few documented differences, e.g.
// no printing).
// This one walks through the paper's configurations with pullIncrement, as v1.0's
// Configurations example did, but with millis() instead of delay() between them.
#include <EndoContinuumV1.h>
#include <Wire.h>

Continuum robo(0, 3);  // 3 sections, every servo at 0 degrees

unsigned long last_ms = 0;
int step = 0;

void setup() {
  Serial.begin(9600);
  robo.pwmSetup();
  robo.setCardinalTuner(0.5);
  robo.setSectionTuner(0);
  double x[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  robo.setAngles(x);
}

void loop() {
  if (millis() - last_ms < 3000 || step > 4) return;
  last_ms = millis();
  switch (step++) {
    case 0:  // configuration 2 of v1.0's example
      robo.pullIncrement(3, 90, 1);
      robo.pullIncrement(1, 120, 3);
      break;
    case 1:  // back to zero
      robo.pullIncrement(1, -120, 3);
      robo.pullIncrement(3, -90, 1);
      break;
    case 2:  // configuration 4
      robo.pullIncrement(3, 90, 1);
      robo.pullIncrement(2, 90, 1);
      robo.pullIncrement(1, 90, 1);
      break;
    case 3:  // easyPull towards 45 degrees: the paper's between-boundary model
      robo.easyPull(2, 45, 45);
      break;
    default: {
      double x[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
      robo.setAngles(x);
      break;
    }
  }
  robo.startPull();
  Serial.println(robo.currentAngle(1, 1));
}
