/**
 * @file actuation.h
 * @brief Tendon pull -> servo angle -> pulse width -> PCA9685 ticks, and back.
 *
 * Every step is a pure function. Limits are clamped and the clamp is reported through a
 * LimitFlag: a command is never silently taken past a servo's configured range.
 *
 * The pose path runs in integers (fixed_point.h): a ServoLine, computed once per calibration,
 * turns a pull in micrometres into a pulse in 1/16 us with one product (mulShift16), and a
 * Q32 factor turns that pulse into ticks. The float functions below are for the edges (raw
 * servo commands, read-back, the host's design tools); where they give ticks they go through
 * the same integer steps, so the board and the host agree tick for tick.
 */
#ifndef ENDO_CORE_ACTUATION_H
#define ENDO_CORE_ACTUATION_H

#include "robot_config.h"

namespace endo {

/// What a clamp did to a command.
enum LimitFlag : uint8_t {
  kWithinLimits = 0,
  kClampedLow = 1,  ///< asked below min_angle_deg (e.g. a tendon asked to pay out past zero)
  kClampedHigh = 2  ///< asked above max_angle_deg (the pulley cannot pull that far)
};

/// PCA9685 counts 4096 ticks per PWM frame.
const uint16_t kPca9685TicksPerFrame = 4096;

/// Servo angle that makes a tendon pull, unclamped: zero + direction * pull / radius.
float pullToServoAngle_deg(const ServoConfig& servo, float pull_mm);

/// Tendon pull made by a servo angle (inverse of pullToServoAngle_deg).
float servoAngleToPull_mm(const ServoConfig& servo, float angle_deg);

/// Excess over a limit that counts as float rounding, not as a clamp (deg).
const float kLimitTolerance_deg = 1e-3f;

/// Pulses in the pose path are in 1/16 us: 65535 is 4.1 ms, more than any servo frame needs.
const uint8_t kPulseQ4PerUs = 16;

/// Largest servo angle and range the board holds, 0.01 deg (robot files allow 0..360 deg).
const uint16_t kMaxServoAngle_cdeg = 36000;

/// Clamps angle_deg into [min_angle_deg, max_angle_deg]; returns what it did.
LimitFlag clampServoAngle(const ServoConfig& servo, float& angle_deg);

/// Pulse width for a servo angle (linear over [0, range_deg]); no clamping.
float servoAngleToPulse_us(const ServoConfig& servo, float angle_deg);

/// Servo angle for a pulse width (inverse of servoAngleToPulse_us).
float pulseToServoAngle_deg(const ServoConfig& servo, float pulse_us);

/**
 * PRESCALE register value for a frame rate in 0.01 Hz: round(osc / (4096 f)) - 1, clamped to
 * the chip's legal 3..255. Integers only (the board's path).
 */
uint8_t pca9685Prescale_centihz(uint32_t oscillator_hz, uint32_t frame_centihz);

/// pca9685Prescale_centihz for a frame rate in Hz, rounded to 0.01 Hz.
uint8_t pca9685Prescale(uint32_t oscillator_hz, float frame_hz);

/// Real frame period for a prescale: 4096 (prescale + 1) / osc.
float pca9685FramePeriod_us(uint32_t oscillator_hz, uint8_t prescale);

/// On-time ticks for a pulse width, rounded, clamped to 0..4095 (through pulseQ4ToTicks).
uint16_t pulseToTicks(float pulse_us, uint32_t oscillator_hz, uint8_t prescale);

/// Ticks per 1/16 us of pulse, Q32: osc / (16e6 (prescale + 1)) * 2^32, rounded (integers).
int32_t ticksPerPulseQ4_q32(uint32_t oscillator_hz, uint8_t prescale);

/// On-time ticks of a pulse in 1/16 us, rounded, clamped to 0..4095.
uint16_t pulseQ4ToTicks(uint16_t pulse_q4, int32_t ticks_per_pulse_q4_q32);

/// A pulse width in 1/16 us, rounded, clamped to 0..65535.
uint16_t pulseQ4(float pulse_us);

/// The servo angle of a pulse in 1/16 us (float; for the host's analysis of servo targets).
float pulseQ4ToServoAngle_deg(const ServoConfig& servo, uint16_t pulse_q4);

/**
 * One servo in the board's integer units, as the firmware's robot description holds it
 * (board_config.h): angles in 0.01 deg, pulses in us, the pull -> pulse slope precomputed.
 */
struct BoardServo {
  int32_t pulse_q4_per_um_q16;    ///< slope for direction +1 (1/16 us per um, Q16)
  uint16_t min_pulse_us;          ///< pulse at angle 0
  uint16_t max_pulse_us;          ///< pulse at angle range_cdeg
  uint16_t range_cdeg;            ///< angle swept between the two pulses, (0, 36000]
  uint16_t zero_cdeg;             ///< angle at which the tendon is just taut (calibrated)
  uint16_t min_cdeg;              ///< lowest angle a command may reach
  uint16_t max_cdeg;              ///< highest angle a command may reach
  uint16_t deg_per_pulse_q4_q20;  ///< servo degrees per 1/16 us, Q20, rounded up
  uint8_t channel;                ///< PCA9685 output
  int8_t direction;               ///< +1 or -1 (calibrated)
};

/**
 * A ServoConfig in the board's units (float arithmetic: for the generator and the host).
 * False unless the range is in (0, 360] deg, every angle in [0, 360] deg (what robot files
 * allow), the pulses below 4096 us and distinct, the pulley radius positive.
 */
bool boardServo(const ServoConfig& servo, BoardServo& out);

/// The pulse in 1/16 us of an angle in 0.01 deg, rounded, clamped to 0..65535; no limits.
uint16_t angleToPulseQ4(const BoardServo& servo, int32_t angle_cdeg);

/// The angle in 0.01 deg of a pulse in 1/16 us, rounded (halves away from zero).
int32_t pulseQ4ToAngle_cdeg(const BoardServo& servo, uint16_t pulse_q4);

/**
 * One servo's line from tendon pull to pulse, in integers, for one calibration:
 * pulse = zero_pulse + pull * slope, and the pulses of its angle limits.
 */
struct ServoLine {
  int32_t pulse_q4_per_um_q16;    ///< slope, direction included (1/16 us per um, Q16)
  uint16_t zero_pulse_q4;         ///< pulse at zero_deg (tendon just taut)
  uint16_t min_pulse_q4;          ///< pulse at min_angle_deg
  uint16_t max_pulse_q4;          ///< pulse at max_angle_deg
  uint16_t deg_per_pulse_q4_q20;  ///< servo degrees per 1/16 us, Q20, rounded up (speed limits)
  uint8_t channel;                ///< PCA9685 output
};

/// A servo's line in integers, from its board description (zero and direction calibrated).
ServoLine servoLine(const BoardServo& servo);

/// A servo's line from its float configuration: boardServo(), then the integer line.
ServoLine servoLine(const ServoConfig& servo);

/// The pulses of a line's angle limits, lower first (a reversed pulse range swaps them).
inline void limitPulsesQ4(const ServoLine& line, uint16_t& low, uint16_t& high) {
  const bool rising = line.max_pulse_q4 >= line.min_pulse_q4;
  low = rising ? line.min_pulse_q4 : line.max_pulse_q4;
  high = rising ? line.max_pulse_q4 : line.min_pulse_q4;
}

/**
 * Pulse for a tendon pull, clamped to the servo's angle limits; limit tells what the clamp
 * did. A pull that lands within 1/16 us of a limit is at the limit, not past it.
 */
uint16_t pullToPulseQ4(const ServoLine& line, int32_t pull_um, uint8_t& limit);

/// Pulse width of an on-time in ticks.
float ticksToPulse_us(uint16_t ticks, uint32_t oscillator_hz, uint8_t prescale);

/// One servo's command: where it goes and whether a limit changed it.
struct ServoTarget {
  float angle_deg;    ///< clamped servo angle (of the pulse below)
  uint16_t pulse_q4;  ///< pulse in 1/16 us
  uint16_t ticks;     ///< PCA9685 on-time for that pulse
  uint8_t limit;      ///< LimitFlag
};

/// The whole robot's servo commands, indexed like the tendons.
struct ServoTargets {
  ServoTarget servo[kMaxSegments][kMaxTendons];
  uint8_t clamped_count;  ///< servos whose command a limit changed
};

/**
 * Turns tendon pulls into clamped servo targets and ticks for every tendon of the robot,
 * with the board's integer steps (pulls rounded to micrometres, servoLine, pullToPulseQ4).
 * @return the number of servos a limit clamped (also in out.clamped_count)
 */
uint8_t pullsToServoTargets(const RobotConfig& robot, const TendonPulls& pulls, ServoTargets& out);

/// Ticks for a servo at an angle, clamped to its limits first (float clamp, integer ticks).
uint16_t servoAngleToTicks(const ServoConfig& servo, const Pca9685Config& pca, float angle_deg,
                           uint8_t* limit);

/// Servo angle of an on-time in ticks (inverse of servoAngleToTicks without the clamp).
float ticksToServoAngle_deg(const ServoConfig& servo, const Pca9685Config& pca, uint16_t ticks);

}  // namespace endo

#endif  // ENDO_CORE_ACTUATION_H
