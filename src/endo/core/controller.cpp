#include "controller.h"

#include <math.h>
#include <string.h>

#include "progmem.h"

namespace endo {

namespace {
const float kTwoPi = 6.28318530717959f;
// Largest theta2 a pose may ask before the per-segment check in binary angles (a bend past
// pi is never valid; the check keeps the conversion to integers in range, NaN out).
const float kMaxTheta2_rad = 3.1416f;
// A bend may exceed max_bend by one binary-angle unit (9.6e-5 rad): parsing 90.0 deg may land
// a hair above pi/2.
const int32_t kBendTolerance = 1;

const char kTxtOk[] ENDO_PROGMEM = "ok";
const char kTxtRange[] ENDO_PROGMEM = "out of range";
const char kTxtSegment[] ENDO_PROGMEM = "no such segment";
const char kTxtServo[] ENDO_PROGMEM = "no such servo";
const char kTxtGripper[] ENDO_PROGMEM = "no gripper";
const char kTxtRobot[] ENDO_PROGMEM = "bad robot description";
const char kTxtBus[] ENDO_PROGMEM = "i2c error";

bool within(float x, float lo, float hi) { return x >= lo && x <= hi; }  // false for NaN
}  // namespace

// In enum order, in flash: a switch would become a lookup table in RAM on AVR.
const char* const kStatusTexts[] ENDO_PROGMEM = {kTxtOk,      kTxtRange, kTxtSegment, kTxtServo,
                                                 kTxtGripper, kTxtRobot, kTxtBus};

const char* statusText_P(Status status) {
  const uint8_t i = static_cast<uint8_t>(status);
  if (i >= sizeof kStatusTexts / sizeof kStatusTexts[0]) return kTxtRange;
  return readProgmemPointer(&kStatusTexts[i]);
}

Controller::Controller(const RobotConfig* robot_P, ServoBus& bus, Mapping mapping)
    : robot_P_(robot_P),
      bus_(bus),
      calibration_(),
      geometry_(),
      lines_(),
      ticks_per_pulse_q4_q32_(0),
      pose_(),
      mapping_(mapping),
      state_(MotionState::kRelaxed),
      pose_known_(true),
      write_pending_(false),
      from_rest_(true),
      watchdog_tripped_(false),
      watchdog_action_(SafeAction::kHold),
      segment_count_(0),
      servo_count_(0),
      last_clamped_(0),
      bus_errors_(0),
      prescale_(0),
      max_speed_deg_per_s_(kDefaultMaxSpeed_deg_per_s),
      servo_speed_deg_per_s_(kDefaultMaxSpeed_deg_per_s),
      duration_ms_(0),
      last_write_ms_(0),
      watchdog_timeout_ms_(0),
      last_feed_ms_(0) {}

ENDO_NOINLINE Status Controller::begin(uint32_t now_ms) {
  RobotConfig robot;
  copyFromProgmem(&robot, robot_P_, sizeof robot);
  if (robotGeometry(robot, geometry_) != MappingStatus::kOk) return Status::kBadRobot;
  segment_count_ = robot.segment_count;
  calibrationDefaults(robot, calibration_);
  servo_count_ = calibration_.servo_count;
  if (robot.gripper.channel != kNoChannel && servo_count_ < kMaxServos) ++servo_count_;
  // The planner never asks a servo for more than the slowest one's no-load speed.
  servo_speed_deg_per_s_ = 1e6f;
  for (uint8_t i = 0; i < robot.segment_count; ++i) {
    for (uint8_t k = 0; k < robot.segments[i].tendon_count; ++k) {
      const float v = robot.segments[i].tendons[k].servo.speed_deg_per_s;
      if (v > 0.0f && v < servo_speed_deg_per_s_) servo_speed_deg_per_s_ = v;
    }
  }
  if (max_speed_deg_per_s_ > servo_speed_deg_per_s_) max_speed_deg_per_s_ = servo_speed_deg_per_s_;
  prescale_ = pca9685Prescale(calibration_.oscillator_hz, robot.pca9685.frame_hz);
  updateLines();
  pose_ = FixedPose();
  pose_known_ = true;
  last_feed_ms_ = now_ms;
  // Outputs off first, then the prescaler: the board never drives a pulse we did not choose.
  const bool off = bus_.allOff();
  const bool timed = bus_.setPrescale(prescale_);
  state_ = MotionState::kRelaxed;
  placeAtRest();
  if (!off || !timed) {
    if (bus_errors_ < 255) ++bus_errors_;
    return Status::kBusError;
  }
  return Status::kOk;
}

void Controller::updateLines() {
  for (uint8_t s = 0; s < servo_count_; ++s) {
    ServoConfig servo;
    servoConfig(s, servo);
    lines_[s] = servoLine(servo);
  }
  ticks_per_pulse_q4_q32_ = ticksPerPulseQ4_q32(calibration_.oscillator_hz, prescale_);
}

float Controller::pulseToAngle_deg(uint8_t index, uint16_t pulse_q4) const {
  ServoConfig servo;
  servoConfig(index, servo);
  const float angle = pulseQ4ToServoAngle_deg(servo, pulse_q4);
  // To 0.01 deg, the protocol's precision: a pulse step (1/16 us) is 0.006 deg on ENDO's
  // servos, so an angle typed with two decimals comes back exactly as typed (a zero taken
  // from it in calibration too), and one from a pose is off by at most 0.005 deg.
  return floorf(angle * 100.0f + 0.5f) / 100.0f;
}

void Controller::placeAtRest() {
  for (uint8_t s = 0; s < servo_count_; ++s) planner_.place(s, lines_[s].zero_pulse_q4);
  from_rest_ = true;
}

bool Controller::servoIndex(uint8_t channel, uint8_t& index) const {
  // The lines keep each servo's channel: no ServoConfig copied from flash per servo.
  for (uint8_t s = 0; s < servo_count_; ++s) {
    if (lines_[s].channel == channel) {
      index = s;
      return true;
    }
  }
  return false;
}

void Controller::servoConfig(uint8_t index, ServoConfig& out) const {
  uint8_t s = 0;
  for (uint8_t i = 0; i < segment_count_; ++i) {
    uint8_t n;
    copyFromProgmem(&n, &robot_P_->segments[i].tendon_count, 1);
    if (index < s + n) {
      copyFromProgmem(&out, &robot_P_->segments[i].tendons[index - s].servo, sizeof out);
      out.zero_deg = calibration_.zero_deg[index];
      out.direction = calibration_.direction[index];
      return;
    }
    s = static_cast<uint8_t>(s + n);
  }
  // The gripper, seen as a servo whose limits are its open and closed positions.
  GripperConfig g;
  copyFromProgmem(&g, &robot_P_->gripper, sizeof g);
  out.channel = g.channel;
  out.direction = 1;
  out.min_pulse_us = g.min_pulse_us;
  out.max_pulse_us = g.max_pulse_us;
  out.range_deg = g.range_deg;
  out.zero_deg = g.open_deg;
  out.min_angle_deg = g.open_deg < g.closed_deg ? g.open_deg : g.closed_deg;
  out.max_angle_deg = g.open_deg < g.closed_deg ? g.closed_deg : g.open_deg;
  out.pulley_radius_mm = 1.0f;
  out.speed_deg_per_s = servo_speed_deg_per_s_;
}

void Controller::loadRobot(RobotConfig& out) const {
  copyFromProgmem(&out, robot_P_, sizeof out);
  applyCalibration(calibration_, out);
}

float Controller::maxBend_rad(uint8_t segment) const {
  float bend = 0.0f;
  if (segment < segment_count_)
    copyFromProgmem(&bend, &robot_P_->segments[segment].max_bend_rad, sizeof bend);
  return bend;
}

void Controller::beginMove(uint32_t now_ms) {
  planner_.freeze(now_ms);
  if (state_ == MotionState::kRelaxed) {
    // Energise at the rest pose first (the planner holds it since relax or begin), so the
    // move below starts from where the servos are assumed to be, not from a jump.
    write(kProgressDone);
  }
}

void Controller::startMove(uint32_t now_ms) {
  float speed = max_speed_deg_per_s_;
  if (from_rest_ && speed > kStartupSpeed_deg_per_s) speed = kStartupSpeed_deg_per_s;
  from_rest_ = false;
  // The fastest servo's travel in degrees sets the duration (integer until the last step).
  uint32_t largest_q20 = 0;
  for (uint8_t s = 0; s < servo_count_; ++s) {
    const uint32_t travel_q20 =
        static_cast<uint32_t>(planner_.travel(s)) * lines_[s].deg_per_pulse_q4_q20;
    if (travel_q20 > largest_q20) largest_q20 = travel_q20;
  }
  const uint32_t d =
      moveDuration_ms(static_cast<float>(largest_q20) * (1.0f / 1048576.0f), speed, duration_ms_);
  planner_.start(now_ms, d);
  state_ = d > 0 ? MotionState::kMoving : MotionState::kHolding;
  write_pending_ = true;
  last_write_ms_ = now_ms;
}

Status Controller::planPose(const FixedPose& pose, uint32_t now_ms) {
  for (uint8_t i = 0; i < segment_count_; ++i) {
    if (pose.theta2[i] < 0 ||
        pose.theta2[i] > static_cast<int32_t>(geometry_.segments[i].max_bend) + kBendTolerance) {
      return Status::kOutOfRange;
    }
  }
  TendonPullsUm pulls;
  if (tendonPulls(mapping_, geometry_, pose, pulls) != MappingStatus::kOk) return Status::kBadRobot;
  planner_.freeze(now_ms);
  uint8_t clamped = 0;
  uint8_t s = 0;
  for (uint8_t i = 0; i < segment_count_; ++i) {
    for (uint8_t k = 0; k < geometry_.segments[i].tendon_count; ++k, ++s) {
      uint8_t limit;
      planner_.setTarget(s, pullToPulseQ4(lines_[s], pulls.pull_um[i][k], limit));
      if (limit != kWithinLimits) ++clamped;
    }
  }
  last_clamped_ = clamped;
  return Status::kOk;
}

Status Controller::setPose(const FixedPose& pose, uint32_t now_ms) {
  const bool relaxed = state_ == MotionState::kRelaxed;
  const Status status = planPose(pose, now_ms);
  if (status != Status::kOk) return status;
  // From Relaxed, energise at the rest pose (the move's start) before moving.
  if (relaxed) write(0);
  for (uint8_t i = 0; i < kMaxSegments; ++i) {
    pose_.theta1[i] = i < segment_count_ ? pose.theta1[i] : 0;
    pose_.theta2[i] = i < segment_count_ ? pose.theta2[i] : 0;
  }
  pose_known_ = true;
  startMove(now_ms);
  return Status::kOk;
}

Status Controller::setPose(const Pose& pose, uint32_t now_ms) {
  for (uint8_t i = 0; i < segment_count_; ++i) {
    // Float checks first: they keep the conversion in range and refuse NaN.
    if (!within(pose.theta1_rad[i], -kTwoPi, kTwoPi) ||
        !within(pose.theta2_rad[i], 0.0f, kMaxTheta2_rad)) {
      return Status::kOutOfRange;
    }
  }
  FixedPose fixed = fixedPose(pose);
  for (uint8_t i = segment_count_; i < kMaxSegments; ++i) {
    fixed.theta1[i] = 0;
    fixed.theta2[i] = 0;
  }
  return setPose(fixed, now_ms);
}

Status Controller::setSegment(uint8_t segment, float theta1_rad, float theta2_rad,
                              uint32_t now_ms) {
  if (segment >= segment_count_) return Status::kNoSuchSegment;
  // After raw servo moves the other segments have no configuration to keep; use straight.
  Pose pose = pose_known_ ? poseRadians() : straightPose();
  pose.theta1_rad[segment] = theta1_rad;
  pose.theta2_rad[segment] = theta2_rad;
  return setPose(pose, now_ms);
}

Pose Controller::poseRadians() const {
  Pose pose = straightPose();
  for (uint8_t i = 0; i < segment_count_; ++i) {
    pose.theta1_rad[i] = radiansFromBinary(pose_.theta1[i]);
    pose.theta2_rad[i] = radiansFromBinary(pose_.theta2[i]);
  }
  return pose;
}

Status Controller::setServoAngle(uint8_t channel, float angle_deg, uint32_t now_ms) {
  uint8_t s;
  if (!servoIndex(channel, s)) return Status::kNoSuchServo;
  ServoConfig servo;
  servoConfig(s, servo);
  if (!within(angle_deg, servo.min_angle_deg, servo.max_angle_deg)) return Status::kOutOfRange;
  beginMove(now_ms);
  planner_.setTarget(s, servoAngleToPulseQ4(servo, angle_deg));
  if (s < calibration_.servo_count) pose_known_ = false;
  last_clamped_ = 0;  // a raw command is refused, never clamped
  startMove(now_ms);
  return Status::kOk;
}

Status Controller::setServoPulse(uint8_t channel, float pulse_us, uint32_t now_ms) {
  uint8_t s;
  if (!servoIndex(channel, s)) return Status::kNoSuchServo;
  ServoConfig servo;
  servoConfig(s, servo);
  if (!within(pulse_us, 0.0f, 5000.0f)) return Status::kOutOfRange;
  return setServoAngle(channel, pulseToServoAngle_deg(servo, pulse_us), now_ms);
}

Status Controller::setGripper(float angle_deg, uint32_t now_ms) {
  if (!hasGripper()) return Status::kNoGripper;
  ServoConfig servo;
  servoConfig(calibration_.servo_count, servo);
  return setServoAngle(servo.channel, angle_deg, now_ms);
}

Status Controller::stop(uint32_t now_ms) {
  if (state_ == MotionState::kRelaxed) return Status::kOk;  // nothing is driven
  planner_.freeze(now_ms);
  state_ = MotionState::kHolding;
  write_pending_ = false;
  last_write_ms_ = now_ms;
  return write(kProgressDone) ? Status::kOk : Status::kBusError;
}

Status Controller::relax() {
  const bool ok = bus_.allOff();
  if (!ok && bus_errors_ < 255) ++bus_errors_;
  state_ = MotionState::kRelaxed;
  write_pending_ = false;
  placeAtRest();
  return ok ? Status::kOk : Status::kBusError;
}

Status Controller::setMaxSpeed(float deg_per_s) {
  if (!within(deg_per_s, 0.1f, servo_speed_deg_per_s_)) return Status::kOutOfRange;
  max_speed_deg_per_s_ = deg_per_s;
  return Status::kOk;
}

Status Controller::setDuration(uint32_t duration_ms) {
  if (duration_ms > kMaxDuration_ms) return Status::kOutOfRange;
  duration_ms_ = duration_ms;
  return Status::kOk;
}

ENDO_NOINLINE Status Controller::setCalibration(const Calibration& calibration, uint32_t now_ms) {
  {
    RobotConfig robot;
    copyFromProgmem(&robot, robot_P_, sizeof robot);
    if (checkCalibration(calibration, robot) != CalibrationStatus::kOk) return Status::kOutOfRange;
  }
  float frame_hz;
  copyFromProgmem(&frame_hz, &robot_P_->pca9685.frame_hz, sizeof frame_hz);
  bool zeros_changed = false;
  for (uint8_t s = 0; s < kMaxCalibratedServos; ++s) {
    if (calibration.zero_deg[s] != calibration_.zero_deg[s] ||
        calibration.direction[s] != calibration_.direction[s]) {
      zeros_changed = true;
    }
  }
  calibration_ = calibration;
  if (zeros_changed) pose_known_ = false;
  const uint8_t prescale = pca9685Prescale(calibration_.oscillator_hz, frame_hz);
  bool ok = true;
  if (prescale != prescale_) {
    prescale_ = prescale;
    ok = bus_.setPrescale(prescale_);
  }
  // The same pulses (angles), re-timed in ticks for the (possibly) new oscillator; the new
  // zeros and directions change where later pulls go.
  updateLines();
  planner_.freeze(now_ms);
  if (state_ == MotionState::kRelaxed) {
    placeAtRest();  // the rest pose follows the new zeros
  } else {
    state_ = MotionState::kHolding;
    ok = write(kProgressDone) && ok;
  }
  if (!ok) {
    if (bus_errors_ < 255) ++bus_errors_;
    return Status::kBusError;
  }
  return Status::kOk;
}

ENDO_NOINLINE CalibrationStatus Controller::readCalibration(const ByteStore& store, uint16_t base,
                                                            Calibration& out) const {
  RobotConfig robot;
  loadRobot(robot);
  return loadCalibration(store, base, robot, out);
}

void Controller::gripperConfig(GripperConfig& out) const {
  copyFromProgmem(&out, &robot_P_->gripper, sizeof out);
}

ENDO_NOINLINE void Controller::defaultCalibration(Calibration& out) const {
  RobotConfig robot;
  copyFromProgmem(&robot, robot_P_, sizeof robot);
  calibrationDefaults(robot, out);
}

void Controller::setWatchdog(uint32_t timeout_ms, SafeAction action, uint32_t now_ms) {
  watchdog_timeout_ms_ = timeout_ms;
  watchdog_action_ = action;
  watchdog_tripped_ = false;
  last_feed_ms_ = now_ms;
}

void Controller::feedWatchdog(uint32_t now_ms) {
  last_feed_ms_ = now_ms;
  watchdog_tripped_ = false;
}

float Controller::servoAngle_deg(uint8_t index, uint32_t now_ms) const {
  return pulseToAngle_deg(index, servoPulseQ4(index, now_ms));
}

float Controller::servoTarget_deg(uint8_t index) const {
  return pulseToAngle_deg(index, planner_.target(index));
}

uint16_t Controller::servoPulseQ4(uint8_t index, uint32_t now_ms) const {
  return planner_.pulse(index, planner_.progress(now_ms));
}

uint16_t Controller::servoTicks(uint8_t index, uint32_t now_ms) const {
  return pulseQ4ToTicks(servoPulseQ4(index, now_ms), ticks_per_pulse_q4_q32_);
}

bool Controller::write(uint32_t progress_q16) {
  // Gather ticks by channel, then send each run of consecutive channels in one call (the
  // driver splits runs into bursts that fit Wire's buffer). Flags in bytes, not bits: the AVR
  // shifts by a variable count one bit at a time.
  uint16_t ticks[16];
  bool used[16] = {};
  for (uint8_t i = 0; i < servo_count_; ++i) {
    const uint8_t channel = lines_[i].channel;
    if (channel > 15) continue;
    ticks[channel] = pulseQ4ToTicks(planner_.pulse(i, progress_q16), ticks_per_pulse_q4_q32_);
    used[channel] = true;
  }
  bool ok = true;
  uint8_t c = 0;
  while (c < 16) {
    if (!used[c]) {
      ++c;
      continue;
    }
    uint8_t run = 1;
    while (c + run < 16 && used[c + run]) ++run;
    if (!bus_.writeTicks(c, &ticks[c], run)) ok = false;
    c = static_cast<uint8_t>(c + run);
  }
  if (!ok && bus_errors_ < 255) ++bus_errors_;
  return ok;
}

Event Controller::update(uint32_t now_ms) {
  Event event = Event::kNone;
  if (watchdog_timeout_ms_ != 0 && !watchdog_tripped_ &&
      now_ms - last_feed_ms_ > watchdog_timeout_ms_) {
    watchdog_tripped_ = true;
    if (watchdog_action_ == SafeAction::kRelax) {
      relax();
    } else {
      stop(now_ms);
    }
    return Event::kWatchdog;
  }
  if (state_ == MotionState::kRelaxed) return event;
  // Write once per PWM frame during a move, and at once when it ends so it arrives on time.
  if (write_pending_ || (state_ == MotionState::kMoving &&
                         (static_cast<uint32_t>(now_ms - last_write_ms_) >= kUpdatePeriod_ms ||
                          !planner_.moving(now_ms)))) {
    if (!write(planner_.progress(now_ms))) event = Event::kBusError;
    write_pending_ = false;
    last_write_ms_ = now_ms;
    if (state_ == MotionState::kMoving && !planner_.moving(now_ms)) {
      state_ = MotionState::kHolding;
      if (event == Event::kNone) event = Event::kArrived;
    }
  }
  return event;
}

}  // namespace endo
