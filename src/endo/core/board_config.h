/**
 * @file board_config.h
 * @brief The robot as the firmware runs it: the robot description in the integer units of the
 * board's arithmetic (binary angles, micrometres, 0.01 deg, 1/16 us).
 *
 * The ATmega328P has no FPU and its float library costs about 1.5 KB of flash before any
 * call site; the board's description is therefore converted once, on the host, from the same
 * RobotConfig the host tools use: `endo firmware-config` writes both into the generated header
 * (src/endo/firmware/default_robot.h for the default ENDO), and boardConfig() below is the one
 * conversion, so the numbers still exist once, in the robot file. The host runs the same
 * conversion before its own predictions (servoLine() of a ServoConfig), so the board and the
 * host agree pulse for pulse.
 *
 * Portable: compiles with avr-g++ 5.4 (-std=gnu++11) and with the host compiler; an aggregate,
 * so a generated header can initialise it in flash.
 */
#ifndef ENDO_CORE_BOARD_CONFIG_H
#define ENDO_CORE_BOARD_CONFIG_H

#include <stdint.h>

#include "actuation.h"
#include "mapping.h"
#include "motion_planner.h"
#include "robot_config.h"

namespace endo {

/// Everything the controller needs, in the board's integer units.
struct BoardConfig {
  RobotGeometry geometry;  ///< the mappings' view of the spine and its tendons
  /// Backbone length per segment (discs and gaps), for sketches that check the spine's shape.
  uint32_t segment_length_um[kMaxSegments];
  uint8_t tendon_servo_count;  ///< servos[0..tendon_servo_count) pull tendons, segment order
  uint8_t servo_count;         ///< plus one for the gripper when the robot has one
  /// The servos; the gripper's (last) has its open..closed as limits, open as its zero.
  BoardServo servos[kMaxServos];
  uint16_t gripper_open_cdeg;    ///< gripper's open position (0 without a gripper)
  uint16_t gripper_closed_cdeg;  ///< gripper's closed position
  uint8_t i2c_address;           ///< PCA9685 7-bit address
  uint32_t oscillator_hz;        ///< PCA9685 oscillator (the calibration's default)
  uint32_t frame_centihz;        ///< PWM frame rate, 0.01 Hz (servos: 5000)
  /// Slowest tendon servo's no-load speed, 0.01 deg/s: no move asks a servo for more.
  uint32_t servo_speed_cdeg_per_s;
};

/// The speed limit of a robot whose servos name no no-load speed: 10^6 deg/s (no limit).
const uint32_t kNoServoSpeed_cdeg_per_s = 100000000UL;

/**
 * Converts a robot description to the board's units (float arithmetic, once). Returns
 * kBadGeometry (or the mapping's status) when the robot does not fit them: a servo's angles
 * outside [0, 360] deg or a range outside (0, 360] deg (robot files allow no other), pulses
 * past 4095 us, a gripper whose positions are not within its range, or more servos than
 * kMaxServos.
 */
MappingStatus boardConfig(const RobotConfig& robot, BoardConfig& out);

}  // namespace endo

#endif  // ENDO_CORE_BOARD_CONFIG_H
