#include "controller.h"

#include <math.h>
#include <string.h>

#include "angles.h"
#include "progmem.h"

namespace endo {

namespace {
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

// An angle or pulse no servo takes: what a float API call out of every range becomes.
const int32_t kNever = 0x7FFFFFFFL;
}  // namespace

// In enum order, in flash: a switch would become a lookup table in RAM on AVR.
const char* const kStatusTexts[] ENDO_PROGMEM = {kTxtOk,      kTxtRange, kTxtSegment, kTxtServo,
                                                 kTxtGripper, kTxtRobot, kTxtBus};

const char* statusText_P(Status status) {
  const uint8_t i = static_cast<uint8_t>(status);
  if (i >= sizeof kStatusTexts / sizeof kStatusTexts[0]) return kTxtRange;
  return readProgmemPointer(&kStatusTexts[i]);
}

Controller::Controller(const BoardConfig* board_P, ServoBus& bus, Mapping mapping)
    : board_P_(board_P),
      bus_(bus),
      calibration_(),
      geometry_(),
      lines_(),
      ticks_per_pulse_q4_q32_(0),
      pose_(),
      mapping_(mapping),
      state_(MotionState::kRelaxed),
      pose_unknown_(PoseUnknown::kKnown),
      write_pending_(false),
      from_rest_(true),
      watchdog_tripped_(false),
      watchdog_action_(SafeAction::kHold),
      segment_count_(0),
      servo_count_(0),
      last_clamped_(0),
      bus_errors_(0),
      prescale_(0),
      max_speed_cdeg_per_s_(kDefaultMaxSpeed_cdeg_per_s),
      servo_speed_cdeg_per_s_(kDefaultMaxSpeed_cdeg_per_s),
      duration_ms_(0),
      last_write_ms_(0),
      watchdog_timeout_ms_(0),
      last_feed_ms_(0) {}

ENDO_NOINLINE Status Controller::begin(uint32_t now_ms) {
  BoardConfig board;
  copyFromProgmem(&board, board_P_, sizeof board);
  const uint8_t segments = board.geometry.segment_count;
  if (segments < 1 || segments > kMaxSegments || board.servo_count > kMaxServos ||
      board.tendon_servo_count > board.servo_count ||
      board.tendon_servo_count > kMaxCalibratedServos) {
    return Status::kBadRobot;
  }
  geometry_ = board.geometry;
  segment_count_ = segments;
  calibrationDefaults(board, calibration_);
  servo_count_ = board.servo_count;
  // The planner never asks a servo for more than the slowest one's no-load speed.
  servo_speed_cdeg_per_s_ = board.servo_speed_cdeg_per_s;
  if (max_speed_cdeg_per_s_ > servo_speed_cdeg_per_s_) {
    max_speed_cdeg_per_s_ = servo_speed_cdeg_per_s_;
  }
  prescale_ = pca9685Prescale_centihz(calibration_.oscillator_hz, board.frame_centihz);
  updateLines();
  pose_ = FixedPose();
  pose_unknown_ = PoseUnknown::kKnown;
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
    BoardServo servo;
    boardServo(s, servo);
    lines_[s] = servoLine(servo);
  }
  ticks_per_pulse_q4_q32_ = ticksPerPulseQ4_q32(calibration_.oscillator_hz, prescale_);
}

int32_t Controller::pulseToAngle_cdeg(uint8_t index, uint16_t pulse_q4) const {
  BoardServo servo;
  boardServo(index, servo);
  // To 0.01 deg, the protocol's precision: a pulse step (1/16 us) is 0.006 deg on ENDO's
  // servos, so an angle typed with two decimals comes back exactly as typed (a zero taken
  // from it in calibration too), and one from a pose is off by at most 0.005 deg.
  return pulseQ4ToAngle_cdeg(servo, pulse_q4);
}

void Controller::placeAtRest() {
  for (uint8_t s = 0; s < servo_count_; ++s) planner_.place(s, lines_[s].zero_pulse_q4);
  from_rest_ = true;
}

bool Controller::servoIndex(uint8_t channel, uint8_t& index) const {
  // The lines keep each servo's channel: no description copied from flash per servo.
  for (uint8_t s = 0; s < servo_count_; ++s) {
    if (lines_[s].channel == channel) {
      index = s;
      return true;
    }
  }
  return false;
}

