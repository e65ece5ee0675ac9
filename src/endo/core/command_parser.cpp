#include "command_parser.h"

#include "progmem.h"

namespace endo {

namespace {

// Command names (in CommandId order), words (in Word order, kNone's empty name first) and
// reason texts (in ParseError order from kEmpty), each a list of NUL-terminated strings back
// to back: no padding to the longest name, no table of pointers. Kept in flash: on the Uno
// every string literal would otherwise be copied into the 2 KB of RAM at start-up.
const char kCommandNames[] ENDO_PROGMEM =
    "help\0version\0pose\0segment\0servo\0pulse\0gripper\0speed\0duration\0mapping\0stop\0"
    "relax\0status\0limits\0cal\0watchdog\0strict";

// Fields a command takes: minimum in the high nibble, maximum in the low one.
const uint8_t kFieldCounts[static_cast<uint8_t>(CommandId::kCount)] ENDO_PROGMEM = {
    0x00, 0x00, kMaxFields, 0x13, 0x12, 0x12, 0x01, 0x01, 0x01,
    0x01, 0x00, 0x00,       0x00, 0x01, 0x13, 0x02, 0x01};

const char kWordNames[] ENDO_PROGMEM =
    "\0open\0close\0hold\0relax\0paper\0cc\0on\0off\0show\0jog\0zero\0dir\0save\0load\0reset\0osc";

const char kParseErrorTexts[] ENDO_PROGMEM =
    "empty line\0line too long\0bad character\0unknown command\0bad number\0too many "
    "fields\0too few fields\0bad checksum\0bad sequence number\0input lost";

bool isSeparator(char c) { return c == ' ' || c == '\t' || c == ','; }

char toLower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

int8_t hexValue(char c) {
  if (c >= '0' && c <= '9') return static_cast<int8_t>(c - '0');
  c = toLower(c);
  if (c >= 'a' && c <= 'f') return static_cast<int8_t>(c - 'a' + 10);
  return -1;
}

// Index of text[0..length) in a list of `count` names (nthString_P), ignoring case; count
// when it is none of them.
uint8_t findName(const char* text, uint8_t length, const char* names_P, uint8_t count) {
  uint8_t i = 0;
  uint8_t k = 0;  // characters of the name read so far
  bool match = true;
  for (;;) {
    const char c = readProgmemChar(names_P++);
    if (c == '\0') {
      if (match && k == length) return i;
      if (++i == count) return i;
      k = 0;
      match = true;
    } else {
      if (k >= length || toLower(text[k]) != c) match = false;
      ++k;
    }
  }
}

// Skips the separators at p; returns the length of the token that starts there (0: none
// before end).
uint8_t nextToken(const char*& p, const char* end) {
  while (p < end && isSeparator(*p)) ++p;
  const char* q = p;
  while (q < end && !isSeparator(*q)) ++q;
  return static_cast<uint8_t>(q - p);
}

}  // namespace

const char* nthString_P(const char* strings_P, uint8_t n) {
  while (n) {
    if (readProgmemChar(strings_P++) == '\0') --n;
  }
  return strings_P;
}

uint8_t lineChecksum(const char* text, uint8_t length) {
  uint8_t x = 0;
  for (uint8_t i = 0; i < length; ++i) x = static_cast<uint8_t>(x ^ static_cast<uint8_t>(text[i]));
  return x;
}

bool parseNumber(const char* text, uint8_t length, Decimal& value) {
  const char* const end = text + length;
  const char sign = length ? *text : '\0';
  if (sign == '+' || sign == '-') ++text;
  // Integer and fraction digits are accumulated exactly in 32 bits: no rounding at all.
  uint32_t mantissa = 0;
  uint8_t digits = 0;
  uint8_t fraction_digits = 0;
  bool seen_point = false;
  for (; text < end; ++text) {
    const char c = *text;
    if (c == '.' && !seen_point) {
      seen_point = true;
      continue;
    }
    const uint8_t d = static_cast<uint8_t>(c - '0');  // a second '.' is no digit either
    if (d > 9 || ++digits > 9) return false;
    mantissa = mantissa * 10u + d;
    if (seen_point) ++fraction_digits;
  }
  if (digits == 0) return false;
  value.mantissa = sign == '-' ? -static_cast<int32_t>(mantissa) : static_cast<int32_t>(mantissa);
  value.decimals = fraction_digits;
  return true;
}

ParseError parseCommand(const char* line, uint8_t length, Command& out) {
  out.field_count = 0;
  out.has_sequence = false;
  out.sequence = 0;
  out.has_checksum = false;
  out.bad_field = 0;
  if (length > kMaxLineLength) return ParseError::kLineTooLong;
  const char* end = line + length;
  for (const char* p = line; p < end; ++p) {
    const uint8_t c = static_cast<uint8_t>(*p);
    if ((c < 0x20 && c != '\t') || c > 0x7E) return ParseError::kBadCharacter;
  }

  // Checksum: "*hh" after the last '*', optionally followed by separators.
  for (const char* star = end; star > line;) {
    if (*--star != '*') continue;
    const char* p = star + 1;
    uint8_t hex_digits = 0;
    uint8_t given = 0;
    for (; p < end; ++p, ++hex_digits) {
      const int8_t v = hexValue(*p);
      if (v < 0) break;
      given = static_cast<uint8_t>((given << 4) | static_cast<uint8_t>(v));
    }
    while (p < end && isSeparator(*p)) ++p;
    if (hex_digits != 2 || p != end ||
        lineChecksum(line, static_cast<uint8_t>(star - line)) != given) {
      return ParseError::kBadChecksum;
    }
    out.has_checksum = true;
    end = star;
    break;
  }

  const char* p = line;
  uint8_t n = nextToken(p, end);
  if (n == 0) {
    // Blank: nothing but spaces and tabs, what a person may type by accident. A comma is
    // content (",,," is no command), and so is a checksum: both are answered.
    bool blank = !out.has_checksum;
    for (const char* q = line; q < end; ++q) {
      if (*q == ',') blank = false;
    }
    return blank ? ParseError::kEmpty : ParseError::kUnknownCommand;
  }

  // Optional sequence number "#n", 0..65535.
  if (*p == '#') {
    if (n < 2 || n > 6) return ParseError::kBadSequence;
    uint32_t seq = 0;
    for (uint8_t i = 1; i < n; ++i) {
      const uint8_t d = static_cast<uint8_t>(p[i] - '0');
      if (d > 9) return ParseError::kBadSequence;
      seq = seq * 10u + d;
    }
    if (seq > 65535u) return ParseError::kBadSequence;
    out.has_sequence = true;
    out.sequence = static_cast<uint16_t>(seq);
    p += n;
    n = nextToken(p, end);
    if (n == 0) return ParseError::kUnknownCommand;
  }

  const uint8_t id = findName(p, n, kCommandNames, static_cast<uint8_t>(CommandId::kCount));
  if (id == static_cast<uint8_t>(CommandId::kCount)) return ParseError::kUnknownCommand;
  out.id = static_cast<CommandId>(id);
  const uint8_t counts =
      static_cast<uint8_t>(readProgmemChar(reinterpret_cast<const char*>(&kFieldCounts[id])));
  p += n;

  while ((n = nextToken(p, end)) != 0) {
    if (out.field_count >= (counts & 15)) return ParseError::kTooManyFields;
    Field& field = out.fields[out.field_count];
    field.word = Word::kNone;
    field.number.mantissa = 0;
    field.number.decimals = 0;
    if (!parseNumber(p, n, field.number)) {
      // Words from kOpen: the list's first name is kNone's, the empty one.
      const uint8_t w = static_cast<uint8_t>(
          1 + findName(p, n, kWordNames + 1,
                       static_cast<uint8_t>(static_cast<uint8_t>(Word::kCount) - 1)));
      if (w == static_cast<uint8_t>(Word::kCount)) {
        out.bad_field = static_cast<uint8_t>(out.field_count + 1);
        return ParseError::kBadNumber;
      }
      field.word = static_cast<Word>(w);
    }
    ++out.field_count;
    p += n;
  }
  if (out.field_count < (counts >> 4)) return ParseError::kTooFewFields;
  return ParseError::kNone;
}

namespace {
uint8_t wrap(uint8_t i, uint8_t count) {
  while (i >= count) i = static_cast<uint8_t>(i - count);
  return i;
}
}  // namespace

const char* commandName_P(CommandId id) {
  return nthString_P(kCommandNames,
                     wrap(static_cast<uint8_t>(id), static_cast<uint8_t>(CommandId::kCount)));
}

const char* wordName_P(Word word) {
  return nthString_P(kWordNames,
                     wrap(static_cast<uint8_t>(word), static_cast<uint8_t>(Word::kCount)));
}

const char* parseErrorText_P(ParseError error) {
  uint8_t i = static_cast<uint8_t>(error);
  // kNone and values past the last reason read as kEmpty's text, the first of the list.
  if (i == 0 || i > static_cast<uint8_t>(ParseError::kInputLost)) i = 1;
  return nthString_P(kParseErrorTexts, static_cast<uint8_t>(i - 1));
}

}  // namespace endo
