#include <math.h>

#include "../../EndoContinuumV1.h"

namespace {
const int kMaxSections = 4;
const double kAtan4 = 1.32581766366803;        // atan(4): the smoothed square wave's scale
const uint32_t kV1Oscillator_hz = 27000000UL;  // what v1.0 told its driver
}  // namespace

Continuum::Continuum(int startAngle) : Continuum(startAngle, 3) {}

Continuum::Continuum(int startAngle, int sections)
    : sections_(sections < 1 ? 1 : (sections > kMaxSections ? kMaxSections : sections)),
      servo_min_(120),
      servo_max_(500),
      card_tuner_(0.5),
      section_tuner_(0.0) {
  for (int i = 0; i < 16; ++i) angles_[i] = i < 4 * sections_ ? startAngle : 0;
}

namespace {

// Adafruit_PWMServoDriver::setPWMFreq() as v1.0 ran it, register for register: the prescale
// from float arithmetic rounded half up, then sleep, PRESCALE, the old MODE1, 5 ms, and the old
// MODE1 with RESTART and auto-increment.
void v1SetPwmFrequency(endo::Pca9685& pwm, float oscillator_hz, float frame_hz) {
  float prescale_value = ((oscillator_hz / (frame_hz * 4096.0f)) + 0.5f) - 1.0f;
  if (prescale_value < 3) prescale_value = 3;
  if (prescale_value > 255) prescale_value = 255;
  const uint8_t prescale = static_cast<uint8_t>(prescale_value);
  uint8_t old_mode = 0;
  pwm.readRegister(endo::Pca9685::kRegMode1, old_mode);
  const uint8_t sleeping =
      static_cast<uint8_t>((old_mode & ~endo::Pca9685::kMode1Restart) | endo::Pca9685::kMode1Sleep);
  pwm.writeRegister(endo::Pca9685::kRegMode1, sleeping);
  pwm.writeRegister(endo::Pca9685::kRegPrescale, prescale);
  pwm.writeRegister(endo::Pca9685::kRegMode1, old_mode);
  delay(5);
  pwm.writeRegister(endo::Pca9685::kRegMode1,
                    static_cast<uint8_t>(old_mode | endo::Pca9685::kMode1Restart |
                                         endo::Pca9685::kMode1AutoIncrement));
}

}  // namespace

void Continuum::pwmSetup() {
  // v1.0: pwm.begin(); pwm.setOscillatorFrequency(27000000); pwm.setPWMFreq(50). Wire keeps
  // its default clock (100 kHz) and no timeout, MODE1 ends 0x20 (All-Call off), and the
  // channels' registers are left alone, so a second pwmSetup() or an Arduino reset with the
  // board powered keeps the servos where they were.
  Wire.begin();
  pwm_.writeRegister(endo::Pca9685::kRegMode1, endo::Pca9685::kMode1Restart);  // reset()
  delay(10);
  v1SetPwmFrequency(pwm_, 25000000.0f, 1000.0f);  // begin(): 1 kHz at the nominal oscillator
  pwm_.setOscillatorFrequency(kV1Oscillator_hz);
  v1SetPwmFrequency(pwm_, static_cast<float>(kV1Oscillator_hz), 50.0f);
}

void Continuum::setPWMBounds(int SERVOMIN, int SERVOMAX) {
  servo_min_ = SERVOMIN;
  servo_max_ = SERVOMAX;
}

void Continuum::setCardinalTuner(double cardTuner) { card_tuner_ = cardTuner; }

void Continuum::setSectionTuner(double sectionTuner) { section_tuner_ = sectionTuner; }

double Continuum::pulseLength(double angle) {
  // map() takes longs: the angle is truncated towards zero first, as in v1.0.
  const long ticks = map(static_cast<long>(angle), 0, 180, servo_min_, servo_max_);
  return constrain(ticks, static_cast<long>(servo_min_), static_cast<long>(servo_max_));
}

void Continuum::startPull() {
  // v1.0's pwm.setPWM(i, 0, pulseLength(angle)): one transaction per channel, the 16-bit value
  // written as it is: 0 gives ON = OFF = 0 (no pulse), above 4095 the full-off bit is set.
  const uint8_t n = static_cast<uint8_t>(4 * sections_);
  for (uint8_t i = 0; i < n; ++i) {
    const uint16_t off = static_cast<uint16_t>(static_cast<long>(pulseLength(angles_[i])));
    const uint8_t bytes[4] = {0, 0, static_cast<uint8_t>(off & 0xFF),
                              static_cast<uint8_t>(off >> 8)};
    pwm_.writeRegisters(static_cast<uint8_t>(endo::Pca9685::kRegLed0OnL + 4 * i), bytes, 4);
  }
}

void Continuum::pullIncrement(int section, double incrementAngle, int card) {
  card &= 3;
  const int left = (card + 3) % 4;
  const int right = (card + 1) % 4;
  for (int i = 0; i < section - 1 && i < sections_; ++i) {
    angles_[4 * i + card] += incrementAngle;
    angles_[4 * i + left] += card_tuner_ * (incrementAngle * section_tuner_);
    angles_[4 * i + right] += card_tuner_ * (incrementAngle * section_tuner_);
  }
  for (int i = section - 1; i < sections_; ++i) {
    if (i < 0) continue;
    const double share = (incrementAngle * section) / (i + 1);
    angles_[4 * i + card] += share;
    angles_[4 * i + left] += card_tuner_ * share;
    angles_[4 * i + right] += card_tuner_ * share;
  }
}

void Continuum::setAngles(double angleArray[]) {
  for (int i = 0; i < 4 * sections_; ++i) angles_[i] = angleArray[i];
  startPull();
}

void Continuum::singleServoAdjust(int section, double angle, int card) {
  if (section < 1 || section > sections_) return;
  angles_[4 * (section - 1) + (card & 3)] = angle;
  startPull();
}

double Continuum::currentAngle(int section, int card) {
  if (section < 1 || section > sections_) return 0;
  return angles_[4 * (section - 1) + (card & 3)];
}

void Continuum::easyPull(int section, int incrementAngle, int card) {
  if (card % 90 == 0) {
    pullIncrement(section, incrementAngle, card / 90);
  } else if (section >= 1 && section <= sections_) {
    // The paper's between-boundary actuation: only the two tendons around the direction pull,
    // along the smoothed square wave L/atan(4) * atan(4 sin / cos phi).
    const int deg = ((card % 360) + 360) % 360;
    const int lower = deg / 90;
    const double phi = (deg % 90) * M_PI / 180.0;
    double* seg = angles_ + static_cast<ptrdiff_t>(4) * (section - 1);
    seg[lower] += incrementAngle * atan(4.0 * cos(phi)) / kAtan4;
    seg[(lower + 1) % 4] += incrementAngle * atan(4.0 * sin(phi)) / kAtan4;
  }
  startPull();
}
