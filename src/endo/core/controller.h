/**
 * @file controller.h
 * @brief The robot's state machine: poses and raw servo commands in, smooth synchronized
 * PCA9685 writes out, every servo always inside its configured limits.
 *
 * States:
 *
 *     Relaxed --(any move)--> Moving --(arrived)--> Holding --(any move)--> Moving
 *        ^                      |  stop                ^                      |
 *        |                      +----------------------+                      |
 *        +--------------------------- relax / watchdog(relax) ----------------+
 *
 * - Relaxed: every channel fully off; the servos do not hold and the spine's ligaments spring
 *   it back straight, which pulls each horn back to where its tendon is just taut. That rest
 *   pose (every tendon servo at its zero, gripper open) is the known state a move from Relaxed
 *   starts from, slowly (kStartupSpeed_deg_per_s): this is how the robot avoids jumping at
 *   power-up, when nothing else about the servos is known.
 * - Moving: update() writes the interpolated position (motion_planner.h) once per
 *   kUpdatePeriod_ms, the PCA9685's 20 ms frame; nothing waits.
 * - Holding: the last targets stay on the outputs.
 *
 * Limits: a pose is mapped to tendon pulls (mapping.h) and then to servo angles, which the
 * core clamps into [min_angle_deg, max_angle_deg] and counts (lastClamped()). A raw servo,
 * pulse or gripper command outside the limits is refused with Status::kOutOfRange and changes
 * nothing. Interpolation runs between in-limit points, so no write is ever outside the limits.
 *
 * The robot description is a BoardConfig (board_config.h), read through a pointer that lives
 * in flash on AVR (progmem.h), in the board's integer units. What a pose needs of it is kept in
 * RAM: the mapping's geometry and one ServoLine per servo, recomputed at begin() and on every
 * calibration change, so a pose costs no copy of the robot. The integer calls (_cdeg, Q4,
 * FixedPose) compute without float; the float ones are conveniences for sketches, which pay
 * for the float library only when they use them.
 */
#ifndef ENDO_CORE_CONTROLLER_H
#define ENDO_CORE_CONTROLLER_H

#include <stdint.h>

#include "actuation.h"
#include "board_config.h"
#include "calibration.h"
#include "mapping.h"
#include "motion_planner.h"
#include "robot_config.h"

namespace endo {

/// Where the controller's PWM goes: the PCA9685 driver on the board, a recorder in tests.
class ServoBus {
 public:
  /**
   * Sets count consecutive channels from first_channel to pulses of ticks[i] on-time
   * (rising edge at tick 0). Returns false when the device did not acknowledge.
   */
  virtual bool writeTicks(uint8_t first_channel, const uint16_t* ticks, uint8_t count) = 0;
  /// Switches every channel fully off (servos unpowered). False on a bus error.
  virtual bool allOff() = 0;
  /// Sets the PWM prescaler (sleep, write, restart). False on a bus error.
  virtual bool setPrescale(uint8_t prescale) = 0;

 protected:
  ~ServoBus() {}
};

/// The controller's state.
enum class MotionState : uint8_t { kRelaxed = 0, kHolding, kMoving };

/// Why the commanded pose no longer describes the tendon servos (kKnown: it does).
enum class PoseUnknown : uint8_t {
  kKnown = 0,
  kRawMove,     ///< a raw servo, pulse or jog command moved a tendon servo
  kCalibration  ///< a zero or direction changed: the servos hold what the old ones made
};

/// Result of a controller call. Anything but kOk means nothing was changed.
enum class Status : uint8_t {
  kOk = 0,
  kOutOfRange,  ///< a value outside its limits
  kNoSuchSegment,
  kNoSuchServo,  ///< no servo on that channel
  kNoGripper,
  kBadRobot,  ///< the robot description is unusable (mapping refused it)
  kBusError   ///< the PCA9685 did not acknowledge (the command itself was applied)
};

/// What the watchdog does when the host goes silent.
enum class SafeAction : uint8_t { kHold = 0, kRelax };

/// What update() did, for the caller to report.
enum class Event : uint8_t { kNone = 0, kArrived, kWatchdog, kBusError };

/// Default speed limit of the fastest servo in a move, centidegrees per second (60 deg/s).
const uint32_t kDefaultMaxSpeed_cdeg_per_s = 6000;
/// Speed limit of the first move out of Relaxed (from the assumed rest pose): 20 deg/s.
const uint32_t kStartupSpeed_cdeg_per_s = 2000;
/// Lowest speed limit a move may be given: 0.1 deg/s.
const uint32_t kMinSpeed_cdeg_per_s = 10;
/// Interval between writes during a move: one PCA9685 frame at 50 Hz.
const uint8_t kUpdatePeriod_ms = 20;
/// Longest duration a move may be asked to take.
const uint32_t kMaxDuration_ms = 600000UL;

/// Servo index of the gripper (after every tendon servo) when the robot has one.
class Controller {
 public:
  /**
   * @param board_P robot description in the board's units (e.g. the kEndoBoard a generated
   *                header defines); on AVR it must be declared ENDO_PROGMEM (flash)
   * @param bus     PWM output
   * @param mapping initial tendon mapping
   */
  Controller(const BoardConfig* board_P, ServoBus& bus, Mapping mapping = Mapping::kPaper);

