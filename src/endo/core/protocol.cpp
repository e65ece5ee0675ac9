// The protocol's line handling: characters into lines, lines checked (checksum, sequence,
// strict mode) and handed to the command handlers (protocol_commands.cpp), whose answers the
// reply writer (protocol_reply.cpp) puts together.
#include "protocol.h"

#include "protocol_texts.h"

namespace endo {

using namespace text;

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
      calibration_source_(CalibrationStatus::kAbsent),
      inflight_budget_(kDefaultInflightBudget) {}

ENDO_NOINLINE Status Protocol::begin(uint32_t now_ms) {
  const Status status = controller_.begin(now_ms);
  reply_has_checksum_ = false;
  if (status == Status::kBusError) {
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
  if (calibration_source_ != CalibrationStatus::kOk) {
    putP(kWarnCal);
    putP(calibrationStatusText_P(calibration_source_));
    putP(kUsingDefaults);
    endReply();
  }
  putP(kInfo);  // the capability line, as "version" answers it
  putCapabilities();
  endReply();
  putP(kInfoReady);
  endReply();
  return status;
}

void Protocol::receive(char c, uint32_t now_ms) {
  if (!assembler_.add(c)) return;
  if (assembler_.overflowed() || assembler_.lost()) {
    // A damaged line: nothing of it is trusted, not even its number (the host resends it).
    controller_.feedWatchdog(now_ms);
    reply_has_sequence_ = false;
    reply_has_checksum_ = false;
    failParse(assembler_.lost() ? ParseError::kInputLost : ParseError::kLineTooLong);
  } else {
    handleLine(assembler_.line(), assembler_.length(), now_ms);
  }
  assembler_.clear();
}

Event Protocol::update(uint32_t now_ms) {
  const Event event = controller_.update(now_ms);
  reply_has_checksum_ = false;
  if (event == Event::kWatchdog) {
    putKeyUint(kWarnWatchdog, controller_.watchdogTimeout());
    putP(kMsComma);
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
  // Any line shows the host is alive, except "status": a host that only polls may be stuck,
  // and status must be able to show the watchdog tripped.
  if (error != ParseError::kNone || cmd.id != CommandId::kStatus) controller_.feedWatchdog(now_ms);
  reply_has_checksum_ = cmd.has_checksum;
  reply_has_sequence_ = cmd.has_sequence;
  reply_sequence_ = cmd.sequence;
  if (error == ParseError::kBadChecksum || error == ParseError::kBadSequence ||
      error == ParseError::kBadCharacter || error == ParseError::kLineTooLong) {
    reply_has_sequence_ = false;  // a damaged line: its number is not to be trusted
    failParse(error);
    return;
  }
  if (strict_ && cmd.has_sequence && !cmd.has_checksum && cmd.id != CommandId::kStrict) {
    // Strict mode: a numbered line without its checksum cannot be known to be intact (a
    // corrupted terminator splits "#5 pose ...*HH" into "#5 po" and "se ...*HH"), so it is
    // refused like a damaged line: its number is not used up and the answer does not repeat it.
    reply_has_sequence_ = false;
    fail(kStrictNeeds);
    return;
  }
  if (cmd.has_sequence) {
    // #0 (re)starts the count; otherwise each numbered line must follow the last one. Every
    // intact numbered line uses up its number, whatever the refusal that follows (unknown
    // command, bad number, field counts, strict mode, range), so a gap means a lost line.
    if (cmd.sequence != 0 && sequence_started_ && cmd.sequence != expected_sequence_) {
      beginReply(false);
      putKeyUint(kSequence, expected_sequence_);
      endReply();
      return;
    }
    sequence_started_ = true;
    expected_sequence_ = static_cast<uint16_t>(cmd.sequence + 1u);
  }
  if (error != ParseError::kNone) {
    failParse(error, cmd.bad_field);  // bad_field is 0 unless the error is kBadNumber
    return;
  }
  if (strict_ && (!cmd.has_checksum || !cmd.has_sequence) && cmd.id != CommandId::kStrict) {
    fail(kStrictNeeds);
    return;
  }
  execute(cmd, now_ms);
}
}  // namespace endo