void Controller::boardServo(uint8_t index, BoardServo& out) const {
  if (index >= kMaxServos) index = 0;
  copyFromProgmem(&out, &board_P_->servos[index], sizeof out);
  if (index < calibration_.servo_count) {
    out.zero_cdeg = calibration_.zero_cdeg[index];
    out.direction = calibration_.direction[index];
  }
}

uint32_t Controller::segmentLength_um(uint8_t segment) const {
  uint32_t length = 0;
  if (segment < segment_count_) {
    copyFromProgmem(&length, &board_P_->segment_length_um[segment], sizeof length);
  }
  return length;
}

void Controller::beginMove(uint32_t now_ms) {
  // A raw servo or gripper command changes one target: every other servo keeps going to its
  // own (a pose under way goes on), in one move from where each is now.
  planner_.restart(now_ms);
  if (state_ == MotionState::kRelaxed) {
    // Energise at the rest pose first (the planner holds it since relax or begin), so the
    // move below starts from where the servos are assumed to be, not from a jump.
    write(kProgressDone);
  }
}

void Controller::startMove(uint32_t now_ms) {
  uint32_t speed = max_speed_cdeg_per_s_;
  if (from_rest_ && speed > kStartupSpeed_cdeg_per_s) speed = kStartupSpeed_cdeg_per_s;
  from_rest_ = false;
  // The fastest servo's travel in degrees (Q20) sets the duration.
  uint32_t largest_q20 = 0;
  for (uint8_t s = 0; s < servo_count_; ++s) {
    const uint32_t travel_q20 =
        static_cast<uint32_t>(planner_.travel(s)) * lines_[s].deg_per_pulse_q4_q20;
    if (travel_q20 > largest_q20) largest_q20 = travel_q20;
  }
  const uint32_t d = moveDuration_ms(largest_q20, speed, duration_ms_);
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
  // The gripper keeps going where it was going: a pose sets the tendon servos only.
  planner_.restart(now_ms);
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
  pose_unknown_ = PoseUnknown::kKnown;
  startMove(now_ms);
  return Status::kOk;
}

