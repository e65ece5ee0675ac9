// The protocol's command handlers: every field checked before anything is applied, then the
// controller called and the answer written (docs/protocol.md, "Commands").
#include "decimal_text.h"
#include "protocol.h"
#include "protocol_texts.h"

namespace endo {

using namespace text;

namespace {

// Bounds on typed values that only keep the arithmetic in range (the controller checks the
// servo's own limits): +-10^6 deg, pulses to 4095 us (in 0.01 us), speeds to 10^6 deg/s.
const int32_t kAnyAngle_cdeg = 100000000L;
const int32_t kMaxPulse_cus = 409500L;
const int32_t kAnySpeed_cdeg_per_s = 100000000L;
// Largest step of "cal jog": 30 deg.
const int32_t kMaxJog_cdeg = 3000;

// Tenths of a value in hundredths, rounded (halves away from zero): limits and speeds are
// printed to one decimal.
int32_t tenths(int32_t hundredths) {
  return hundredths < 0 ? -((5 - hundredths) / 10) : (hundredths + 5) / 10;
}
}  // namespace

bool Protocol::needFields(const Command& cmd, uint8_t n) {
  if (cmd.field_count == n) return true;
  failParse(cmd.field_count < n ? ParseError::kTooFewFields : ParseError::kTooManyFields);
  return false;
}

bool Protocol::decimalField(const Command& cmd, uint8_t i, uint8_t decimals, int32_t lo, int32_t hi,
                            int32_t& out) {
  const uint8_t field = static_cast<uint8_t>(i + 1);
  if (!cmd.isNumber(i)) {
    failParse(ParseError::kBadNumber, field);
    return false;
  }
  int32_t value;
  if (!scaleDecimal(cmd.fields[i].number, decimals, value) || value < lo || value > hi) {
    failRange(field);
    return false;
  }
  out = value;
  return true;
}

bool Protocol::intField(const Command& cmd, uint8_t i, int32_t lo, int32_t hi, int32_t& out) {
  // An integer may be typed with zero decimals ("12.0"), not with a fraction ("12.5").
  if (cmd.isNumber(i) && cmd.fields[i].number.decimals > 0) {
    const Decimal& number = cmd.fields[i].number;
    const uint32_t p = powerOfTen(number.decimals);
    // At most 9 digits: the magnitude fits 32 bits either way round.
    const uint32_t magnitude =
        static_cast<uint32_t>(number.mantissa < 0 ? -number.mantissa : number.mantissa);
    if (magnitude % p != 0) {
      failParse(ParseError::kBadNumber, static_cast<uint8_t>(i + 1));
      return false;
    }
  }
  return decimalField(cmd, i, 0, lo, hi, out);
}

bool Protocol::channelField(const Command& cmd, uint8_t i, uint8_t& channel, uint8_t& index) {
  int32_t ch;
  if (!intField(cmd, i, 0, 15, ch)) return false;
  channel = static_cast<uint8_t>(ch);
  if (!controller_.servoIndex(channel, index)) {
    failStatus(Status::kNoSuchServo, static_cast<uint8_t>(i + 1));
    return false;
  }
  return true;
}

const char* Protocol::mappingName_P() const {
  return wordName_P(controller_.mapping() == Mapping::kPaper ? Word::kPaper : Word::kCc);
}

const char* Protocol::watchdogActionName_P() const {
  return wordName_P(controller_.watchdogAction() == SafeAction::kRelax ? Word::kRelax
                                                                       : Word::kHold);
}

const char* Protocol::calibrationSourceName_P() const {
  return calibration_source_ == CalibrationStatus::kOk ? wordName_P(Word::kLoad) : kDefaults;
}

bool Protocol::readBend(const Command& cmd, uint8_t field, uint8_t segment, FixedPose& pose) {
  // Degrees straight to binary angles, in integers: the pose path has no float.
  for (uint8_t j = 0; j < 2; ++j) {
    const uint8_t i = static_cast<uint8_t>(field + j);
    if (!cmd.isNumber(i)) {
      failParse(ParseError::kBadNumber, static_cast<uint8_t>(i + 1));
      return false;
    }
  }
  int32_t t1;
  int32_t t2;
  if (!binaryFromDegrees(cmd.fields[field].number.mantissa, cmd.fields[field].number.decimals,
                         t1) ||
      t1 < -65536L || t1 > 65536L) {
    failRange(static_cast<uint8_t>(field + 1));
    return false;
  }
  // The controller checks theta2 too; checking here names the field in the answer.
  const Decimal& bend = cmd.fields[field + 1].number;
  if (!binaryFromDegrees(bend.mantissa, bend.decimals, t2) || t2 < 0 ||
      t2 > controller_.maxBend(segment) + 1) {
    failRange(static_cast<uint8_t>(field + 2));
    return false;
  }
  pose.theta1[segment] = static_cast<BinaryAngle>(t1);
  pose.theta2[segment] = t2;
  return true;
}

void Protocol::putBends(uint8_t first, uint8_t last) {
  if (!controller_.poseKnown()) {
    fail(controller_.poseUnknownReason() == PoseUnknown::kCalibration ? kUnknownPoseCal
                                                                      : kUnknownPose);
    return;
  }
  beginReply(true);
  const FixedPose& pose = controller_.pose();
  for (uint8_t i = first; i <= last; ++i) {
    putKeyDecimal(kSpace, centidegreesFromBinary(pose.theta1[i]), 2);
    putKeyDecimal(kSpace, centidegreesFromBinary(pose.theta2[i]), 2);
  }
  endReply();
}

// Out of line: inlined into execute() its locals would share one frame with every other
// command's, deepening the pose path's stack on the Uno.
ENDO_NOINLINE void Protocol::doPose(const Command& cmd, uint32_t now_ms) {
  // "pose T1 T2 ..." (every segment) and "segment I T1 T2" share this path: a segment command
  // edits a copy of the commanded pose, so both are applied whole or not at all.
  const uint8_t n = controller_.segmentCount();
  uint8_t first = 0;
  uint8_t last = static_cast<uint8_t>(n - 1);
  uint8_t offset = 0;
  if (cmd.id != CommandId::kPose) {
    int32_t segment;
    if (!intField(cmd, 0, 0, n - 1, segment)) return;
    first = last = static_cast<uint8_t>(segment);
    offset = 1;
  }
  if (cmd.field_count == offset) {
    putBends(first, last);
    return;
  }
  if (!needFields(cmd, static_cast<uint8_t>(offset + 2 * (last - first + 1)))) return;
  FixedPose pose = controller_.poseKnown() ? controller_.pose() : FixedPose();
  for (uint8_t i = first; i <= last; ++i, offset = static_cast<uint8_t>(offset + 2)) {
    if (!readBend(cmd, offset, i, pose)) return;
  }
  putMove(controller_.setPose(pose, now_ms), 0);
}

// "ok angle=A target=T": the start of the answer to "servo CH" and "gripper".
void Protocol::putAngles(uint8_t index, uint32_t now_ms) {
  beginReply(true);
  putKeyDecimal(kAngle, controller_.servoAngle_cdeg(index, now_ms), 2);
  putKeyDecimal(kTarget, controller_.servoTarget_cdeg(index), 2);
}

ENDO_NOINLINE void Protocol::doServo(const Command& cmd, uint32_t now_ms, bool pulse) {
  uint8_t channel;
  uint8_t index;
  if (!channelField(cmd, 0, channel, index)) return;
  if (cmd.field_count == 1) {
    putAngles(index, now_ms);
    // The pulse on the output, 1/16 us, to 0.1 us.
    const int32_t pulse_q4 = controller_.servoPulseQ4(index, now_ms);
    putKeyDecimal(kPulse, (pulse_q4 * 10 + kPulseQ4PerUs / 2) / kPulseQ4PerUs, 1);
    putKeyUint(kTicks, controller_.servoTicks(index, now_ms));
    endReply();
    return;
  }
  // An angle to 0.01 deg; a pulse to 0.01 us, then to 1/16 us. The controller refuses what
  // is outside the servo's limits; the bounds here only keep the arithmetic in range.
  int32_t value;
  if (!decimalField(cmd, 1, 2, pulse ? 0 : -kAnyAngle_cdeg, pulse ? kMaxPulse_cus : kAnyAngle_cdeg,
                    value)) {
    return;
  }
  putMove(pulse ? controller_.setServoPulseQ4(
                      channel, static_cast<uint32_t>((value * kPulseQ4PerUs + 50) / 100), now_ms)
                : controller_.setServoAngle_cdeg(channel, value, now_ms),
          2);
}

ENDO_NOINLINE void Protocol::doGripper(const Command& cmd, uint32_t now_ms) {
  if (!controller_.hasGripper()) {
    failStatus(Status::kNoGripper);
    return;
  }
  const uint8_t index = controller_.tendonServoCount();
  if (cmd.field_count == 0) {
    putAngles(index, now_ms);
    endReply();
    return;
  }
  int32_t angle;
  if (cmd.fields[0].word == Word::kOpen || cmd.fields[0].word == Word::kClose) {
    angle = controller_.gripperPosition_cdeg(cmd.fields[0].word == Word::kOpen);
  } else if (!decimalField(cmd, 0, 2, -kAnyAngle_cdeg, kAnyAngle_cdeg, angle)) {
    return;
  }
  putMove(controller_.setGripper_cdeg(angle, now_ms), 1);
}

ENDO_NOINLINE void Protocol::doLimits(const Command& cmd) {
  uint8_t first = 0;
  uint8_t last = static_cast<uint8_t>(controller_.servoCount() - 1);
  if (cmd.field_count == 1) {
    uint8_t channel;
    if (!channelField(cmd, 0, channel, first)) return;
    last = first;
  }
  beginReply(true);
  for (uint8_t s = first; s <= last; ++s) {
    BoardServo servo;
    controller_.boardServo(s, servo);
    putKeyUint(kCh, servo.channel);
    putKeyDecimal(kMin, tenths(servo.min_cdeg), 1);
    putKeyDecimal(kMax, tenths(servo.max_cdeg), 1);
    putKeyDecimal(kZero, servo.zero_cdeg, 2);
    putDir(servo.direction);
  }
  endReply();
}

// doStatus and doWatchdog may be inlined into execute(): their locals are a few bytes (the
// pose path's peak stack grows by 7 B, 908 B in PoseBenchmark), their prologues are not.
void Protocol::doStatus(uint32_t now_ms) {
  beginReply(true);
  putP(kState);
  const MotionState state = controller_.state();
  putP(state == MotionState::kMoving ? kMoving
                                     : (state == MotionState::kHolding ? kHolding : kRelaxed));
  putP(kMapping);
  putP(mappingName_P());
  putKeyDecimal(kSpeed, tenths(static_cast<int32_t>(controller_.maxSpeed_cdeg_per_s())), 1);
  putKeyUint(kDuration, controller_.duration());
  // time left in the move, for a program that waits for arrival
  putKeyUint(kRemaining, controller_.remaining_ms(now_ms));
  putKeyUint(kClampedKey, controller_.lastClamped());
  putP(kWatchdog);
  const uint32_t timeout = controller_.watchdogTimeout();
  if (timeout == 0) {
    putP(kOff);
  } else {
    putUint(timeout);
    putChar(',');
    putP(watchdogActionName_P());
    if (controller_.watchdogTripped()) putP(kTripped);
  }
  putKeyUint(kI2cErrors, controller_.busErrors());
  putP(kCalSource);
  putP(calibrationSourceName_P());
  putP(kStrict);
  putP(strict_ ? kOn : kOff);
  if (sequence_started_) putKeyUint(kNextSeq, expected_sequence_);
  endReply();
}

// Applies an edited calibration; false (answered) when the controller refuses a value.
bool Protocol::applyCalibration(const Calibration& calibration, uint32_t now_ms, uint8_t field) {
  const Status status = controller_.setCalibration(calibration, now_ms);
  if (status == Status::kOutOfRange) {
    failStatus(status, field);
    return false;
  }
  return true;
}

// "cal ...": the board-wide subcommands (show, save, load, reset, osc) and the per-servo ones
// (show CH, jog, zero, dir), each in its own function.
ENDO_NOINLINE void Protocol::doCal(const Command& cmd, uint32_t now_ms) {
  const Word sub = cmd.fields[0].word;
  // One copy to edit, shared by the subcommands (a copy each costs flash and stack).
  Calibration calibration = controller_.calibration();
  if (sub == Word::kSave || sub == Word::kLoad || sub == Word::kReset) {
    doCalStore(cmd, now_ms, calibration);
  } else if (sub == Word::kOsc) {
    doCalOsc(cmd, now_ms, calibration);
  } else if (sub == Word::kShow && cmd.field_count == 1) {
    beginReply(true);
    putKeyUint(kOsc, calibration.oscillator_hz);
    putKeyUint(kPrescale, controller_.prescale());
    putP(kCalSource);
    putP(calibrationSourceName_P());
    endReply();
  } else if (sub != Word::kJog && sub != Word::kZero && sub != Word::kDir && sub != Word::kShow) {
    fail(kCalNeeds);
  } else {
    doCalServo(cmd, now_ms, calibration);
  }
}

// cal save | cal load | cal reset
void Protocol::doCalStore(const Command& cmd, uint32_t now_ms, Calibration& calibration) {
  const Word sub = cmd.fields[0].word;
  if (!needFields(cmd, 1)) return;
  if (sub == Word::kReset) {
    controller_.defaultCalibration(calibration);
    const Status status = controller_.setCalibration(calibration, now_ms);
    if (status == Status::kOk) calibration_source_ = CalibrationStatus::kAbsent;
    putResult(status);
    return;
  }
  if (store_ == 0) {
    fail(kNoStore);
    return;
  }
  CalibrationStatus st;
  if (sub == Word::kSave) {
    st = saveCalibration(*store_, store_base_, calibration);
  } else {
    st = controller_.readCalibration(*store_, store_base_, calibration);
  }
  if (st != CalibrationStatus::kOk) {
    fail(calibrationStatusText_P(st));  // nothing changed: the calibration in use stays
    return;
  }
  calibration_source_ = CalibrationStatus::kOk;
  if (sub == Word::kLoad) {
    putMove(controller_.setCalibration(calibration, now_ms), 0);
    return;
  }
  beginReply(true);
  putKeyUint(kSaved, calibrationRecordSize(calibration.servo_count));
  putP(kBytes);
  endReply();
}

// cal osc HZ
void Protocol::doCalOsc(const Command& cmd, uint32_t now_ms, Calibration& calibration) {
  if (!needFields(cmd, 2)) return;
  int32_t hz;
  if (!intField(cmd, 1, kMinOscillator_hz, kMaxOscillator_hz, hz)) return;
  calibration.oscillator_hz = static_cast<uint32_t>(hz);
  if (!applyCalibration(calibration, now_ms, 2)) return;
  beginReply(true);
  putKeyUint(kPrescale, controller_.prescale());
  endReply();
}

// Per-servo subcommands: cal show CH | cal jog CH DELTA | cal zero CH [ANGLE] | cal dir CH +-1
void Protocol::doCalServo(const Command& cmd, uint32_t now_ms, Calibration& calibration) {
  const Word sub = cmd.fields[0].word;
  if (cmd.field_count < 2) {
    failParse(ParseError::kTooFewFields);
    return;
  }
  uint8_t channel;
  uint8_t index;
  if (!channelField(cmd, 1, channel, index)) return;
  if (index >= calibration.servo_count) {
    fail(kNotTendon, 2);
    return;
  }
  const int32_t target = controller_.servoTarget_cdeg(index);
  if (sub == Word::kShow) {
    if (!needFields(cmd, 2)) return;
    beginReply(true);
    putKeyUint(kCh, channel);
    putKeyDecimal(kZero, calibration.zero_cdeg[index], 2);
    putDir(calibration.direction[index]);
    putKeyDecimal(kAngle, target, 2);
    endReply();
    return;
  }
  if (sub == Word::kZero) {
    int32_t zero = target;
    // Servo angles are 0..360 deg; the controller checks the servo's own limits.
    if (cmd.field_count == 3 && !decimalField(cmd, 2, 2, 0, kMaxServoAngle_cdeg, zero)) return;
    calibration.zero_cdeg[index] = static_cast<uint16_t>(zero);
    if (!applyCalibration(calibration, now_ms, 3)) return;
    beginReply(true);
    putKeyDecimal(kZero, zero, 2);
    endReply();
    return;
  }
  // jog and dir take exactly one more field (the parser allows at most 3)
  if (!needFields(cmd, 3)) return;
  if (sub == Word::kJog) {
    int32_t delta;
    if (!decimalField(cmd, 2, 2, -kMaxJog_cdeg, kMaxJog_cdeg, delta)) return;  // a small step
    const int32_t angle = target + delta;
    const Status status = controller_.setServoAngle_cdeg(channel, angle, now_ms);
    if (status != Status::kOk) {
      failStatus(status, 3);
      return;
    }
    beginReply(true);
    putKeyDecimal(kAngle, angle, 2);
    endReply();
    return;
  }
  int32_t dir;
  if (!intField(cmd, 2, -1, 1, dir)) return;
  if (dir == 0) {
    failRange(3);
    return;
  }
  calibration.direction[index] = static_cast<int8_t>(dir);
  if (!applyCalibration(calibration, now_ms, 3)) return;
  okEnd();
}

void Protocol::doWatchdog(const Command& cmd, uint32_t now_ms) {
  if (cmd.field_count == 0) {
    beginOkSpace();
    const uint32_t timeout = controller_.watchdogTimeout();
    if (timeout == 0) {
      putP(kOff);
    } else {
      putUint(timeout);
      putChar(' ');
      putP(watchdogActionName_P());
    }
    endReply();
    return;
  }
  uint32_t timeout = 0;
  SafeAction action = SafeAction::kHold;
  if (cmd.isWord(0, Word::kOff)) {
    if (!needFields(cmd, 1)) return;
  } else {
    if (!cmd.isNumber(0)) {
      fail(kWatchdogNeeds);
      return;
    }
    int32_t ms;
    if (!intField(cmd, 0, 50, 60000, ms)) return;
    timeout = static_cast<uint32_t>(ms);
    if (cmd.field_count == 2) {
      if (cmd.isWord(1, Word::kRelax)) {
        action = SafeAction::kRelax;
      } else if (!cmd.isWord(1, Word::kHold)) {
        fail(kWatchdogNeeds);
        return;
      }
    }
  }
  controller_.setWatchdog(timeout, action, now_ms);
  okEnd();
}

// speed, duration, mapping and strict: "ok VALUE" without a field, "ok" after setting it. Out
// of line, so that its locals stay out of the frame under every pose (see doPose).
ENDO_NOINLINE void Protocol::doSetting(const Command& cmd) {
  const CommandId id = cmd.id;
  if (cmd.field_count == 0) {
    beginOkSpace();
    if (id == CommandId::kSpeed) {
      putDecimal(tenths(static_cast<int32_t>(controller_.maxSpeed_cdeg_per_s())), 1);
    } else if (id == CommandId::kDuration) {
      putUint(controller_.duration());
    } else {
      putP(id == CommandId::kMapping ? mappingName_P() : (strict_ ? kOn : kOff));
    }
    endReply();
    return;
  }
  if (id == CommandId::kSpeed) {
    int32_t speed;
    if (!decimalField(cmd, 0, 2, 0, kAnySpeed_cdeg_per_s, speed)) return;
    if (controller_.setMaxSpeed_cdeg_per_s(static_cast<uint32_t>(speed)) != Status::kOk) {
      failRange(1);
      return;
    }
  } else if (id == CommandId::kDuration) {
    int32_t ms;
    if (!intField(cmd, 0, 0, kMaxDuration_ms, ms)) return;
    controller_.setDuration(static_cast<uint32_t>(ms));
  } else {
    const Word word = cmd.fields[0].word;
    if (id == CommandId::kMapping && (word == Word::kPaper || word == Word::kCc)) {
      controller_.setMapping(word == Word::kPaper ? Mapping::kPaper : Mapping::kConstantCurvature);
    } else if (id == CommandId::kStrict && (word == Word::kOn || word == Word::kOff)) {
      strict_ = word == Word::kOn;
    } else {
      fail(kExpected, 1);
      return;
    }
  }
  okEnd();
}

// " endo-fw V protocol P segments S servos N inflight B queue Q options ...": what a program
// needs before it streams (docs/protocol.md, "Flow control").
void Protocol::putCapabilities() {
  putKeyUint(kVersion, ENDO_PROTOCOL_VERSION);
  putKeyUint(kSegments, controller_.segmentCount());
  putKeyUint(kServos, controller_.servoCount());
  putKeyUint(kInflight, inflight_budget_);
  putP(kQueue);
  if (store_ != 0) putP(kOptEeprom);
  if (controller_.hasGripper()) putP(kOptGripper);
}

void Protocol::execute(const Command& cmd, uint32_t now_ms) {
  switch (cmd.id) {
    case CommandId::kHelp:
      beginReply(true);
      putP(kCommands);
      for (uint8_t id = 0; id < static_cast<uint8_t>(CommandId::kCount); ++id) {
        putKeyP(kSpace, commandName_P(static_cast<CommandId>(id)));
      }
      endReply();
      return;
    case CommandId::kVersion:
      beginReply(true);
      putCapabilities();
      endReply();
      return;
    case CommandId::kPose:
    case CommandId::kSegment:
      doPose(cmd, now_ms);
      return;
    case CommandId::kServo:
    case CommandId::kPulse:
      doServo(cmd, now_ms, cmd.id == CommandId::kPulse);
      return;
    case CommandId::kGripper:
      doGripper(cmd, now_ms);
      return;
    case CommandId::kSpeed:
    case CommandId::kDuration:
    case CommandId::kMapping:
    case CommandId::kStrict:
      doSetting(cmd);
      return;
    case CommandId::kStop:
      putResult(controller_.stop(now_ms));
      return;
    case CommandId::kRelax:
      putResult(controller_.relax());
      return;
    case CommandId::kStatus:
      doStatus(now_ms);
      return;
    case CommandId::kLimits:
      doLimits(cmd);
      return;
    case CommandId::kCal:
      if (cmd.fields[0].word == Word::kNone) {
        fail(kCalNeeds);
        return;
      }
      doCal(cmd, now_ms);
      return;
    case CommandId::kWatchdog:
      doWatchdog(cmd, now_ms);
      return;
    case CommandId::kCount:
      break;
  }
  failParse(ParseError::kUnknownCommand);
}

}  // namespace endo
