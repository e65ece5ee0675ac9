/**
 * @file command_parser.h
 * @brief Splits one line of the ENDO serial protocol into a command and its fields.
 *
 * Grammar (docs/protocol.md has the full description):
 *
 *     line     = [ "#" seq " " ] command { " " field } [ "*" hh ]
 *     field    = number | word
 *     number   = [ "+" | "-" ] digits [ "." [ digits ] ] | [ "+" | "-" ] "." digits
 *
 * Fields are separated by spaces, tabs or commas; keywords are case-insensitive. The checksum
 * hh is two hex digits, the XOR of every character before the '*' (as in NMEA 0183), so a
 * corrupted line is detected; the sequence number lets a program detect a dropped line.
 *
 * The parser is pure: it never touches the robot. Whether a field is in range is decided by
 * the protocol (protocol.h), which applies a command only when every field is valid.
 */
#ifndef ENDO_CORE_COMMAND_PARSER_H
#define ENDO_CORE_COMMAND_PARSER_H

#include <stdint.h>

namespace endo {

/// Longest accepted line, without its terminator. A full 3-segment pose with a sequence
/// number and a checksum takes about 60 characters.
const uint8_t kMaxLineLength = 80;
/// Most fields after the command word.
const uint8_t kMaxFields = 8;

/// The protocol's commands (names in commandName()).
enum class CommandId : uint8_t {
  kHelp = 0,
  kVersion,
  kPose,
  kSegment,
  kServo,
  kPulse,
  kGripper,
  kSpeed,
  kDuration,
  kMapping,
  kStop,
  kRelax,
  kStatus,
  kLimits,
  kCal,
  kWatchdog,
  kStrict,
  kCount  ///< number of commands, not a command
};

/// Words that may appear as fields.
enum class Word : uint8_t {
  kNone = 0,  ///< the field is a number
  kOpen,
  kClose,
  kHold,
  kRelax,
  kPaper,
  kCc,
  kOn,
  kOff,
  kShow,
  kJog,
  kZero,
  kDir,
  kSave,
  kLoad,
  kReset,
  kOsc,
  kCount  ///< number of words, not a word
};

/// Why a line was rejected by the parser.
enum class ParseError : uint8_t {
  kNone = 0,
  kEmpty,           ///< blank line: empty or only spaces and tabs (ignored, not answered)
  kLineTooLong,     ///< more than kMaxLineLength characters
  kBadCharacter,    ///< a control or non-ASCII character
  kUnknownCommand,  ///< first word is not a command
  kBadNumber,       ///< a field is neither a number nor a known word
  kTooManyFields,
  kTooFewFields,
  kBadChecksum,  ///< '*' not followed by exactly two hex digits, or the XOR differs
  kBadSequence,  ///< '#' not followed by a number 0..65535
  kInputLost     ///< bytes of the line were lost on the way in (receive buffer full)
};

/**
 * A decimal number as typed: mantissa / 10^decimals, exactly (e.g. "-12.50" is -1250 / 10^2).
 * The pose path turns it into binary angles with integers only (binaryFromDegrees).
 */
struct Decimal {
  int32_t mantissa;  ///< at most 9 digits
  uint8_t decimals;  ///< digits after the point, 0..9
};

/// One field: a number, or a word when word != Word::kNone.
struct Field {
  Word word;
  Decimal number;
};

/// A parsed line.
struct Command {
  CommandId id;
  uint8_t field_count;
  Field fields[kMaxFields];
  bool has_sequence;
  uint16_t sequence;
  bool has_checksum;
  uint8_t bad_field;  ///< with ParseError::kBadNumber: 1-based index of the offending field

  /// True when field i exists and is a number.
  bool isNumber(uint8_t i) const { return i < field_count && fields[i].word == Word::kNone; }
  /// True when field i exists and is the word w.
  bool isWord(uint8_t i, Word w) const { return i < field_count && fields[i].word == w; }
};

/**
 * Parses one line (without its terminator).
 * @param line   the characters; need not be NUL-terminated
 * @param length number of characters
 * @param out    the command; meaningful only when the result is ParseError::kNone, except
 *               that out.has_sequence/out.sequence are filled as soon as they are read, so an
 *               error reply can still carry the sequence number
 */
ParseError parseCommand(const char* line, uint8_t length, Command& out);

/**
 * Parses a decimal number: optional sign, digits, optional fraction; no exponent, at most 9
 * digits. Returns false (and leaves value alone) for anything else.
 */
bool parseNumber(const char* text, uint8_t length, Decimal& value);

/// XOR of the characters, as the checksum field expects.
uint8_t lineChecksum(const char* text, uint8_t length);

/// Name of a command in program memory (e.g. "pose"); read it with readProgmemChar.
const char* commandName_P(CommandId id);

/// Name of a word in program memory (e.g. "hold").
const char* wordName_P(Word word);

/// Reason text in program memory, as sent after "error: ".
const char* parseErrorText_P(ParseError error);

/// The string after the first n of a list of NUL-terminated strings stored back to back in
/// program memory (n = 0: the first).
const char* nthString_P(const char* strings_P, uint8_t n);

}  // namespace endo

#endif  // ENDO_CORE_COMMAND_PARSER_H