  /**
   * Starts Relaxed with the robot file's calibration: sets the PCA9685 prescaler and switches
   * every channel off. Returns kBusError when the board did not answer.
   */
  Status begin(uint32_t now_ms);

  /// Runs the motion and the watchdog; call from loop() as often as possible.
  Event update(uint32_t now_ms);

  // --- Motion -----------------------------------------------------------------------------

  /**
   * Moves to a whole pose in binary angles (fixed_point.h): theta2 in [0, max_bend] per
   * segment, theta1 any direction. Servo angles a limit clamps are counted in lastClamped().
   * The pose path: integers only, as the protocol parses it.
   */
  Status setPose(const FixedPose& pose, uint32_t now_ms);
  /**
   * Moves to a whole pose (theta2 in [0, max_bend_rad] per segment, theta1 any angle in
   * [-2 pi, 2 pi]), rounded to binary angles.
   */
  Status setPose(const Pose& pose, uint32_t now_ms);
  /// Moves one segment, keeping the others' commanded configuration.
  Status setSegment(uint8_t segment, float theta1_rad, float theta2_rad, uint32_t now_ms);
  /// Moves one servo (by PCA9685 channel) to an angle in 0.01 deg; refused outside its limits.
  Status setServoAngle_cdeg(uint8_t channel, int32_t angle_cdeg, uint32_t now_ms);
  /// Moves one servo (by PCA9685 channel) to an angle, rounded to 0.01 deg.
  Status setServoAngle(uint8_t channel, float angle_deg, uint32_t now_ms);
  /// Moves one servo to a pulse width in 1/16 us; refused outside the pulses of its limits.
  Status setServoPulseQ4(uint8_t channel, uint32_t pulse_q4, uint32_t now_ms);
  /// Moves one servo to a pulse width, rounded to 1/16 us.
  Status setServoPulse(uint8_t channel, float pulse_us, uint32_t now_ms);
  /// Moves the gripper to an angle in 0.01 deg; refused outside [open_deg, closed_deg].
  Status setGripper_cdeg(int32_t angle_cdeg, uint32_t now_ms);
  /// Moves the gripper, rounded to 0.01 deg.
  Status setGripper(float angle_deg, uint32_t now_ms);
  /// Stops every servo where it is now and holds there (written at once).
  Status stop(uint32_t now_ms);
  /// Switches every output off; the next move starts from the rest pose.
  Status relax();

  // --- Settings ---------------------------------------------------------------------------

  void setMapping(Mapping mapping) { mapping_ = mapping; }
  Mapping mapping() const { return mapping_; }
  /**
   * Speed limit of the fastest servo in 0.01 deg/s, [kMinSpeed_cdeg_per_s, the slowest
   * servo's no-load speed]; later moves only.
   */
  Status setMaxSpeed_cdeg_per_s(uint32_t cdeg_per_s);
  uint32_t maxSpeed_cdeg_per_s() const { return max_speed_cdeg_per_s_; }
  /// Speed limit in deg/s, rounded to 0.01 deg/s.
  Status setMaxSpeed(float deg_per_s);
  float maxSpeed() const { return static_cast<float>(max_speed_cdeg_per_s_) / 100.0f; }
  /// Minimum duration of later moves, 0..kMaxDuration_ms (0: as fast as the speed allows).
  Status setDuration(uint32_t duration_ms);
  uint32_t duration() const { return duration_ms_; }

  /// Replaces the calibration after checking it against the robot; re-times the outputs.
  Status setCalibration(const Calibration& calibration, uint32_t now_ms);
  const Calibration& calibration() const { return calibration_; }
  /**
   * Reads and checks a calibration record against this robot (calibration.h); out holds the
   * robot file's values when it fails. The robot copy it needs is gone when it returns, so a
   * following setCalibration() does not stack a second one on the Uno's 2 KB.
   */
  CalibrationStatus readCalibration(const ByteStore& store, uint16_t base, Calibration& out) const;
  /// The gripper's open (or closed) position, 0.01 deg.
  int32_t gripperPosition_cdeg(bool open) const;
  /// The robot file's calibration (what begin() starts with).
  void defaultCalibration(Calibration& out) const;

  /// Enables the watchdog (timeout_ms > 0) or disables it (0).
  void setWatchdog(uint32_t timeout_ms, SafeAction action, uint32_t now_ms);
  /// Tells the watchdog the host is alive (any received line).
  void feedWatchdog(uint32_t now_ms);
  uint32_t watchdogTimeout() const { return watchdog_timeout_ms_; }
  SafeAction watchdogAction() const { return watchdog_action_; }
  /// True from a watchdog timeout until the next feed.
  bool watchdogTripped() const { return watchdog_tripped_; }

