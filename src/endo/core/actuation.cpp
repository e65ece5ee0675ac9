#include "actuation.h"

#include <math.h>

#include "fixed_point.h"
#include "progmem.h"

namespace endo {

namespace {
const float kDegPerRad = 57.2957795130823f;
}

float pullToServoAngle_deg(const ServoConfig& servo, float pull_mm) {
  return servo.zero_deg +
         static_cast<float>(servo.direction) * (pull_mm / servo.pulley_radius_mm) * kDegPerRad;
}

float servoAngleToPull_mm(const ServoConfig& servo, float angle_deg) {
  return static_cast<float>(servo.direction) * (angle_deg - servo.zero_deg) / kDegPerRad *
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

uint8_t pca9685Prescale(uint32_t oscillator_hz, float frame_hz) {
  const float exact =
      static_cast<float>(oscillator_hz) / (static_cast<float>(kPca9685TicksPerFrame) * frame_hz);
  const float prescale = floorf(exact + 0.5f) - 1.0f;
  if (prescale < 3.0f) return 3;
  if (prescale > 255.0f) return 255;
  return static_cast<uint8_t>(prescale);
}

float pca9685FramePeriod_us(uint32_t oscillator_hz, uint8_t prescale) {
  return 1e6f * static_cast<float>(kPca9685TicksPerFrame) * (static_cast<float>(prescale) + 1.0f) /
         static_cast<float>(oscillator_hz);
}

int32_t ticksPerPulseQ4_q32(uint32_t oscillator_hz, uint8_t prescale) {
  // One tick is (prescale + 1) oscillator periods; 2^32 / 16e6 = 268.435456. At most
  // 27e6 * 268.4 / 4 = 1.8e9 (prescale 3, the chip's least): it fits in 31 bits.
  const float q32 =
      static_cast<float>(oscillator_hz) * 268.435456f / (static_cast<float>(prescale) + 1.0f);
  return roundToInt(q32);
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

uint16_t servoAngleToPulseQ4(const ServoConfig& servo, float angle_deg) {
  return pulseQ4(servoAngleToPulse_us(servo, angle_deg));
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

ServoLine servoLine(const ServoConfig& servo) {
  ServoLine line;
  const float span_us =
      static_cast<float>(servo.max_pulse_us) - static_cast<float>(servo.min_pulse_us);
  const float us_per_deg = span_us / servo.range_deg;
  // pulse = min_pulse + (zero + direction * pull / radius * 180 / pi) * us_per_deg
  const float q4_per_um = static_cast<float>(servo.direction) * us_per_deg * kDegPerRad /
                          (servo.pulley_radius_mm * 1000.0f) * static_cast<float>(kPulseQ4PerUs);
  const float slope = q4_per_um * 65536.0f;
  line.pulse_q4_per_um_q16 = roundToInt(slope);
  line.zero_pulse_q4 = servoAngleToPulseQ4(servo, servo.zero_deg);
  line.min_pulse_q4 = servoAngleToPulseQ4(servo, servo.min_angle_deg);
  line.max_pulse_q4 = servoAngleToPulseQ4(servo, servo.max_angle_deg);
  // Rounded up, so a speed limit computed with it holds.
  float per_q4 = servo.range_deg / (span_us < 0.0f ? -span_us : span_us) /
                 static_cast<float>(kPulseQ4PerUs) * 1048576.0f;
  if (!(per_q4 < 65535.0f)) per_q4 = 65535.0f;
  line.deg_per_pulse_q4_q20 = static_cast<uint16_t>(per_q4 + 1.0f);
  line.channel = servo.channel;
  return line;
}

uint16_t pullToPulseQ4(const ServoLine& line, int32_t pull_um, uint8_t& limit) {
  const int32_t pulse =
      static_cast<int32_t>(line.zero_pulse_q4) + mulShift16(pull_um, line.pulse_q4_per_um_q16);
  // The pulse rises with the angle unless the servo's pulse range is reversed.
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
