#include "actuation.h"

#include <math.h>

#include "angles.h"
#include "fixed_point.h"
#include "progmem.h"

namespace endo {

float pullToServoAngle_deg(const ServoConfig& servo, float pull_mm) {
  return servo.zero_deg +
         static_cast<float>(servo.direction) * (pull_mm / servo.pulley_radius_mm) * kDegPerRadF;
}

float servoAngleToPull_mm(const ServoConfig& servo, float angle_deg) {
  return static_cast<float>(servo.direction) * (angle_deg - servo.zero_deg) / kDegPerRadF *
         servo.pulley_radius_mm;
}

LimitFlag clampServoAngle(const ServoConfig& servo, float& angle_deg) {
  // A command that lands on a limit up to float rounding (e.g. eq. (1) sizes a pulley so that
  // the full pull is exactly psi_max) is at the limit, not past it: no clamp is reported.
  if (angle_deg < servo.min_angle_deg) {
    const bool real = angle_deg < servo.min_angle_deg - kLimitTolerance_deg;
    angle_deg = servo.min_angle_deg;
    return real ? kClampedLow : kWithinLimits;
  }
  if (angle_deg > servo.max_angle_deg) {
    const bool real = angle_deg > servo.max_angle_deg + kLimitTolerance_deg;
    angle_deg = servo.max_angle_deg;
    return real ? kClampedHigh : kWithinLimits;
  }
  return kWithinLimits;
}

// Out of line, as pulseToServoAngle_deg: each float expression inlined is 40-60 bytes of
// flash on the AVR, and these two run at the edges only (100 bytes saved, measured).
ENDO_NOINLINE float servoAngleToPulse_us(const ServoConfig& servo, float angle_deg) {
  const float span_us =
      static_cast<float>(servo.max_pulse_us) - static_cast<float>(servo.min_pulse_us);
  return static_cast<float>(servo.min_pulse_us) + angle_deg / servo.range_deg * span_us;
}

ENDO_NOINLINE float pulseToServoAngle_deg(const ServoConfig& servo, float pulse_us) {
  const float span_us =
      static_cast<float>(servo.max_pulse_us) - static_cast<float>(servo.min_pulse_us);
  return (pulse_us - static_cast<float>(servo.min_pulse_us)) / span_us * servo.range_deg;
}

uint8_t pca9685Prescale_centihz(uint32_t oscillator_hz, uint32_t frame_centihz) {
  // Beyond 2 kHz (the chip tops out near 1.5 kHz) the least prescale; 0 Hz the largest.
  if (frame_centihz > 200000UL) return 3;
  if (frame_centihz == 0) return 255;
  // round(osc * 100 / (4096 f)) in 32 bits: osc * 100 is at most 3e9 for the oscillators
  // calibration accepts (30 MHz) and 4.3e9 for any below 42.9 MHz.
  if (oscillator_hz > 42000000UL) oscillator_hz = 42000000UL;
  const uint32_t per_frame = kPca9685TicksPerFrame * frame_centihz;
  const uint32_t rounded = (oscillator_hz * 100u + per_frame / 2u) / per_frame;
  if (rounded < 4) return 3;
  if (rounded > 256) return 255;
  return static_cast<uint8_t>(rounded - 1);
}

uint8_t pca9685Prescale(uint32_t oscillator_hz, float frame_hz) {
  if (!(frame_hz > 0.0f)) return 255;
  if (!(frame_hz < 2001.0f)) return 3;
  return pca9685Prescale_centihz(oscillator_hz,
                                 static_cast<uint32_t>(roundToInt(frame_hz * 100.0f)));
}

float pca9685FramePeriod_us(uint32_t oscillator_hz, uint8_t prescale) {
  return 1e6f * static_cast<float>(kPca9685TicksPerFrame) * (static_cast<float>(prescale) + 1.0f) /
         static_cast<float>(oscillator_hz);
}

int32_t ticksPerPulseQ4_q32(uint32_t oscillator_hz, uint8_t prescale) {
  // osc / d * 2^32 with d = 16e6 (prescale + 1): one tick is prescale + 1 oscillator periods.
  // The chip's least prescale is 3, so d >= 64e6 > osc and the result is below 2^31 (osc
  // under 32 MHz): 32 steps of long division give its bits, a 33rd the rounding.
  if (prescale < 3) prescale = 3;
  if (oscillator_hz > 32000000UL) oscillator_hz = 32000000UL;
  const uint32_t q4_per_s = 16000000UL;  // 1/16 us steps per second
  const uint32_t d = q4_per_s * (static_cast<uint32_t>(prescale) + 1u);
  uint32_t remainder = oscillator_hz;
  uint32_t q32 = 0;
  for (uint8_t bit = 0; bit < 33; ++bit) {
    // remainder < d: doubling it is remainder + remainder, compared without overflow
    const bool one = remainder >= d - remainder;
    remainder = one ? remainder - (d - remainder) : remainder + remainder;
    if (bit < 32) {
      q32 = (q32 << 1) | (one ? 1u : 0u);
    } else if (one) {
      ++q32;  // the 33rd bit is a half: round up
    }
  }
  return static_cast<int32_t>(q32);
}

uint16_t pulseQ4ToTicks(uint16_t pulse_q4, int32_t ticks_per_pulse_q4_q32) {
  const uint16_t ticks = mulHigh16(pulse_q4, static_cast<uint32_t>(ticks_per_pulse_q4_q32));
  return ticks >= 4095 ? 4095 : ticks;
}

uint16_t pulseQ4(float pulse_us) {
  const float q4 = pulse_us * static_cast<float>(kPulseQ4PerUs);
  if (!(q4 > 0.0f)) return 0;  // NaN too
  if (q4 >= 65535.0f) return 65535;
  return static_cast<uint16_t>(roundToInt(q4));
}

float pulseQ4ToServoAngle_deg(const ServoConfig& servo, uint16_t pulse_q4) {
  return pulseToServoAngle_deg(servo,
                               static_cast<float>(pulse_q4) / static_cast<float>(kPulseQ4PerUs));
}

uint16_t pulseToTicks(float pulse_us, uint32_t oscillator_hz, uint8_t prescale) {
  // Up to 4 ms (every servo pulse) through the pose path's integer steps, so that a raw pulse
  // and a pose that reach the same pulse give the same ticks; longer on-times (not servos)
  // directly.
  if (pulse_us < 4095.0f)
    return pulseQ4ToTicks(pulseQ4(pulse_us), ticksPerPulseQ4_q32(oscillator_hz, prescale));
  const float ticks =
      pulse_us * static_cast<float>(oscillator_hz) / (1e6f * (static_cast<float>(prescale) + 1.0f));
  return ticks >= 4095.0f ? 4095 : static_cast<uint16_t>(roundToInt(ticks));
}

float ticksToPulse_us(uint16_t ticks, uint32_t oscillator_hz, uint8_t prescale) {
  return static_cast<float>(ticks) * 1e6f * (static_cast<float>(prescale) + 1.0f) /
         static_cast<float>(oscillator_hz);
}

uint16_t servoAngleToTicks(const ServoConfig& servo, const Pca9685Config& pca, float angle_deg,
                           uint8_t* limit) {
  const LimitFlag flag = clampServoAngle(servo, angle_deg);
  if (limit != 0) *limit = flag;
  const uint8_t prescale = pca9685Prescale(pca.oscillator_hz, pca.frame_hz);
  return pulseToTicks(servoAngleToPulse_us(servo, angle_deg), pca.oscillator_hz, prescale);
}

float ticksToServoAngle_deg(const ServoConfig& servo, const Pca9685Config& pca, uint16_t ticks) {
  const uint8_t prescale = pca9685Prescale(pca.oscillator_hz, pca.frame_hz);
  return pulseToServoAngle_deg(servo, ticksToPulse_us(ticks, pca.oscillator_hz, prescale));
}

namespace {
// num / den rounded to nearest, halves up (num + den / 2 must fit 32 bits); 0 for den 0, which
// only a BoardServo that boardServo() did not fill can have.
uint32_t roundedQuotient(uint32_t num, uint32_t den) {
  return den == 0 ? 0 : (num + den / 2u) / den;
}

// The 0.01 deg of a servo angle in [0, 360] deg (what robot files allow).
bool centidegrees(float deg, uint16_t& out) {
  if (!(deg >= 0.0f && deg <= kMaxServoAngle_cdeg / 100.0f)) return false;  // NaN too
  out = static_cast<uint16_t>(roundToInt(deg * 100.0f));
  return true;
}
}  // namespace

bool boardServo(const ServoConfig& servo, BoardServo& out) {
  // Ranges up to a full turn keep the integer angle <-> pulse products within 32 bits.
  if (!(servo.range_deg > 0.0f && servo.range_deg <= kMaxServoAngle_cdeg / 100.0f) ||
      servo.min_pulse_us > 4095 || servo.max_pulse_us > 4095 ||
      servo.min_pulse_us == servo.max_pulse_us || !(servo.pulley_radius_mm > 0.0f) ||
      (servo.direction != 1 && servo.direction != -1)) {
    return false;
  }
  if (!centidegrees(servo.zero_deg, out.zero_cdeg) ||
      !centidegrees(servo.min_angle_deg, out.min_cdeg) ||
      !centidegrees(servo.max_angle_deg, out.max_cdeg)) {
    return false;
  }
  out.range_cdeg = static_cast<uint16_t>(roundToInt(servo.range_deg * 100.0f));
  out.min_pulse_us = servo.min_pulse_us;
  out.max_pulse_us = servo.max_pulse_us;
  out.channel = servo.channel;
  out.direction = servo.direction;
  const float span_us =
      static_cast<float>(servo.max_pulse_us) - static_cast<float>(servo.min_pulse_us);
  const float us_per_deg = span_us / servo.range_deg;
  // pulse = min_pulse + (zero + direction * pull / radius * 180 / pi) * us_per_deg
  const float q4_per_um = us_per_deg * kDegPerRadF / (servo.pulley_radius_mm * 1000.0f) *
                          static_cast<float>(kPulseQ4PerUs);
  out.pulse_q4_per_um_q16 = roundToInt(q4_per_um * 65536.0f);
  // Rounded up, so a speed limit computed with it holds.
  float per_q4 = servo.range_deg / (span_us < 0.0f ? -span_us : span_us) /
                 static_cast<float>(kPulseQ4PerUs) * 1048576.0f;
  if (!(per_q4 < 65535.0f)) per_q4 = 65535.0f;
  out.deg_per_pulse_q4_q20 = static_cast<uint16_t>(per_q4 + 1.0f);
  return true;
}

namespace {
// x * a / b rounded to nearest, halves away from zero, for |x a| < 2^32 (b may be negative).
// The one scaling both conversions below share, on magnitudes: avr-gcc's signed 32-bit
// division rounds towards zero, and one helper costs less flash than two inline copies.
ENDO_NOINLINE int32_t scaleRounded(int32_t x, int32_t a, int32_t b) {
  const bool negative = ((x < 0) != (a < 0)) != (b < 0);
  const uint32_t magnitude =
      roundedQuotient(static_cast<uint32_t>(x < 0 ? -x : x) * static_cast<uint32_t>(a < 0 ? -a : a),
                      static_cast<uint32_t>(b < 0 ? -b : b));
  return negative ? -static_cast<int32_t>(magnitude) : static_cast<int32_t>(magnitude);
}

int32_t spanQ4(const BoardServo& servo) {
  return (static_cast<int32_t>(servo.max_pulse_us) - static_cast<int32_t>(servo.min_pulse_us)) *
         kPulseQ4PerUs;
}
}  // namespace

uint16_t angleToPulseQ4(const BoardServo& servo, int32_t angle_cdeg) {
  // pulse = min + angle / range * span, in 1/16 us: |angle| <= 36000 cdeg after the clamp and
  // |span| <= 65520, so the product fits 32 bits.
  const int32_t largest = kMaxServoAngle_cdeg;
  if (angle_cdeg > largest) angle_cdeg = largest;
  if (angle_cdeg < -largest) angle_cdeg = -largest;
  const int32_t pulse = static_cast<int32_t>(servo.min_pulse_us) * kPulseQ4PerUs +
                        scaleRounded(angle_cdeg, spanQ4(servo), servo.range_cdeg);
  if (pulse < 0) return 0;
  if (pulse > 65535) return 65535;
  return static_cast<uint16_t>(pulse);
}

int32_t pulseQ4ToAngle_cdeg(const BoardServo& servo, uint16_t pulse_q4) {
  // angle = (pulse - min) / span * range: |pulse - min| < 2^16 and range <= 36000.
  return scaleRounded(
      static_cast<int32_t>(pulse_q4) - static_cast<int32_t>(servo.min_pulse_us) * kPulseQ4PerUs,
      servo.range_cdeg, spanQ4(servo));
}

ServoLine servoLine(const BoardServo& servo) {
  ServoLine line;
  line.pulse_q4_per_um_q16 =
      servo.direction < 0 ? -servo.pulse_q4_per_um_q16 : servo.pulse_q4_per_um_q16;
  line.zero_pulse_q4 = angleToPulseQ4(servo, servo.zero_cdeg);
  line.min_pulse_q4 = angleToPulseQ4(servo, servo.min_cdeg);
  line.max_pulse_q4 = angleToPulseQ4(servo, servo.max_cdeg);
  line.deg_per_pulse_q4_q20 = servo.deg_per_pulse_q4_q20;
  line.channel = servo.channel;
  return line;
}

ServoLine servoLine(const ServoConfig& servo) {
  BoardServo board;
  if (!boardServo(servo, board)) return ServoLine();  // all zero: every pull lands on 0
  return servoLine(board);
}

uint16_t pullToPulseQ4(const ServoLine& line, int32_t pull_um, uint8_t& limit) {
  const int32_t pulse =
      static_cast<int32_t>(line.zero_pulse_q4) + mulShift16(pull_um, line.pulse_q4_per_um_q16);
  // The pulse rises with the angle unless the servo's pulse range is reversed: limitPulsesQ4's
  // ordering, written out here because the clamp flags need the direction too (calling it
  // costs 18 bytes on the AVR in this, the pose path's, function).
  const bool rising = line.max_pulse_q4 >= line.min_pulse_q4;
  const int32_t low = rising ? line.min_pulse_q4 : line.max_pulse_q4;
  const int32_t high = rising ? line.max_pulse_q4 : line.min_pulse_q4;
  limit = kWithinLimits;
  if (pulse < low) {
    if (pulse < low - 1) limit = rising ? kClampedLow : kClampedHigh;
    return static_cast<uint16_t>(low);
  }
  if (pulse > high) {
    if (pulse > high + 1) limit = rising ? kClampedHigh : kClampedLow;
    return static_cast<uint16_t>(high);
  }
  return static_cast<uint16_t>(pulse);
}

uint8_t pullsToServoTargets(const RobotConfig& robot, const TendonPulls& pulls, ServoTargets& out) {
  const uint8_t prescale = pca9685Prescale(robot.pca9685.oscillator_hz, robot.pca9685.frame_hz);
  const int32_t ticks_per_q4 = ticksPerPulseQ4_q32(robot.pca9685.oscillator_hz, prescale);
  uint8_t clamped = 0;
  for (uint8_t i = 0; i < robot.segment_count; ++i) {
    const SegmentConfig& segment = robot.segments[i];
    for (uint8_t k = 0; k < segment.tendon_count; ++k) {
      const ServoConfig& servo = segment.tendons[k].servo;
      ServoTarget& target = out.servo[i][k];
      // Back to the integer micrometres the mapping computed (exact for |pull| < 16 m).
      const int32_t pull_um = roundToInt(pulls.pull_mm[i][k] * 1000.0f);
      target.pulse_q4 = pullToPulseQ4(servoLine(servo), pull_um, target.limit);
      if (target.limit != kWithinLimits) ++clamped;
      target.ticks = pulseQ4ToTicks(target.pulse_q4, ticks_per_q4);
      target.angle_deg = pulseQ4ToServoAngle_deg(servo, target.pulse_q4);
    }
  }
  out.clamped_count = clamped;
  return clamped;
}

}  // namespace endo