  // --- Read-back --------------------------------------------------------------------------

  MotionState state() const { return state_; }
  /// The last commanded pose in binary angles; meaningful when poseKnown().
  const FixedPose& pose() const { return pose_; }
  /// The last commanded pose in radians (theta1 in [0, 2 pi)).
  Pose poseRadians() const;
  /// False after a raw servo command or a calibration change moved away from pose().
  bool poseKnown() const { return pose_unknown_ == PoseUnknown::kKnown; }
  /// Why poseKnown() is false (kKnown when it is true).
  PoseUnknown poseUnknownReason() const { return pose_unknown_; }
  /// Servos clamped by the last pose or segment command.
  uint8_t lastClamped() const { return last_clamped_; }
  /// Duration of the current or last move.
  uint32_t moveDuration() const { return planner_.duration_ms(); }
  /// Milliseconds left in the current move (0 when holding or relaxed).
  uint32_t remaining_ms(uint32_t now_ms) const {
    return state_ == MotionState::kMoving ? planner_.remaining_ms(now_ms) : 0;
  }
  /// Bus errors since begin() (saturates at 255).
  uint8_t busErrors() const { return bus_errors_; }

  uint8_t segmentCount() const { return segment_count_; }
  /// Tendon servos plus the gripper.
  uint8_t servoCount() const { return servo_count_; }
  uint8_t tendonServoCount() const { return calibration_.servo_count; }
  bool hasGripper() const { return servo_count_ > calibration_.servo_count; }
  /// Servo index of a PCA9685 channel; false when no servo uses it.
  bool servoIndex(uint8_t channel, uint8_t& index) const;
  /// A servo's calibrated description (the gripper as a servo limited to open..closed).
  void boardServo(uint8_t index, BoardServo& out) const;
  /// Backbone length of a segment, um (0 for no such segment).
  uint32_t segmentLength_um(uint8_t segment) const;
  /// A servo's present commanded angle (interpolated during a move), 0.01 deg.
  int32_t servoAngle_cdeg(uint8_t index, uint32_t now_ms) const;
  /// A servo's target angle, 0.01 deg (an angle typed with two decimals comes back exact).
  int32_t servoTarget_cdeg(uint8_t index) const;
  /// servoAngle_cdeg in degrees.
  float servoAngle_deg(uint8_t index, uint32_t now_ms) const;
  /// servoTarget_cdeg in degrees.
  float servoTarget_deg(uint8_t index) const;
  /// A servo's present on-time ticks.
  uint16_t servoTicks(uint8_t index, uint32_t now_ms) const;
  /// A servo's present pulse in 1/16 us.
  uint16_t servoPulseQ4(uint8_t index, uint32_t now_ms) const;
  /// Prescale in use.
  uint8_t prescale() const { return prescale_; }
  /// Largest theta2 of a segment, radians.
  float maxBend_rad(uint8_t segment) const { return radiansFromBinary(maxBend(segment)); }
  /// Largest theta2 of a segment in binary angles (0 for no such segment).
  int32_t maxBend(uint8_t segment) const {
    return segment < segment_count_ ? geometry_.segments[segment].max_bend : 0;
  }

 private:
  Status planPose(const FixedPose& pose, uint32_t now_ms);
  void beginMove(uint32_t now_ms);
  void startMove(uint32_t now_ms);
  bool write(uint32_t progress_q16);
  void updateLines();
  Status moveServo(uint8_t index, uint16_t pulse_q4, uint32_t now_ms);
  int32_t pulseToAngle_cdeg(uint8_t index, uint16_t pulse_q4) const;
  void placeAtRest();

  const BoardConfig* board_P_;
  ServoBus& bus_;
  Calibration calibration_;
  RobotGeometry geometry_;
  ServoLine lines_[kMaxServos];
  int32_t ticks_per_pulse_q4_q32_;
  MotionPlanner planner_;
  FixedPose pose_;
  Mapping mapping_;
  MotionState state_;
  PoseUnknown pose_unknown_;
  bool write_pending_;
  bool from_rest_;
  bool watchdog_tripped_;
  SafeAction watchdog_action_;
  uint8_t segment_count_;
  uint8_t servo_count_;
  uint8_t last_clamped_;
  uint8_t bus_errors_;
  uint8_t prescale_;
  uint32_t max_speed_cdeg_per_s_;
  uint32_t servo_speed_cdeg_per_s_;
  uint32_t duration_ms_;
  uint32_t last_write_ms_;
  uint32_t watchdog_timeout_ms_;
  uint32_t last_feed_ms_;
};

/// Reason text in program memory for a Status ("out of range", ...).
const char* statusText_P(Status status);

}  // namespace endo

#endif  // ENDO_CORE_CONTROLLER_H
