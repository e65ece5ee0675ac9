/**
 * @file robot_config.h
 * @brief The robot's parameters as the portable core sees them.
 *
 * Portable: compiles with avr-g++ 5.4 (-std=gnu++11, no heap, no STL, no exceptions) and with
 * the host compiler. The host reads a robot description file (robots/endo.toml) into this
 * struct; the firmware gets it from a header that `endo firmware-config` generates from the
 * same file, so the numbers exist once.
 *
 * Units are in the names: _mm, _deg, _rad, _us, _hz.
 */
#ifndef ENDO_CORE_ROBOT_CONFIG_H
#define ENDO_CORE_ROBOT_CONFIG_H

#include <stdint.h>

#include "angles.h"

/// Largest number of segments a RobotConfig can hold (the host supports 1-6). The Uno's 2 KB
/// of RAM only fits the default ENDO's 3 segments of 4 tendons; define both before including
/// to build the firmware for a larger robot.
#ifndef ENDO_MAX_SEGMENTS
#if defined(__AVR__)
#define ENDO_MAX_SEGMENTS 3
#else
#define ENDO_MAX_SEGMENTS 6
#endif
#endif
/// Largest number of tendons per segment (the host supports 3-8).
#ifndef ENDO_MAX_TENDONS
#if defined(__AVR__)
#define ENDO_MAX_TENDONS 4
#else
#define ENDO_MAX_TENDONS 8
#endif
#endif

namespace endo {

/// Capacity of the arrays below; a firmware build may lower both to save RAM.
const uint8_t kMaxSegments = ENDO_MAX_SEGMENTS;
const uint8_t kMaxTendons = ENDO_MAX_TENDONS;
const uint8_t kMinTendons = 3;
/// Largest tendon radial offset the integer mappings hold (TendonGeometry: uint16 micrometres).
const float kMaxTendonOffset_mm = 65.535f;
/// Largest max_bend_rad a segment may have: the mappings take bends up to a half turn.
const float kMaxBend_rad = kPiF;
/// Marks an unused channel (e.g. no gripper).
const uint8_t kNoChannel = 0xFF;

/**
 * One hobby servo with a pulley on its horn, pulling one tendon.
 *
 * The servo angle a (deg) runs over [0, range_deg] and maps linearly onto the pulse width
 * [min_pulse_us, max_pulse_us]. A tendon pull p (mm, positive = tendon shortened) is made by
 * a = zero_deg + direction * (p / pulley_radius_mm) in degrees. Commands are clamped to
 * [min_angle_deg, max_angle_deg]; a clamp is always reported, never silent.
 */
struct ServoConfig {
  uint8_t channel;         ///< PCA9685 output 0..15
  int8_t direction;        ///< +1: increasing angle pulls the tendon in; -1: reversed horn
  uint16_t min_pulse_us;   ///< pulse at angle 0
  uint16_t max_pulse_us;   ///< pulse at angle range_deg
  float range_deg;         ///< angle swept between min_pulse_us and max_pulse_us
  float zero_deg;          ///< servo angle at which the tendon is just taut (calibration)
  float min_angle_deg;     ///< lowest angle a command may reach
  float max_angle_deg;     ///< highest angle a command may reach
  float pulley_radius_mm;  ///< effective radius the tendon winds on
  float speed_deg_per_s;   ///< no-load speed, for motion planning
};

/// One tendon: where it passes through every disc it crosses, and the servo that pulls it.
struct TendonConfig {
  float angle_rad;  ///< angle about the spine axis, from base +X towards +Y
  float offset_mm;  ///< radial distance of the tendon hole from the spine axis
  ServoConfig servo;
};

/// One segment: a stack of discs bent by its own tendons, which end at its last disc.
struct SegmentConfig {
  uint8_t disc_count;    ///< discs in the segment (ENDO: 5); one gap below each disc
  uint8_t tendon_count;  ///< tendons ending at this segment (ENDO: 4)
  float gap_mm;          ///< free ligament length between two discs at rest (paper's L)
  float disc_height_mm;  ///< rigid disc thickness
  float max_bend_rad;    ///< largest theta2 the segment is designed for (sets eq. 1)
  TendonConfig tendons[kMaxTendons];  ///< sorted by angle_rad, increasing
};

/// PCA9685 16-channel PWM board.
struct Pca9685Config {
  uint8_t i2c_address;     ///< 7-bit address (default 0x40)
  uint32_t oscillator_hz;  ///< internal oscillator, nominal 25 MHz, real chips 23-27 MHz
  float frame_hz;          ///< PWM frame rate (servos: 50 Hz)
};

/// A gripper driven by one more servo (angle in degrees, open and closed positions).
struct GripperConfig {
  uint8_t channel;  ///< kNoChannel when the robot has no gripper
  uint16_t min_pulse_us;
  uint16_t max_pulse_us;
  float range_deg;
  float open_deg;
  float closed_deg;
};

/// Everything the portable core needs to turn a pose into PCA9685 ticks.
struct RobotConfig {
  uint8_t segment_count;  ///< 1..kMaxSegments, index 0 nearest the base
  SegmentConfig segments[kMaxSegments];
  Pca9685Config pca9685;
  GripperConfig gripper;
};

/// A configuration: per segment the bending direction theta1 and bending angle theta2.
struct Pose {
  float theta1_rad[kMaxSegments];  ///< direction of bending in the base X-Y plane
  float theta2_rad[kMaxSegments];  ///< total bending angle of the segment (>= 0)
};

/// Tendon displacement per tendon, mm; positive shortens (pulls) the tendon.
struct TendonPulls {
  float pull_mm[kMaxSegments][kMaxTendons];
};

/// Returns a pose with every segment straight.
Pose straightPose();

/// Number of gaps that bend in a segment: one below each disc.
inline uint8_t gapCount(const SegmentConfig& segment) { return segment.disc_count; }

/// Arc length of a segment's backbone: a gap and a disc per disc.
inline float segmentLength_mm(const SegmentConfig& segment) {
  return static_cast<float>(segment.disc_count) * (segment.gap_mm + segment.disc_height_mm);
}

}  // namespace endo

#endif  // ENDO_CORE_ROBOT_CONFIG_H
