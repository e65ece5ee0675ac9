/**
 * @file motion_planner.h
 * @brief Smooth, synchronized servo moves: every servo of a move arrives at the same time.
 *
 * A move takes every servo from where it is now to its target along the same time profile
 * s(u) = 3u^2 - 2u^3 (u = elapsed / duration, smoothstep): it starts and ends at zero speed,
 * so the tendons are not jerked, and because all servos share s(u) the robot passes through
 * a straight line in servo space and every servo arrives together.
 *
 * The peak speed of smoothstep is 1.5 times the mean, so a move whose largest servo travel is
 * d degrees lasts at least 1.5 d / v_max (moveDuration_ms; the controller turns each servo's
 * travel in pulses into degrees): no servo ever exceeds the speed limit. An optional duration
 * makes the move slower, never faster.
 *
 * Time is passed in (milliseconds, as from millis()); nothing here waits. Wrap-around of the
 * 32-bit millisecond counter (49.7 days) is handled by unsigned subtraction.
 */
#ifndef ENDO_CORE_MOTION_PLANNER_H
#define ENDO_CORE_MOTION_PLANNER_H

#include <stdint.h>

#include "robot_config.h"

namespace endo {

/// Most servos one controller drives: every tendon plus the gripper.
const uint8_t kMaxServos = kMaxSegments * kMaxTendons + 1;

/// Progress of a move in Q16: 65536 = arrived.
const uint32_t kProgressDone = 65536UL;

/**
 * Interpolates up to kMaxServos servo positions together. Positions are pulses in 1/16 us
 * (actuation.h): the unit the servo obeys, so the path between two in-limit points stays in
 * the limits, and the controller turns them into ticks with one integer product per write.
 */
class MotionPlanner {
 public:
  MotionPlanner();

  /// Places servo i at a position with no motion (power-up, relax).
  void place(uint8_t i, uint16_t pulse_q4);

  /**
   * Ends the current move where it is at now_ms: every servo's start and target become its
   * present position. Call before setting new targets so a move starts from where the
   * servos really are.
   */
  void freeze(uint32_t now_ms);

  /**
   * Ends the current move where it is at now_ms but keeps every servo's target: each starts
   * from its present position towards where it was going. Call before changing some targets
   * so a move under way goes on for the servos it does not touch.
   */
  void restart(uint32_t now_ms);

  /// Sets the target of servo i for the next start(); call after freeze() or restart().
  void setTarget(uint8_t i, uint16_t pulse_q4);

  /// Distance servo i has to go in the move being set up (1/16 us).
  uint16_t travel(uint8_t i) const;

  /**
   * Starts the move towards the targets set since freeze().
   * @param now_ms      start time
   * @param duration_ms how long the move takes (moveDuration_ms); 0: arrive at once
   */
  void start(uint32_t now_ms, uint32_t duration_ms);

  /// Smoothstep progress at now_ms, Q16 (0..kProgressDone).
  uint32_t progress(uint32_t now_ms) const;

  /// True while a move started and has not reached its end at now_ms.
  bool moving(uint32_t now_ms) const;

  /// Milliseconds left in the current move at now_ms (0 when arrived).
  uint32_t remaining_ms(uint32_t now_ms) const;

  /// Servo i's pulse at progress s (Q16).
  uint16_t pulse(uint8_t i, uint32_t s) const;

  /// Servo i's target pulse.
  uint16_t target(uint8_t i) const { return target_q4_[i]; }

  /// Duration of the current (or last) move.
  uint32_t duration_ms() const { return duration_ms_; }

 private:
  uint16_t start_q4_[kMaxServos];
  uint16_t target_q4_[kMaxServos];
  uint32_t start_ms_;
  uint32_t duration_ms_;
};

/// Smoothstep 3u^2 - 2u^3 in Q16 of u in Q16 (u >= 65536 gives 65536), rounded to nearest.
uint32_t smoothstepQ16(uint32_t u);

/**
 * Duration of a move whose fastest servo turns travel_deg_q20 / 2^20 degrees: smoothstep
 * peaks at 1.5 times its mean speed, so it lasts at least 1.5 travel / max_speed (truncated,
 * +1 ms so that a tiny move never lasts 0 ms), and at least min_duration_ms. 0 when nothing
 * moves. Speed in centidegrees per second.
 */
uint32_t moveDuration_ms(uint32_t travel_deg_q20, uint32_t max_speed_cdeg_per_s,
                         uint32_t min_duration_ms);

}  // namespace endo

#endif  // ENDO_CORE_MOTION_PLANNER_H
