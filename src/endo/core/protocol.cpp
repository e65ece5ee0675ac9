#include "protocol.h"

#include <math.h>
#include <string.h>

#include "progmem.h"

namespace endo {

namespace {
const float kDegPerRad = 57.2957795130823f;
const float kRadPerDeg = 0.0174532925199433f;

// Every text is in flash (progmem.h): on the Uno, RAM is the scarce resource.
const char kOk[] ENDO_PROGMEM = "ok";
const char kError[] ENDO_PROGMEM = "error: ";
const char kEol[] ENDO_PROGMEM = "\r\n";
const char kField[] ENDO_PROGMEM = " (field ";
const char kMove[] ENDO_PROGMEM = " move ";
const char kMs[] ENDO_PROGMEM = " ms";
const char kClamped[] ENDO_PROGMEM = " clamped ";
const char kClampedKey[] ENDO_PROGMEM = " clamped=";
const char kCommands[] ENDO_PROGMEM = " commands:";
const char kVersion[] ENDO_PROGMEM = " endo-fw " ENDO_FIRMWARE_VERSION " protocol ";
const char kSegments[] ENDO_PROGMEM = " segments ";
const char kServos[] ENDO_PROGMEM = " servos ";
const char kUnknownPose[] ENDO_PROGMEM = "pose unknown after raw servo moves";
const char kSequence[] ENDO_PROGMEM = "sequence: expected #";
const char kStrictNeeds[] ENDO_PROGMEM = "strict: checksum and sequence required";
const char kNoStore[] ENDO_PROGMEM = "no calibration store";
const char kNotTendon[] ENDO_PROGMEM = "not a tendon servo";
const char kCalNeeds[] ENDO_PROGMEM = "cal: show, jog, zero, dir, osc, save, load or reset";
const char kWatchdogNeeds[] ENDO_PROGMEM = "watchdog: off, or MS [hold|relax]";
const char kExpected[] ENDO_PROGMEM = "expected a word";
const char kWarnWatchdog[] ENDO_PROGMEM = "warning: watchdog: host silent for ";
const char kWarnI2c[] ENDO_PROGMEM = "warning: i2c error (PCA9685 not answering)";
const char kWarnCal[] ENDO_PROGMEM = "warning: calibration ";
const char kUsingDefaults[] ENDO_PROGMEM = ": using the robot file's defaults";
const char kInfoReady[] ENDO_PROGMEM =
    "info: endo-fw " ENDO_FIRMWARE_VERSION " ready, relaxed; type help";
const char kWarnNoBoard[] ENDO_PROGMEM = "warning: PCA9685 not found";
const char kHolding[] ENDO_PROGMEM = "holding";
const char kRelaxed[] ENDO_PROGMEM = "relaxed";
const char kMoving[] ENDO_PROGMEM = "moving";
const char kOff[] ENDO_PROGMEM = "off";
const char kState[] ENDO_PROGMEM = " state=";
const char kMapping[] ENDO_PROGMEM = " mapping=";
const char kSpeed[] ENDO_PROGMEM = " speed=";
const char kDuration[] ENDO_PROGMEM = " duration=";
const char kRemaining[] ENDO_PROGMEM = " move_ms=";
const char kWatchdog[] ENDO_PROGMEM = " watchdog=";
const char kTripped[] ENDO_PROGMEM = " tripped";
const char kI2cErrors[] ENDO_PROGMEM = " i2c_errors=";
const char kCalSource[] ENDO_PROGMEM = " cal=";
const char kNextSeq[] ENDO_PROGMEM = " next_seq=";
const char kStrict[] ENDO_PROGMEM = " strict=";
const char kOn[] ENDO_PROGMEM = "on";
const char kCh[] ENDO_PROGMEM = " ch=";
const char kMin[] ENDO_PROGMEM = " min=";
const char kMax[] ENDO_PROGMEM = " max=";
const char kZero[] ENDO_PROGMEM = " zero=";
const char kDir[] ENDO_PROGMEM = " dir=";
const char kAngle[] ENDO_PROGMEM = " angle=";
const char kTarget[] ENDO_PROGMEM = " target=";
const char kTicks[] ENDO_PROGMEM = " ticks=";
const char kPulse[] ENDO_PROGMEM = " pulse=";
const char kOsc[] ENDO_PROGMEM = " osc=";
const char kPrescale[] ENDO_PROGMEM = " prescale=";
const char kSaved[] ENDO_PROGMEM = " saved ";
const char kBytes[] ENDO_PROGMEM = " bytes";
const char kDefaults[] ENDO_PROGMEM = "defaults";

bool isInteger(float x) { return floorf(x) == x; }
}  // namespace

// --- Formatting --------------------------------------------------------------------------

namespace {
// Powers of ten for digit extraction by subtraction: on the AVR a 32-bit division costs about
// 630 cycles and pulls in the library's divider; at most 9 subtractions per digit cost less.
const uint32_t kPow10[10] ENDO_PROGMEM = {
    1000000000UL, 100000000UL, 10000000UL, 1000000UL, 100000UL, 10000UL, 1000UL, 100UL, 10UL, 1UL};

const char kNan[] ENDO_PROGMEM = "nan";
const char kInf[] ENDO_PROGMEM = "inf";
const uint32_t kBits1e9 = 0x4E6E6B28UL;  // 1e9f
const uint32_t kBits4e9 = 0x4F6E6B28UL;  // 4e9f

uint32_t readPow10(const uint32_t* p_P) {
#if defined(__AVR__)
  return pgm_read_dword(p_P);
#else
  return *p_P;
#endif
}

// Writes value in decimal, with a '.' before its last `decimals` digits (as many leading
// zeros as that needs: 5 with 2 decimals is "0.05"); returns the length.
uint8_t formatFixed(uint32_t value, uint8_t decimals, char* buf) {
  char* out = buf;
  const uint8_t last_leading = static_cast<uint8_t>(decimals + 1);
  const uint32_t* p_P = kPow10;
  for (uint8_t k = 10; k > 0; --k, ++p_P) {  // k: digits left, this one included
    const uint32_t p = readPow10(p_P);
    char d = '0';
    while (value >= p) {
      value = value - p;
      ++d;
    }
    if (out == buf && d == '0' && k > last_leading) continue;  // a leading zero
    if (k == decimals) *out++ = '.';
    *out++ = d;
  }
  return static_cast<uint8_t>(out - buf);
}
}  // namespace

uint8_t formatUint(uint32_t value, char* buf) { return formatFixed(value, 0, buf); }

uint8_t formatFloat(float value, uint8_t decimals, char* buf) {
  // The tests on the value are done on its IEEE-754 bits: for floats of one sign their order
  // is the order of the bits as integers, and an integer compare needs no library call.
  uint32_t bits;
  memcpy(&bits, &value, sizeof bits);
  char* out = buf;
  const char* special_P = kNan;
  if ((bits & 0x7FFFFFFFUL) <= 0x7F800000UL) {  // not NaN
    if (bits & 0x80000000UL) {
      *out++ = '-';
      bits &= 0x7FFFFFFFUL;
      memcpy(&value, &bits, sizeof value);
    }
    special_P = kInf;
    if (bits < kBits1e9) {
      if (decimals > 4) decimals = 4;
      // Round once in fixed point so that 0.995 with 2 decimals prints 1.00, never 0.100.
      const float scaled = value * static_cast<float>(readPow10(&kPow10[9 - decimals])) + 0.5f;
      memcpy(&bits, &scaled, sizeof bits);
      uint8_t zeros = 0;
      uint32_t fixed;
      if (bits >= kBits4e9) {  // too large for 32 bits with its decimals: whole part, zeros
        fixed = static_cast<uint32_t>(value);
        zeros = decimals;
        decimals = 0;
      } else {
        fixed = static_cast<uint32_t>(scaled);
        if (fixed == 0) out = buf;  // no "-0.00"
      }
      out += formatFixed(fixed, decimals, out);
      if (zeros) *out++ = '.';
      for (; zeros > 0; --zeros) *out++ = '0';
      return static_cast<uint8_t>(out - buf);
    }
  }
  for (uint8_t i = 0; i < 3; ++i) *out++ = readProgmemChar(special_P + i);
  return static_cast<uint8_t>(out - buf);
}

// --- Line assembly -----------------------------------------------------------------------

bool LineAssembler::add(char c) {
  if (c == '\n' || c == '\r') {
    buffer_[length_] = '\0';
    return true;
  }
  if (length_ < kMaxLineLength) {
    buffer_[length_++] = c;
  } else {
    overflowed_ = true;
  }
  return false;
}

// --- Protocol ----------------------------------------------------------------------------

Protocol::Protocol(Controller& controller, TextSink& out, ByteStore* store, uint16_t store_base)
    : controller_(controller),
      out_(out),
      store_(store),
      store_base_(store_base),
      expected_sequence_(0),
      sequence_started_(false),
      strict_(false),
      reply_has_sequence_(false),
      reply_has_checksum_(false),
      reply_checksum_(0),
      reply_sequence_(0),
      calibration_source_(CalibrationStatus::kAbsent) {}

void Protocol::put(const char* text, uint8_t length) {
  reply_checksum_ = static_cast<uint8_t>(reply_checksum_ ^ lineChecksum(text, length));
  out_.write(text, length);
}

void Protocol::putChar(char c) { put(&c, 1); }

void Protocol::putP(const char* text_P) {
  char chunk[16];
  uint8_t n = 0;
  for (;;) {
    const char c = readProgmemChar(text_P++);
    if (c == '\0') break;
    chunk[n++] = c;
    if (n == sizeof chunk) {
      put(chunk, n);
      n = 0;
    }
  }
  if (n) put(chunk, n);
}

void Protocol::putUint(uint32_t value) {
  char buf[11];
  put(buf, formatUint(value, buf));
}

void Protocol::putFloat(float value, uint8_t decimals) {
  char buf[16];
  put(buf, formatFloat(value, decimals, buf));
}

void Protocol::putKey(const char* key_P) { putP(key_P); }

void Protocol::beginReply(bool ok) {
  reply_checksum_ = 0;
  if (ok) {
    putP(kOk);
    if (reply_has_sequence_) {
      putChar(' ');
      putChar('#');
      putUint(reply_sequence_);
    }
  } else {
    putP(kError);
    if (reply_has_sequence_) {
      putChar('#');
      putUint(reply_sequence_);
      putChar(' ');
    }
  }
}

void Protocol::endReply() {
  // Answers to a checksummed line carry a checksum too, computed the same way.
  if (reply_has_checksum_) {
    const uint8_t x = reply_checksum_;
    const char hex[] = {'*', "0123456789ABCDEF"[x >> 4], "0123456789ABCDEF"[x & 15]};
    out_.write(hex, 3);
  }
  char eol[2];
  eol[0] = readProgmemChar(kEol);
  eol[1] = readProgmemChar(kEol + 1);
  out_.write(eol, 2);
}

void Protocol::fail(const char* reason_P, uint8_t field) {
  beginReply(false);
  putP(reason_P);
  if (field) {
    putP(kField);
    putUint(field);
    putChar(')');
  }
  endReply();
}

void Protocol::failStatus(Status status, uint8_t field) { fail(statusText_P(status), field); }

bool Protocol::intField(const Command& cmd, uint8_t i, int32_t lo, int32_t hi, int32_t& out) {
  if (!cmd.isNumber(i)) {
    fail(parseErrorText_P(ParseError::kBadNumber), static_cast<uint8_t>(i + 1));
    return false;
  }
  const float x = cmd.fields[i].number;
  if (!isInteger(x)) {
    fail(parseErrorText_P(ParseError::kBadNumber), static_cast<uint8_t>(i + 1));
    return false;
  }
  if (!(x >= static_cast<float>(lo) && x <= static_cast<float>(hi))) {
    failStatus(Status::kOutOfRange, static_cast<uint8_t>(i + 1));
    return false;
  }
  out = static_cast<int32_t>(x);
  return true;
}

ENDO_NOINLINE Status Protocol::begin(uint32_t now_ms) {
  const Status status = controller_.begin(now_ms);
  if (status == Status::kBusError) {
    reply_has_checksum_ = false;
    putP(kWarnNoBoard);
    endReply();
  }
  calibration_source_ = CalibrationStatus::kAbsent;
  if (store_ != 0) {
    Calibration calibration;
    calibration_source_ = controller_.readCalibration(*store_, store_base_, calibration);
    if (calibration_source_ == CalibrationStatus::kOk) {
      controller_.setCalibration(calibration, now_ms);
    }
  }
  reply_has_checksum_ = false;
  if (calibration_source_ != CalibrationStatus::kOk) {
    putP(kWarnCal);
    putP(calibrationStatusText_P(calibration_source_));
    putP(kUsingDefaults);
    endReply();
  }
  putP(kInfoReady);
  endReply();
  return status;
}

void Protocol::receive(char c, uint32_t now_ms) {
  if (!assembler_.add(c)) return;
  if (assembler_.overflowed()) {
    controller_.feedWatchdog(now_ms);
    reply_has_sequence_ = false;
    reply_has_checksum_ = false;
    fail(parseErrorText_P(ParseError::kLineTooLong));
  } else {
    handleLine(assembler_.line(), assembler_.length(), now_ms);
  }
  assembler_.clear();
}

Event Protocol::update(uint32_t now_ms) {
  const Event event = controller_.update(now_ms);
  reply_has_checksum_ = false;
  if (event == Event::kWatchdog) {
    putP(kWarnWatchdog);
    putUint(controller_.watchdogTimeout());
    putP(kMs);
    putChar(',');
    putChar(' ');
    putP(controller_.watchdogAction() == SafeAction::kRelax ? kRelaxed : kHolding);
    endReply();
  } else if (event == Event::kBusError) {
    putP(kWarnI2c);
    endReply();
  }
  return event;
}

void Protocol::handleLine(const char* line, uint8_t length, uint32_t now_ms) {
  Command cmd;
  const ParseError error = parseCommand(line, length, cmd);
  if (error == ParseError::kEmpty) return;
  controller_.feedWatchdog(now_ms);
  reply_has_checksum_ = cmd.has_checksum;
  reply_has_sequence_ = cmd.has_sequence;
  reply_sequence_ = cmd.sequence;
  if (error != ParseError::kNone) {
    if (error == ParseError::kBadChecksum || error == ParseError::kBadSequence) {
      reply_has_sequence_ = false;  // not to be trusted from a corrupt line
    }
    fail(parseErrorText_P(error), error == ParseError::kBadNumber ? cmd.bad_field : 0);
    return;
  }
  if (strict_ && (!cmd.has_checksum || !cmd.has_sequence) && cmd.id != CommandId::kStrict) {
    fail(kStrictNeeds);
    return;
  }
  if (cmd.has_sequence) {
    // #0 (re)starts the count; otherwise each numbered line must follow the last one. The
    // count advances for every intact line, accepted or not, so a gap means a lost line.
    if (cmd.sequence != 0 && sequence_started_ && cmd.sequence != expected_sequence_) {
      beginReply(false);
      putP(kSequence);
      putUint(expected_sequence_);
      endReply();
      return;
    }
    sequence_started_ = true;
    expected_sequence_ = static_cast<uint16_t>(cmd.sequence + 1u);
  }
  execute(cmd, now_ms);
}

void Protocol::putMove(Status status) {
  if (status != Status::kOk) {
    failStatus(status);
    return;
  }
  beginReply(true);
  putP(kMove);
  putUint(controller_.moveDuration());
  putP(kMs);
  if (controller_.lastClamped()) {
    putP(kClamped);
    putUint(controller_.lastClamped());
  }
  endReply();
}

bool Protocol::readBend(const Command& cmd, uint8_t field, uint8_t segment, Pose& pose) {
  for (uint8_t f = field; f <= field + 1; ++f) {
    if (!cmd.isNumber(f)) {
      fail(parseErrorText_P(ParseError::kBadNumber), static_cast<uint8_t>(f + 1));
      return false;
    }
  }
  const float t1 = cmd.fields[field].number;
  const float t2 = cmd.fields[field + 1].number;
  if (!(t1 >= -360.0f && t1 <= 360.0f)) {
    failStatus(Status::kOutOfRange, static_cast<uint8_t>(field + 1));
    return false;
  }
  // The controller checks theta2 too; checking here names the field in the answer.
  if (!(t2 >= 0.0f && t2 * kRadPerDeg <= controller_.maxBend_rad(segment) + 1e-5f)) {
    failStatus(Status::kOutOfRange, static_cast<uint8_t>(field + 2));
    return false;
  }
  pose.theta1_rad[segment] = t1 * kRadPerDeg;
  pose.theta2_rad[segment] = t2 * kRadPerDeg;
  return true;
}

void Protocol::putBends(uint8_t first, uint8_t last) {
  if (!controller_.poseKnown()) {
    fail(kUnknownPose);
    return;
  }
  beginReply(true);
  for (uint8_t i = first; i <= last; ++i) {
    putChar(' ');
    putFloat(controller_.pose().theta1_rad[i] * kDegPerRad, 2);
    putChar(' ');
    putFloat(controller_.pose().theta2_rad[i] * kDegPerRad, 2);
  }
  endReply();
}

// Out of line: inlined into execute() its locals would share one frame with every other
// command's, deepening the pose path's stack on the Uno.
ENDO_NOINLINE void Protocol::doPose(const Command& cmd, uint32_t now_ms) {
  // "pose T1 T2 ..." (every segment) and "segment I T1 T2" share this path: a segment command
  // edits a copy of the commanded pose, so both are applied whole or not at all.
  const uint8_t n = controller_.segmentCount();
  const bool whole = cmd.id == CommandId::kPose;
  uint8_t first = 0;
  uint8_t last = static_cast<uint8_t>(n - 1);
  if (!whole) {
    int32_t segment;
    if (!intField(cmd, 0, 0, n - 1, segment)) return;
    first = last = static_cast<uint8_t>(segment);
  }
  const uint8_t offset = whole ? 0 : 1;
  if (cmd.field_count == offset) {
    putBends(first, last);
    return;
  }
  const uint8_t needed = static_cast<uint8_t>(offset + 2 * (last - first + 1));
  if (cmd.field_count != needed) {
    fail(parseErrorText_P(cmd.field_count < needed ? ParseError::kTooFewFields
                                                   : ParseError::kTooManyFields));
    return;
  }
  Pose pose = controller_.poseKnown() ? controller_.pose() : straightPose();
  for (uint8_t i = first; i <= last; ++i) {
    if (!readBend(cmd, static_cast<uint8_t>(offset + 2 * (i - first)), i, pose)) return;
  }
  const Status status = controller_.setPose(pose, now_ms);
  if (status != Status::kOk) {
    failStatus(status);
    return;
  }
  putMove(status);
}

ENDO_NOINLINE void Protocol::doServo(const Command& cmd, uint32_t now_ms, bool pulse) {
  int32_t channel;
  if (!intField(cmd, 0, 0, 15, channel)) return;
  uint8_t index;
  if (!controller_.servoIndex(static_cast<uint8_t>(channel), index)) {
    failStatus(Status::kNoSuchServo, 1);
    return;
  }
  ServoConfig servo;
  controller_.servoConfig(index, servo);
  if (cmd.field_count == 1) {
    const float angle = controller_.servoAngle_deg(index, now_ms);
    beginReply(true);
    putP(kAngle);
    putFloat(angle, 2);
    putP(kTarget);
    putFloat(controller_.servoTarget_deg(index), 2);
    putP(kPulse);
    putFloat(servoAngleToPulse_us(servo, angle), 1);
    putP(kTicks);
    putUint(controller_.servoTicks(index, now_ms));
    endReply();
    return;
  }
  if (!cmd.isNumber(1)) {
    fail(parseErrorText_P(ParseError::kBadNumber), 2);
    return;
  }
  const float value = cmd.fields[1].number;
  Status status;
  if (pulse) {
    status = controller_.setServoPulse(static_cast<uint8_t>(channel), value, now_ms);
  } else {
    status = controller_.setServoAngle(static_cast<uint8_t>(channel), value, now_ms);
  }
  if (status != Status::kOk) {
    failStatus(status, status == Status::kOutOfRange ? 2 : 0);
    return;
  }
  putMove(status);
}

ENDO_NOINLINE void Protocol::doGripper(const Command& cmd, uint32_t now_ms) {
  if (!controller_.hasGripper()) {
    failStatus(Status::kNoGripper);
    return;
  }
  const uint8_t index = controller_.tendonServoCount();
  ServoConfig servo;
  controller_.servoConfig(index, servo);
  if (cmd.field_count == 0) {
    beginReply(true);
    putP(kAngle);
    putFloat(controller_.servoAngle_deg(index, now_ms), 2);
    putP(kTarget);
    putFloat(controller_.servoTarget_deg(index), 2);
    endReply();
    return;
  }
  GripperConfig gripper;
  controller_.gripperConfig(gripper);
  float angle;
  if (cmd.isWord(0, Word::kOpen)) {
    angle = gripper.open_deg;
  } else if (cmd.isWord(0, Word::kClose)) {
    angle = gripper.closed_deg;
  } else if (cmd.isNumber(0)) {
    angle = cmd.fields[0].number;
  } else {
    fail(parseErrorText_P(ParseError::kBadNumber), 1);
    return;
  }
  const Status status = controller_.setGripper(angle, now_ms);
  if (status != Status::kOk) {
    failStatus(status, status == Status::kOutOfRange ? 1 : 0);
    return;
  }
  putMove(status);
}

ENDO_NOINLINE void Protocol::doLimits(const Command& cmd, uint32_t now_ms) {
  (void)now_ms;
  uint8_t first = 0;
  uint8_t last = static_cast<uint8_t>(controller_.servoCount() - 1);
  if (cmd.field_count == 1) {
    int32_t channel;
    if (!intField(cmd, 0, 0, 15, channel)) return;
    uint8_t index;
    if (!controller_.servoIndex(static_cast<uint8_t>(channel), index)) {
      failStatus(Status::kNoSuchServo, 1);
      return;
    }
    first = last = index;
  }
  beginReply(true);
  for (uint8_t s = first; s <= last; ++s) {
    ServoConfig servo;
    controller_.servoConfig(s, servo);
    putP(kCh);
    putUint(servo.channel);
    putP(kMin);
    putFloat(servo.min_angle_deg, 1);
    putP(kMax);
    putFloat(servo.max_angle_deg, 1);
    putP(kZero);
    putFloat(servo.zero_deg, 2);
    putP(kDir);
    if (servo.direction < 0) putChar('-');
    putChar('1');
  }
  endReply();
}

ENDO_NOINLINE void Protocol::doStatus(uint32_t now_ms) {
  beginReply(true);
  putP(kState);
  const MotionState state = controller_.state();
  putP(state == MotionState::kMoving ? kMoving
                                     : (state == MotionState::kHolding ? kHolding : kRelaxed));
  putP(kMapping);
  putP(controller_.mapping() == Mapping::kPaper ? wordName_P(Word::kPaper) : wordName_P(Word::kCc));
  putP(kSpeed);
  putFloat(controller_.maxSpeed(), 1);
  putP(kDuration);
  putUint(controller_.duration());
  putP(kRemaining);  // time left in the move, for a program that waits for arrival
  putUint(controller_.remaining_ms(now_ms));
  putP(kClampedKey);
  putUint(controller_.lastClamped());
  putP(kWatchdog);
  if (controller_.watchdogTimeout() == 0) {
    putP(kOff);
  } else {
    putUint(controller_.watchdogTimeout());
    putChar(',');
    putP(controller_.watchdogAction() == SafeAction::kRelax ? wordName_P(Word::kRelax)
                                                            : wordName_P(Word::kHold));
    if (controller_.watchdogTripped()) putP(kTripped);
  }
  putP(kI2cErrors);
  putUint(controller_.busErrors());
  putP(kCalSource);
  putP(calibration_source_ == CalibrationStatus::kOk ? wordName_P(Word::kLoad) : kDefaults);
  putP(kStrict);
  putP(strict_ ? kOn : kOff);
  if (sequence_started_) {
    putP(kNextSeq);
    putUint(expected_sequence_);
  }
  endReply();
}

ENDO_NOINLINE void Protocol::doCal(const Command& cmd, uint32_t now_ms) {
  const Word sub = cmd.fields[0].word;
  Calibration calibration = controller_.calibration();
  if (sub == Word::kShow && cmd.field_count == 1) {
    beginReply(true);
    putP(kOsc);
    putUint(calibration.oscillator_hz);
    putP(kPrescale);
    putUint(controller_.prescale());
    putP(kCalSource);
    putP(calibration_source_ == CalibrationStatus::kOk ? wordName_P(Word::kLoad) : kDefaults);
    endReply();
    return;
  }
  if (sub == Word::kSave || sub == Word::kLoad || sub == Word::kReset) {
    if (cmd.field_count != 1) {
      fail(parseErrorText_P(ParseError::kTooManyFields));
      return;
    }
    if (sub == Word::kReset) {
      Calibration defaults;
      controller_.defaultCalibration(defaults);
      const Status status = controller_.setCalibration(defaults, now_ms);
      if (status != Status::kOk) {
        failStatus(status);
        return;
      }
      calibration_source_ = CalibrationStatus::kAbsent;
      beginReply(true);
      endReply();
      return;
    }
    if (store_ == 0) {
      fail(kNoStore);
      return;
    }
    if (sub == Word::kSave) {
      const CalibrationStatus st = saveCalibration(*store_, store_base_, calibration);
      if (st != CalibrationStatus::kOk) {
        fail(calibrationStatusText_P(st));
        return;
      }
      calibration_source_ = CalibrationStatus::kOk;
      beginReply(true);
      putP(kSaved);
      putUint(calibrationRecordSize(calibration.servo_count));
      putP(kBytes);
      endReply();
      return;
    }
    Calibration loaded;
    const CalibrationStatus st = controller_.readCalibration(*store_, store_base_, loaded);
    if (st != CalibrationStatus::kOk) {
      fail(calibrationStatusText_P(st));  // nothing changed: the calibration in use stays
      return;
    }
    calibration_source_ = CalibrationStatus::kOk;
    putMove(controller_.setCalibration(loaded, now_ms));
    return;
  }
  if (sub == Word::kOsc) {
    if (cmd.field_count != 2) {
      fail(parseErrorText_P(cmd.field_count < 2 ? ParseError::kTooFewFields
                                                : ParseError::kTooManyFields));
      return;
    }
    int32_t hz;
    if (!intField(cmd, 1, static_cast<int32_t>(kMinOscillator_hz),
                  static_cast<int32_t>(kMaxOscillator_hz), hz)) {
      return;
    }
    calibration.oscillator_hz = static_cast<uint32_t>(hz);
    const Status status = controller_.setCalibration(calibration, now_ms);
    if (status == Status::kOutOfRange) {
      failStatus(status, 2);
      return;
    }
    beginReply(true);
    putP(kPrescale);
    putUint(controller_.prescale());
    endReply();
    return;
  }
  if (sub != Word::kJog && sub != Word::kZero && sub != Word::kDir && sub != Word::kShow) {
    fail(kCalNeeds);
    return;
  }
  // Per-servo subcommands: cal show CH | cal jog CH DELTA | cal zero CH [ANGLE] | cal dir CH +-1
  if (cmd.field_count < 2) {
    fail(parseErrorText_P(ParseError::kTooFewFields));
    return;
  }
  int32_t channel;
  if (!intField(cmd, 1, 0, 15, channel)) return;
  uint8_t index;
  if (!controller_.servoIndex(static_cast<uint8_t>(channel), index)) {
    failStatus(Status::kNoSuchServo, 2);
    return;
  }
  if (index >= calibration.servo_count) {
    fail(kNotTendon, 2);
    return;
  }
  if (sub == Word::kShow) {
    if (cmd.field_count != 2) {
      fail(parseErrorText_P(ParseError::kTooManyFields));
      return;
    }
    beginReply(true);
    putP(kCh);
    putUint(static_cast<uint32_t>(channel));
    putP(kZero);
    putFloat(calibration.zero_deg[index], 2);
    putP(kDir);
    if (calibration.direction[index] < 0) putChar('-');
    putChar('1');
    putP(kAngle);
    putFloat(controller_.servoTarget_deg(index), 2);
    endReply();
    return;
  }
  if (sub == Word::kJog) {
    if (cmd.field_count != 3) {
      fail(parseErrorText_P(ParseError::kTooFewFields));
      return;
    }
    if (!cmd.isNumber(2)) {
      fail(parseErrorText_P(ParseError::kBadNumber), 3);
      return;
    }
    const float delta = cmd.fields[2].number;
    if (!(delta >= -30.0f && delta <= 30.0f)) {  // a jog is a small step
      failStatus(Status::kOutOfRange, 3);
      return;
    }
    const float target = controller_.servoTarget_deg(index) + delta;
    const Status status = controller_.setServoAngle(static_cast<uint8_t>(channel), target, now_ms);
    if (status != Status::kOk) {
      failStatus(status, 3);
      return;
    }
    beginReply(true);
    putP(kAngle);
    putFloat(target, 2);
    endReply();
    return;
  }
  if (sub == Word::kZero) {
    float zero = controller_.servoTarget_deg(index);
    if (cmd.field_count == 3) {
      if (!cmd.isNumber(2)) {
        fail(parseErrorText_P(ParseError::kBadNumber), 3);
        return;
      }
      zero = cmd.fields[2].number;
    }
    calibration.zero_deg[index] = zero;
    const Status status = controller_.setCalibration(calibration, now_ms);
    if (status == Status::kOutOfRange) {
      failStatus(status, 3);
      return;
    }
    beginReply(true);
    putP(kZero);
    putFloat(zero, 2);
    endReply();
    return;
  }
  // dir
  if (cmd.field_count != 3) {
    fail(parseErrorText_P(ParseError::kTooFewFields));
    return;
  }
  int32_t dir;
  if (!intField(cmd, 2, -1, 1, dir)) return;
  if (dir == 0) {
    failStatus(Status::kOutOfRange, 3);
    return;
  }
  calibration.direction[index] = static_cast<int8_t>(dir);
  const Status status = controller_.setCalibration(calibration, now_ms);
  if (status == Status::kOutOfRange) {
    failStatus(status, 3);
    return;
  }
  beginReply(true);
  endReply();
}

ENDO_NOINLINE void Protocol::doWatchdog(const Command& cmd, uint32_t now_ms) {
  if (cmd.field_count == 0) {
    beginReply(true);
    putChar(' ');
    if (controller_.watchdogTimeout() == 0) {
      putP(kOff);
    } else {
      putUint(controller_.watchdogTimeout());
      putChar(' ');
      putP(controller_.watchdogAction() == SafeAction::kRelax ? wordName_P(Word::kRelax)
                                                              : wordName_P(Word::kHold));
    }
    endReply();
    return;
  }
  if (cmd.isWord(0, Word::kOff)) {
    if (cmd.field_count != 1) {
      fail(parseErrorText_P(ParseError::kTooManyFields));
      return;
    }
    controller_.setWatchdog(0, SafeAction::kHold, now_ms);
    beginReply(true);
    endReply();
    return;
  }
  if (!cmd.isNumber(0)) {
    fail(kWatchdogNeeds);
    return;
  }
  int32_t timeout;
  if (!intField(cmd, 0, 50, 60000, timeout)) return;
  SafeAction action = SafeAction::kHold;
  if (cmd.field_count == 2) {
    if (cmd.isWord(1, Word::kRelax)) {
      action = SafeAction::kRelax;
    } else if (!cmd.isWord(1, Word::kHold)) {
      fail(kWatchdogNeeds);
      return;
    }
  }
  controller_.setWatchdog(static_cast<uint32_t>(timeout), action, now_ms);
  beginReply(true);
  endReply();
}

void Protocol::execute(const Command& cmd, uint32_t now_ms) {
  switch (cmd.id) {
    case CommandId::kHelp:
      beginReply(true);
      putP(kCommands);
      for (uint8_t id = 0; id < static_cast<uint8_t>(CommandId::kCount); ++id) {
        putChar(' ');
        putP(commandName_P(static_cast<CommandId>(id)));
      }
      endReply();
      return;
    case CommandId::kVersion:
      beginReply(true);
      putP(kVersion);
      putUint(ENDO_PROTOCOL_VERSION);
      putP(kSegments);
      putUint(controller_.segmentCount());
      putP(kServos);
      putUint(controller_.servoCount());
      endReply();
      return;
    case CommandId::kPose:
    case CommandId::kSegment:
      doPose(cmd, now_ms);
      return;
    case CommandId::kServo:
      doServo(cmd, now_ms, false);
      return;
    case CommandId::kPulse:
      doServo(cmd, now_ms, true);
      return;
    case CommandId::kGripper:
      doGripper(cmd, now_ms);
      return;
    case CommandId::kSpeed:
      if (cmd.field_count == 0) {
        beginReply(true);
        putChar(' ');
        putFloat(controller_.maxSpeed(), 1);
        endReply();
      } else if (!cmd.isNumber(0)) {
        fail(parseErrorText_P(ParseError::kBadNumber), 1);
      } else if (controller_.setMaxSpeed(cmd.fields[0].number) != Status::kOk) {
        failStatus(Status::kOutOfRange, 1);
      } else {
        beginReply(true);
        endReply();
      }
      return;
    case CommandId::kDuration:
      if (cmd.field_count == 0) {
        beginReply(true);
        putChar(' ');
        putUint(controller_.duration());
        endReply();
      } else {
        int32_t ms;
        if (!intField(cmd, 0, 0, static_cast<int32_t>(kMaxDuration_ms), ms)) return;
        controller_.setDuration(static_cast<uint32_t>(ms));
        beginReply(true);
        endReply();
      }
      return;
    case CommandId::kMapping:
      if (cmd.field_count == 0) {
        beginReply(true);
        putChar(' ');
        putP(controller_.mapping() == Mapping::kPaper ? wordName_P(Word::kPaper)
                                                      : wordName_P(Word::kCc));
        endReply();
      } else if (cmd.isWord(0, Word::kPaper) || cmd.isWord(0, Word::kCc)) {
        controller_.setMapping(cmd.isWord(0, Word::kPaper) ? Mapping::kPaper
                                                           : Mapping::kConstantCurvature);
        beginReply(true);
        endReply();
      } else {
        fail(kExpected, 1);
      }
      return;
    case CommandId::kStop: {
      const Status status = controller_.stop(now_ms);
      if (status != Status::kOk) {
        failStatus(status);
      } else {
        beginReply(true);
        endReply();
      }
      return;
    }
    case CommandId::kRelax: {
      const Status status = controller_.relax();
      if (status != Status::kOk) {
        failStatus(status);
      } else {
        beginReply(true);
        endReply();
      }
      return;
    }
    case CommandId::kStatus:
      doStatus(now_ms);
      return;
    case CommandId::kLimits:
      doLimits(cmd, now_ms);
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
    case CommandId::kStrict:
      if (cmd.field_count == 0) {
        beginReply(true);
        putChar(' ');
        putP(strict_ ? kOn : kOff);
        endReply();
      } else if (cmd.isWord(0, Word::kOn) || cmd.isWord(0, Word::kOff)) {
        strict_ = cmd.isWord(0, Word::kOn);
        beginReply(true);
        endReply();
      } else {
        fail(kExpected, 1);
      }
      return;
    case CommandId::kCount:
      break;
  }
  fail(parseErrorText_P(ParseError::kUnknownCommand));
}

}  // namespace endo
