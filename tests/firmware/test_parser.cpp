// The line parser: fields, words, numbers, checksum, sequence, every rejection reason.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "endo/core/command_parser.h"
#include "endo/core/protocol.h"

namespace endo {
namespace {

ParseError parse(const std::string& line, Command& cmd) {
  return parseCommand(line.data(), static_cast<uint8_t>(line.size()), cmd);
}

std::string withChecksum(const std::string& body) {
  char buf[8];
  snprintf(buf, sizeof buf, "*%02X", lineChecksum(body.data(), static_cast<uint8_t>(body.size())));
  return body + buf;
}

TEST(Parser, PoseWithSixNumbers) {
  Command cmd;
  ASSERT_EQ(parse("pose 0 30 90 20.5 -180 10", cmd), ParseError::kNone);
  EXPECT_EQ(cmd.id, CommandId::kPose);
  ASSERT_EQ(cmd.field_count, 6);
  // Kept as typed: mantissa and decimals, no rounding.
  EXPECT_EQ(cmd.fields[1].number.mantissa, 30);
  EXPECT_EQ(cmd.fields[3].number.mantissa, 205);
  EXPECT_EQ(cmd.fields[3].number.decimals, 1);
  EXPECT_EQ(cmd.fields[4].number.mantissa, -180);
  EXPECT_EQ(cmd.fields[4].number.decimals, 0);
  EXPECT_FALSE(cmd.has_sequence);
  EXPECT_FALSE(cmd.has_checksum);
}

TEST(Parser, KeywordsAreCaseInsensitiveAndSeparatorsFlexible) {
  Command cmd;
  ASSERT_EQ(parse("  GRIPPER\tOpen  ", cmd), ParseError::kNone);
  EXPECT_EQ(cmd.id, CommandId::kGripper);
  EXPECT_TRUE(cmd.isWord(0, Word::kOpen));
  ASSERT_EQ(parse("segment 1,45,30", cmd), ParseError::kNone);
  EXPECT_EQ(cmd.field_count, 3);
}

TEST(Parser, NumbersAreStrictDecimals) {
  Decimal v = {0, 0};
  EXPECT_TRUE(parseNumber("12.5", 4, v));
  EXPECT_EQ(v.mantissa, 125);
  EXPECT_EQ(v.decimals, 1);
  EXPECT_TRUE(parseNumber("-.25", 4, v));
  EXPECT_EQ(v.mantissa, -25);
  EXPECT_EQ(v.decimals, 2);
  EXPECT_TRUE(parseNumber("+7.", 3, v));
  EXPECT_EQ(v.mantissa, 7);
  EXPECT_EQ(v.decimals, 0);
  EXPECT_TRUE(parseNumber("0.1", 3, v));
  EXPECT_EQ(v.mantissa, 1);
  EXPECT_EQ(v.decimals, 1);
  EXPECT_TRUE(parseNumber("-999999999", 10, v));
  EXPECT_EQ(v.mantissa, -999999999);
  EXPECT_TRUE(parseNumber(".000000001", 10, v));
  EXPECT_EQ(v.mantissa, 1);
  EXPECT_EQ(v.decimals, 9);
  for (const char* bad :
       {"", "-", ".", "1e3", "1.2.3", "nan", "inf", "0x10", "1234567890", "--1", "1-"}) {
    EXPECT_FALSE(parseNumber(bad, static_cast<uint8_t>(strlen(bad)), v)) << bad;
  }
}

TEST(Parser, RejectsWithTheRightReason) {
  Command cmd;
  EXPECT_EQ(parse("", cmd), ParseError::kEmpty);
  EXPECT_EQ(parse("   ", cmd), ParseError::kEmpty);
  EXPECT_EQ(parse("fly 1 2", cmd), ParseError::kUnknownCommand);
  EXPECT_EQ(parse("servo 3 ten", cmd), ParseError::kBadNumber);
  EXPECT_EQ(cmd.bad_field, 2);
  EXPECT_EQ(parse("servo 1 2 3", cmd), ParseError::kTooManyFields);
  EXPECT_EQ(parse("servo", cmd), ParseError::kTooFewFields);
  EXPECT_EQ(parse("status now", cmd), ParseError::kTooManyFields);  // counted before read
  EXPECT_EQ(parse("gripper wide", cmd), ParseError::kBadNumber);    // "wide" is no word
  EXPECT_EQ(parse("stop 1", cmd), ParseError::kTooManyFields);
  EXPECT_EQ(parse("pose 1 2 3 4 5 6 7 8 9", cmd), ParseError::kTooManyFields);
  EXPECT_EQ(parse(std::string("pose \x01"), cmd), ParseError::kBadCharacter);
  EXPECT_EQ(parse(std::string("pose \xC3\xA9"), cmd), ParseError::kBadCharacter);
  EXPECT_EQ(parse(std::string(81, 'a'), cmd), ParseError::kLineTooLong);
}

TEST(Parser, ChecksumIsXorBeforeTheStar) {
  Command cmd;
  const std::string good = withChecksum("#7 pose 0 10 0 0 0 0");
  ASSERT_EQ(parse(good, cmd), ParseError::kNone);
  EXPECT_TRUE(cmd.has_checksum);
  EXPECT_TRUE(cmd.has_sequence);
  EXPECT_EQ(cmd.sequence, 7);
  EXPECT_EQ(cmd.field_count, 6);
  // Lower-case hex and trailing blanks are accepted.
  std::string lower = good;
  for (char& c : lower) c = static_cast<char>(tolower(c));
  EXPECT_EQ(parse(lower.substr(0, lower.find('*')) + good.substr(good.find('*')) + "  ", cmd),
            ParseError::kNone);
  // One flipped digit anywhere is caught.
  std::string corrupt = good;
  corrupt[9] = '9';
  EXPECT_EQ(parse(corrupt, cmd), ParseError::kBadChecksum);
  EXPECT_EQ(parse("status*1", cmd), ParseError::kBadChecksum);
  EXPECT_EQ(parse("status*123", cmd), ParseError::kBadChecksum);
  EXPECT_EQ(parse("status*zz", cmd), ParseError::kBadChecksum);
}

TEST(Parser, SequenceNumbers) {
  Command cmd;
  ASSERT_EQ(parse("#65535 status", cmd), ParseError::kNone);
  EXPECT_EQ(cmd.sequence, 65535);
  EXPECT_EQ(parse("#65536 status", cmd), ParseError::kBadSequence);
  EXPECT_EQ(parse("# status", cmd), ParseError::kBadSequence);
  EXPECT_EQ(parse("#1x status", cmd), ParseError::kBadSequence);
  EXPECT_EQ(parse("#12", cmd), ParseError::kUnknownCommand);
}

TEST(Parser, EveryCommandNameParses) {
  for (uint8_t id = 0; id < static_cast<uint8_t>(CommandId::kCount); ++id) {
    const std::string name = commandName_P(static_cast<CommandId>(id));
    Command cmd;
    const ParseError e = parse(name, cmd);
    EXPECT_TRUE(e == ParseError::kNone || e == ParseError::kTooFewFields) << name;
    if (e == ParseError::kNone) {
      EXPECT_EQ(static_cast<uint8_t>(cmd.id), id);
    }
  }
}

TEST(Decimals, ScaleToAFixedPrecisionWithOneRounding) {
  const auto scaled = [](const char* text, uint8_t decimals) {
    Decimal d = {0, 0};
    EXPECT_TRUE(parseNumber(text, static_cast<uint8_t>(strlen(text)), d)) << text;
    int32_t out = 0;
    EXPECT_TRUE(scaleDecimal(d, decimals, out)) << text;
    return out;
  };
  EXPECT_EQ(scaled("12.5", 2), 1250);
  EXPECT_EQ(scaled("12.345", 2), 1235);  // halves away from zero
  EXPECT_EQ(scaled("-12.345", 2), -1235);
  EXPECT_EQ(scaled("12.3449", 2), 1234);  // one rounding, not 12.345 -> 12.35
  EXPECT_EQ(scaled("0.004", 2), 0);
  EXPECT_EQ(scaled("-0.005", 2), -1);
  EXPECT_EQ(scaled("7", 2), 700);
  EXPECT_EQ(scaled(".000000001", 0), 0);
  EXPECT_EQ(scaled("999999999", 0), 999999999);
  EXPECT_EQ(scaled("2147.4836", 6), 2147483600);
  Decimal big = {999999999, 0};
  int32_t out = 0;
  EXPECT_FALSE(scaleDecimal(big, 2, out));  // 99 999 999 900 does not fit 32 bits
  Decimal edge = {21474837, 4};             // 2147.4837 with 6 decimals: 2 147 483 700
  EXPECT_FALSE(scaleDecimal(edge, 6, out));
}

TEST(Decimals, FormatWithExactlyTheirDecimals) {
  char buf[16];
  const auto formatted = [&](int32_t value, uint8_t decimals) {
    return std::string(buf, formatDecimal(value, decimals, buf));
  };
  EXPECT_EQ(formatted(1250, 2), "12.50");
  EXPECT_EQ(formatted(5, 2), "0.05");
  EXPECT_EQ(formatted(-5, 2), "-0.05");
  EXPECT_EQ(formatted(0, 2), "0.00");
  EXPECT_EQ(formatted(-18000, 2), "-180.00");
  EXPECT_EQ(formatted(600, 1), "60.0");
  EXPECT_EQ(formatted(42, 0), "42");
  EXPECT_EQ(formatted(-2147483647 - 1, 0), "-2147483648");
  EXPECT_EQ(formatted(2147483647, 9), "2.147483647");
}

}  // namespace
}  // namespace endo