Status Controller::setPose(const Pose& pose, uint32_t now_ms) {
  for (uint8_t i = 0; i < segment_count_; ++i) {
    // Float checks first: they keep the conversion in range and refuse NaN.
    if (!within(pose.theta1_rad[i], -kTwoPiF, kTwoPiF) ||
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
  Pose pose = poseKnown() ? poseRadians() : straightPose();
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

Status Controller::moveServo(uint8_t index, uint16_t pulse_q4, uint32_t now_ms) {
  beginMove(now_ms);
  planner_.setTarget(index, pulse_q4);
  if (index < calibration_.servo_count && poseKnown()) pose_unknown_ = PoseUnknown::kRawMove;
  last_clamped_ = 0;  // a raw command is refused, never clamped
  startMove(now_ms);
  return Status::kOk;
}

Status Controller::setServoAngle_cdeg(uint8_t channel, int32_t angle_cdeg, uint32_t now_ms) {
  uint8_t s;
  if (!servoIndex(channel, s)) return Status::kNoSuchServo;
  BoardServo servo;
  boardServo(s, servo);
  if (angle_cdeg < servo.min_cdeg || angle_cdeg > servo.max_cdeg) return Status::kOutOfRange;
  return moveServo(s, angleToPulseQ4(servo, angle_cdeg), now_ms);
}

Status Controller::setServoAngle(uint8_t channel, float angle_deg, uint32_t now_ms) {
  // Outside +-10^6 deg (or NaN) stands for a value no servo takes; the channel is checked
  // first either way.
  const int32_t cdeg = within(angle_deg, -1e6f, 1e6f) ? roundToInt(angle_deg * 100.0f) : kNever;
  return setServoAngle_cdeg(channel, cdeg, now_ms);
}

Status Controller::setServoPulseQ4(uint8_t channel, uint32_t pulse_q4, uint32_t now_ms) {
  uint8_t s;
  if (!servoIndex(channel, s)) return Status::kNoSuchServo;
  uint16_t low;
  uint16_t high;
  limitPulsesQ4(lines_[s], low, high);
  if (pulse_q4 < low || pulse_q4 > high) return Status::kOutOfRange;
  return moveServo(s, static_cast<uint16_t>(pulse_q4), now_ms);
}

Status Controller::setServoPulse(uint8_t channel, float pulse_us, uint32_t now_ms) {
  const uint32_t q4 = within(pulse_us, 0.0f, 4095.0f) ? pulseQ4(pulse_us) : kNever;
  return setServoPulseQ4(channel, q4, now_ms);
}

Status Controller::setGripper_cdeg(int32_t angle_cdeg, uint32_t now_ms) {
  if (!hasGripper()) return Status::kNoGripper;
  return setServoAngle_cdeg(lines_[calibration_.servo_count].channel, angle_cdeg, now_ms);
}

Status Controller::setGripper(float angle_deg, uint32_t now_ms) {
  if (!hasGripper()) return Status::kNoGripper;
  return setServoAngle(lines_[calibration_.servo_count].channel, angle_deg, now_ms);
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

Status Controller::setMaxSpeed_cdeg_per_s(uint32_t cdeg_per_s) {
  if (cdeg_per_s < kMinSpeed_cdeg_per_s || cdeg_per_s > servo_speed_cdeg_per_s_) {
    return Status::kOutOfRange;
  }
  max_speed_cdeg_per_s_ = cdeg_per_s;
  return Status::kOk;
}

Status Controller::setMaxSpeed(float deg_per_s) {
  if (!within(deg_per_s, 0.0f, 1e7f)) return Status::kOutOfRange;
  return setMaxSpeed_cdeg_per_s(static_cast<uint32_t>(roundToInt(deg_per_s * 100.0f)));
}

Status Controller::setDuration(uint32_t duration_ms) {
  if (duration_ms > kMaxDuration_ms) return Status::kOutOfRange;
  duration_ms_ = duration_ms;
  return Status::kOk;
}

ENDO_NOINLINE Status Controller::setCalibration(const Calibration& calibration, uint32_t now_ms) {
  uint32_t frame_centihz;
  {
    BoardConfig board;
    copyFromProgmem(&board, board_P_, sizeof board);
    if (checkCalibration(calibration, board) != CalibrationStatus::kOk) return Status::kOutOfRange;
    frame_centihz = board.frame_centihz;
  }
  bool zeros_changed = false;
  for (uint8_t s = 0; s < kMaxCalibratedServos; ++s) {
    if (calibration.zero_cdeg[s] != calibration_.zero_cdeg[s] ||
        calibration.direction[s] != calibration_.direction[s]) {
      zeros_changed = true;
    }
  }
  calibration_ = calibration;
  if (zeros_changed && poseKnown()) pose_unknown_ = PoseUnknown::kCalibration;
  const uint8_t prescale = pca9685Prescale_centihz(calibration_.oscillator_hz, frame_centihz);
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
  BoardConfig board;
  copyFromProgmem(&board, board_P_, sizeof board);
  return loadCalibration(store, base, board, out);
}

int32_t Controller::gripperPosition_cdeg(bool open) const {
  uint16_t position = 0;
  copyFromProgmem(&position, open ? &board_P_->gripper_open_cdeg : &board_P_->gripper_closed_cdeg,
                  sizeof position);
  return position;
}

ENDO_NOINLINE void Controller::defaultCalibration(Calibration& out) const {
  BoardConfig board;
  copyFromProgmem(&board, board_P_, sizeof board);
  calibrationDefaults(board, out);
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

int32_t Controller::servoAngle_cdeg(uint8_t index, uint32_t now_ms) const {
  return pulseToAngle_cdeg(index, servoPulseQ4(index, now_ms));
}

int32_t Controller::servoTarget_cdeg(uint8_t index) const {
  return pulseToAngle_cdeg(index, planner_.target(index));
}

float Controller::servoAngle_deg(uint8_t index, uint32_t now_ms) const {
  return static_cast<float>(servoAngle_cdeg(index, now_ms)) / 100.0f;
}

float Controller::servoTarget_deg(uint8_t index) const {
  return static_cast<float>(servoTarget_cdeg(index)) / 100.0f;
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
