/**
 * @file EndoContinuumV1.h
 * @brief The v1.0 library's `Continuum` class: an old sketch compiles with no change at all
 * (v1.0's header was `Endo-Continuum-Robot.h`, which this library also offers; its examples'
 * `<Continuum.h>` never existed: use either real name) and writes the same PCA9685 registers
 * for the same calls.
 *
 * Behaviour kept from v1.0, as facts of its arithmetic:
 * - angles are 16 doubles (4 per section), section and card counted as in v1.0 (section from 1,
 *   card 0..3 = +X, +Y, -X, -Y);
 * - pullIncrement(section, inc, card): on every segment i < section - 1 the card's servo gets
 *   inc and its two neighbouring cards cardTuner * inc * sectionTuner; on every segment
 *   i >= section - 1 (i from 0) the card gets inc * section / (i + 1) and its neighbours
 *   cardTuner times that;
 * - pulseLength(angle) = constrain(map(long(angle), 0, 180, SERVOMIN, SERVOMAX), SERVOMIN,
 *   SERVOMAX) ticks, defaults 120 and 500 at 50 Hz with the oscillator taken as 27 MHz;
 * - startPull writes every servo, one `setPWM(i, 0, ticks)` transaction per channel with the
 *   value as it is (0: ON = OFF = 0; above 4095: the full-off bit set); setAngles and
 *   singleServoAdjust call it;
 * - pwmSetup is Adafruit's begin(), setOscillatorFrequency(27 MHz) and setPWMFreq(50), register
 *   for register: MODE1 0x80, 0x10, PRESCALE 0x05, MODE1 0x00, 0xA0, 0x30, PRESCALE 0x83,
 *   MODE1 0x20, 0xA0 (it reads back 0x20: auto-increment, All-Call off). It leaves the channel
 *   registers alone and Wire at its default 100 kHz, without a timeout;
 * - `Continuum robo = 5;` compiles (the one-argument constructor is not explicit).
 *
 * Differences, on purpose:
 * - easyPull with a direction that is not a multiple of 90 deg: v1.0 used an unstable
 *   heuristic (its terms grow like 360 / inc and change sign). Here it follows the paper's
 *   between-boundary model: the two cards around the direction get inc * atan(4 cos phi) /
 *   atan(4) and inc * atan(4 sin phi) / atan(4), phi being the angle past the lower card, on
 *   the section's own servos, as v1.0 touched only those.
 * - nothing is printed: v1.0 printed every update at 9600 baud (about 89 ms per call), which
 *   stalled the control loop. Print from the sketch if you want the angles.
 * - a card outside 0..3 (e.g. easyPull at 360 deg) wraps to 0..3 instead of writing past the
 *   array; sections is limited to 1..4.
 * - the PCA9685 driver is this library's own (no Adafruit dependency), so this header does not
 *   include `Adafruit_PWMServoDriver.h` as v1.0's did: a sketch that used Adafruit's class
 *   itself must include it itself (and have that library installed). The raw registers are
 *   reachable through pwm() (endo::Pca9685::writeRegister and friends).
 */
#ifndef ENDO_CONTINUUM_V1_H
#define ENDO_CONTINUUM_V1_H

#include <Arduino.h>

#include "endo/firmware/pca9685.h"

/// The v1.0 robot class.
class Continuum {
 public:
  /// 3 sections, every servo angle set to startAngle (not explicit, as in v1.0).
  Continuum(int startAngle);  // NOLINT: v1.0 allowed `Continuum robo = 5;`
  /// sections (1..4) sections, every servo angle set to startAngle.
  Continuum(int startAngle, int sections);

  /// Starts the PCA9685 as v1.0 did (27 MHz oscillator assumed, 50 Hz frames; see above).
  void pwmSetup();
  /// Pulse bounds in PCA9685 ticks for angles 0 and 180.
  void setPWMBounds(int SERVOMIN, int SERVOMAX);
  /// Share of a pull given to the two neighbouring cards (v1.0 default 0.5).
  void setCardinalTuner(double cardTuner);
  /// Share of a pull given to the sections below the pulled one (v1.0 default 0).
  void setSectionTuner(double sectionTuner);
  /// Ticks for an angle: Arduino map() of the truncated angle, constrained to the bounds.
  double pulseLength(double angle);
  /// Writes every servo's pulse.
  void startPull();
  /// Adds a pull to a card of a section and the compensation below and above it (see above).
  void pullIncrement(int section, double incrementAngle, int card);
  /// Sets every servo angle (sections * 4 values) and writes them.
  void setAngles(double angleArray[]);
  /// Sets one servo's angle and writes every servo.
  void singleServoAdjust(int section, double angle, int card);
  /// A servo's angle.
  double currentAngle(int section, int card);
  /// Pull towards a direction in degrees (multiples of 90 are v1.0's cards), then write.
  void easyPull(int section, int incrementAngle, int card);

  /// This library's driver, for what v1.0 could not do (e.g. pwm().allOff()).
  endo::Pca9685& pwm() { return pwm_; }

 private:
  endo::Pca9685 pwm_;
  double angles_[16];
  int sections_;
  int servo_min_;
  int servo_max_;
  double card_tuner_;
  double section_tuner_;
};

#endif  // ENDO_CONTINUUM_V1_H
