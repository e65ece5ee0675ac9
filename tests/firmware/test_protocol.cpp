// The serial line protocol, line in / answer out, on the default ENDO with a recording bus.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "helpers.h"

namespace endo {
namespace {

using test::RamStore;
using test::RecordingBus;
using test::StringSink;
using test::ticksAt;

std::string checksummed(const std::string& body) {
  char buf[8];
  snprintf(buf, sizeof buf, "*%02X", lineChecksum(body.data(), static_cast<uint8_t>(body.size())));
  return body + buf;
}

class ProtocolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    protocol.begin(0);
    banner = out.take();
  }
  /// Sends one line (typed character by character, as from a serial port) at time now.
  std::string send(const std::string& line, const char* eol = "\n") {
    for (char ch : line + eol) protocol.receive(ch, now);
    return out.take();
  }
  void wait(uint32_t ms) {
    for (uint32_t i = 0; i < ms; ++i) protocol.update(++now);
  }
  RecordingBus bus;
  StringSink out;
  RamStore store;
  Controller controller{&kEndoBoard, bus, Mapping::kPaper};
  Protocol protocol{controller, out, &store, 0};
  std::string banner;
  uint32_t now = 0;
};

TEST_F(ProtocolTest, BannerWarnsAboutAnAbsentCalibration) {
  EXPECT_EQ(banner,
            "warning: calibration absent: using the robot file's defaults\r\n"
            "info: endo-fw " ENDO_FIRMWARE_VERSION
            " protocol 2 segments 3 servos 13 inflight 62 queue 0 options "
            "strict,watchdog,eeprom,gripper\r\n"
            "info: endo-fw " ENDO_FIRMWARE_VERSION " ready, relaxed; type help\r\n");
}

TEST_F(ProtocolTest, HelpAndVersion) {
  const std::string help = send("help");
  EXPECT_EQ(help.rfind("ok commands: help version pose segment servo pulse gripper", 0), 0u)
      << help;
  EXPECT_NE(help.find(" watchdog"), std::string::npos);
  EXPECT_EQ(send("version"), "ok endo-fw " ENDO_FIRMWARE_VERSION
                             " protocol 2 segments 3 servos 13 inflight 62 queue 0 options "
                             "strict,watchdog,eeprom,gripper\r\n");
}

TEST_F(ProtocolTest, PoseMovesAndReadsBack) {
  // From relaxed: the first move runs at the start-up speed (20 deg/s); the largest servo
  // travel of this pose is segment 2's pulled tendon.
  EXPECT_EQ(send("pose 0 90 0 0 0 0").rfind("ok move ", 0), 0u);
  EXPECT_EQ(controller.state(), MotionState::kMoving);
  EXPECT_EQ(send("pose"), "ok 0.00 90.00 0.00 0.00 0.00 0.00\r\n");
  EXPECT_EQ(send("segment 0"), "ok 0.00 90.00\r\n");
  wait(controller.moveDuration() + 1);
  EXPECT_EQ(bus.ticks[0], 500);
  EXPECT_EQ(send("status").rfind(
                "ok state=holding mapping=paper speed=60.0 duration=0 move_ms=0 clamped=0", 0),
            0u);
  const std::string moved = send("segment 2 45 30");
  EXPECT_EQ(moved, "ok move " + std::to_string(controller.moveDuration()) + " ms\r\n");
  EXPECT_EQ(send("pose"), "ok 0.00 90.00 0.00 0.00 45.00 30.00\r\n");
}

TEST_F(ProtocolTest, RejectedLinesAnswerWhyAndChangeNothing) {
  send("servo 4 30");
  wait(5000);
  const int writes = bus.writes;
  const struct {
    const char* line;
    const char* answer;
  } cases[] = {
      {"pose 0 95 0 0 0 0", "error: out of range (field 2)"},
      {"pose 0 45 0 0 0 -1", "error: out of range (field 6)"},
      {"pose 400 45 0 0 0 0", "error: out of range (field 1)"},
      {"pose 0 45 0 0 0", "error: too few fields"},
      {"pose 0 45 0 0 0 0 0", "error: too many fields"},
      {"pose 0 4x5 0 0 0 0", "error: bad number (field 2)"},
      {"segment 3 0 10", "error: out of range (field 1)"},
      {"segment 1.5 0 10", "error: bad number (field 1)"},
      {"segment 1 0", "error: too few fields"},
      {"servo 4 181", "error: out of range (field 2)"},
      {"servo 13 10", "error: no such servo (field 1)"},
      {"pulse 4 100", "error: out of range (field 2)"},
      {"gripper 120", "error: out of range (field 1)"},
      {"speed 0", "error: out of range (field 1)"},
      {"duration -5", "error: out of range (field 1)"},
      {"mapping fast", "error: bad number (field 1)"},
      {"mapping 2", "error: expected a word (field 1)"},
      {"jump", "error: unknown command"},
      {"watchdog 10", "error: out of range (field 1)"},
      {"cal jog 4 50", "error: out of range (field 3)"},
      {"cal zero 4 190", "error: out of range (field 3)"},
      {"cal dir 4 0", "error: out of range (field 3)"},
      {"cal zero 12", "error: not a tendon servo (field 2)"},
      {"cal fly", "error: bad number (field 1)"},
  };
  for (const auto& c : cases) EXPECT_EQ(send(c.line), std::string(c.answer) + "\r\n") << c.line;
  EXPECT_EQ(controller.state(), MotionState::kHolding);
  EXPECT_FLOAT_EQ(controller.servoTarget_deg(4), 30.0f);
  EXPECT_EQ(controller.maxSpeed(), 60.0f);
  EXPECT_EQ(controller.duration(), 0u);
  EXPECT_EQ(controller.mapping(), Mapping::kPaper);
  EXPECT_EQ(controller.calibration().zero_cdeg[4], 0);
  wait(1000);
  EXPECT_EQ(bus.writes, writes);
}

TEST_F(ProtocolTest, OverlongLinesAndLineEndings) {
  EXPECT_EQ(send(std::string(200, 'x')), "error: line too long\r\n");
  EXPECT_EQ(send(std::string(100, '\t')), "error: line too long\r\n") << "even when blank";
  EXPECT_EQ(send(std::string(80, ' ')), "") << "80 blanks: a blank line within the limit";
  EXPECT_EQ(send("status", "\r\n").find("ok state="), 0u) << "CR LF answers once";
  EXPECT_EQ(send("", "\r\n"), "") << "blank lines are not answered";
  EXPECT_EQ(send(" \t "), "") << "nor lines of spaces and tabs";
  EXPECT_EQ(send(",,,"), "error: unknown command\r\n") << "commas are content";
  EXPECT_EQ(send(" , "), "error: unknown command\r\n");
  EXPECT_EQ(send("version", "\r").find("ok endo-fw"), 0u);
}

TEST_F(ProtocolTest, ChecksumsAndSequenceNumbers) {
  // Answers to checksummed lines carry a checksum over the answer.
  const std::string a = send(checksummed("#0 speed 45"));
  ASSERT_EQ(a, checksummed("ok #0") + "\r\n");
  EXPECT_EQ(send(checksummed("#1 speed")), checksummed("ok #1 45.0") + "\r\n");
  // A corrupted line is rejected (no sequence echoed: it cannot be trusted) and changes nothing.
  std::string bad = checksummed("#2 speed 90");
  bad[9] = '1';
  EXPECT_EQ(send(bad), "error: bad checksum\r\n");
  EXPECT_EQ(controller.maxSpeed(), 45.0f);
  // A dropped line shows as a gap.
  EXPECT_EQ(send("#3 status"), "error: #3 sequence: expected #2\r\n");
  EXPECT_EQ(send("#2 speed 50"), "ok #2\r\n");
  EXPECT_EQ(send("#3 duration 10"), "ok #3\r\n");
  EXPECT_EQ(send("#3 duration 20"), "error: #3 sequence: expected #4\r\n");
  EXPECT_EQ(controller.duration(), 10u);
  EXPECT_EQ(send("#0 status").find("ok #0 state="), 0u) << "#0 restarts the count";
  EXPECT_EQ(send("#1 servo 2 500").rfind("error: #1 out of range", 0), 0u);
  EXPECT_EQ(send("#2 status").find("ok #2"), 0u) << "a refused command still uses its number";
}

TEST_F(ProtocolTest, StrictModeRequiresChecksumAndSequence) {
  EXPECT_EQ(send("strict on"), "ok\r\n");
  EXPECT_EQ(send("speed 30"), "error: strict: checksum and sequence required\r\n");
  EXPECT_EQ(send("#0 speed 30"), "error: strict: checksum and sequence required\r\n");
  EXPECT_EQ(send(checksummed("#0 speed 30")), checksummed("ok #0") + "\r\n");
  EXPECT_EQ(send("strict off"), "ok\r\n");
  EXPECT_EQ(controller.maxSpeed(), 30.0f);
}

TEST_F(ProtocolTest, StopRelaxServoPulseGripper) {
  EXPECT_EQ(send("servo 0 90").rfind("ok move ", 0), 0u);
  wait(500);
  EXPECT_EQ(send("stop"), "ok\r\n");
  EXPECT_EQ(controller.state(), MotionState::kHolding);
  const std::string q = send("servo 0");
  EXPECT_EQ(q.rfind("ok angle=", 0), 0u) << q;
  EXPECT_EQ(send("relax"), "ok\r\n");
  for (int ch = 0; ch < 16; ++ch) EXPECT_EQ(bus.ticks[ch], -1);
  EXPECT_EQ(send("pulse 1 1513.5").rfind("ok move", 0), 0u);
  wait(20000);
  EXPECT_EQ(bus.ticks[1], ticksAt(90.0f));
  EXPECT_EQ(send("gripper close").rfind("ok move", 0), 0u);
  wait(20000);
  EXPECT_EQ(bus.ticks[12], ticksAt(90.0f));
  EXPECT_EQ(send("gripper"), "ok angle=90.00 target=90.00\r\n");
  EXPECT_EQ(send("pose"), "error: pose unknown after raw servo moves\r\n");
}

TEST_F(ProtocolTest, SettingsReadBack) {
  EXPECT_EQ(send("mapping cc"), "ok\r\n");
  EXPECT_EQ(send("mapping"), "ok cc\r\n");
  EXPECT_EQ(send("duration 1500"), "ok\r\n");
  EXPECT_EQ(send("duration"), "ok 1500\r\n");
  EXPECT_EQ(send("watchdog 250 relax"), "ok\r\n");
  EXPECT_EQ(send("watchdog"), "ok 250 relax\r\n");
  EXPECT_EQ(send("watchdog off"), "ok\r\n");
  EXPECT_EQ(send("watchdog"), "ok off\r\n");
  EXPECT_EQ(send("limits 5"), "ok ch=5 min=0.0 max=180.0 zero=0.00 dir=1\r\n");
  const std::string all = send("limits");
  EXPECT_NE(all.find(" ch=12 min=0.0 max=90.0 zero=0.00 dir=1"), std::string::npos) << all;
}

TEST_F(ProtocolTest, WatchdogSaysWhatItDid) {
  send("servo 3 60");
  EXPECT_EQ(send("watchdog 200 hold"), "ok\r\n");
  wait(150);
  EXPECT_EQ(out.take(), "");
  wait(100);
  EXPECT_EQ(out.take(), "warning: watchdog: host silent for 200 ms, holding\r\n");
  EXPECT_EQ(controller.state(), MotionState::kHolding);
  EXPECT_TRUE(controller.watchdogTripped());
  EXPECT_NE(send("status").find("watchdog=200,hold tripped"), std::string::npos)
      << "status shows it, and does not feed it";
  EXPECT_NE(send("status").find("watchdog=200,hold tripped"), std::string::npos);
  EXPECT_EQ(send("speed"), "ok 60.0\r\n");
  EXPECT_FALSE(controller.watchdogTripped()) << "any other line feeds it again";
  EXPECT_EQ(send("status").find("tripped"), std::string::npos);
  send("watchdog 100 relax");
  wait(150);
  EXPECT_EQ(out.take(), "warning: watchdog: host silent for 100 ms, relaxed\r\n");
  EXPECT_EQ(controller.state(), MotionState::kRelaxed);
}

TEST_F(ProtocolTest, CalibrationProcedureSurvivesARestart) {
  EXPECT_EQ(send("cal jog 6 5"), "ok angle=5.00\r\n");
  EXPECT_EQ(send("cal jog 6 2.5"), "ok angle=7.50\r\n");
  EXPECT_EQ(send("cal jog 6 -10"), "error: out of range (field 3)\r\n") << "below the limit";
  EXPECT_EQ(send("cal zero 6"), "ok zero=7.50\r\n");
  EXPECT_EQ(send("cal dir 6 -1"), "ok\r\n");
  EXPECT_EQ(send("cal osc 26000000"), "ok prescale=126\r\n");
  EXPECT_EQ(send("cal save"), "ok saved 46 bytes\r\n");
  EXPECT_EQ(bus.prescales.back(), 126);
  // A new boot on the same EEPROM: no warning, the values are back.
  RecordingBus bus2;
  StringSink out2;
  Controller c2(&kEndoBoard, bus2, Mapping::kPaper);
  Protocol p2(c2, out2, &store, 0);
  p2.begin(0);
  const std::string banner2 = out2.take();
  EXPECT_EQ(banner2.find("warning"), std::string::npos) << banner2;
  EXPECT_NE(banner2.find("info: endo-fw " ENDO_FIRMWARE_VERSION " ready, relaxed; type help\r\n"),
            std::string::npos);
  EXPECT_EQ(c2.calibration().zero_cdeg[6], 750);
  EXPECT_EQ(c2.calibration().direction[6], -1);
  EXPECT_EQ(bus2.prescales.back(), 126);
  EXPECT_EQ(c2.state(), MotionState::kRelaxed);
  EXPECT_EQ(bus2.writes, 0) << "no servo driven at power-up";
  EXPECT_EQ(send("cal reset"), "ok\r\n");
  EXPECT_EQ(controller.calibration().zero_cdeg[6], 0);
  EXPECT_EQ(send("cal load"), "ok move 0 ms\r\n");
  EXPECT_EQ(controller.calibration().zero_cdeg[6], 750);
}

TEST_F(ProtocolTest, CorruptCalibrationWarnsAndUsesDefaults) {
  send("cal zero 0 12");
  send("cal save");
  store.bytes[20] ^= 0x10;
  RecordingBus bus2;
  StringSink out2;
  Controller c2(&kEndoBoard, bus2, Mapping::kPaper);
  Protocol p2(c2, out2, &store, 0);
  p2.begin(0);
  EXPECT_EQ(
      out2.take().rfind("warning: calibration bad crc: using the robot file's defaults\r\n", 0),
      0u);
  EXPECT_EQ(c2.calibration().zero_cdeg[0], 0);
}

}  // namespace
}  // namespace endo

namespace endo {
namespace {

TEST(ProtocolBoot, PosesWorkAfterBootingWithAStoredCalibration) {
  test::RamStore store;
  Calibration saved;
  calibrationDefaults(kEndoBoard, saved);
  saved.zero_cdeg[0] = 300;
  ASSERT_EQ(saveCalibration(store, 0, saved), CalibrationStatus::kOk);
  test::RecordingBus bus;
  test::StringSink out;
  Controller controller(&kEndoBoard, bus, Mapping::kPaper);
  Protocol protocol(controller, out, &store, 0);
  protocol.begin(0);
  EXPECT_EQ(protocol.calibrationSource(), CalibrationStatus::kOk);
  out.take();
  protocol.handleLine("pose 0 10 0 10 0 10", 19, 0);
  EXPECT_EQ(out.take().rfind("ok move ", 0), 0u);
  EXPECT_EQ(controller.calibration().zero_cdeg[0], 300);
}

TEST_F(ProtocolTest, EveryIntactNumberedLineUsesUpItsNumber) {
  // Every kind of refusal of an intact line: the next number is expected after it.
  const char* const refused[] = {
      "fly",              // unknown command
      "speed abc",        // bad number
      "speed 1 2",        // too many fields
      "segment 1 45",     // too few fields (the protocol's count)
      "pose 0 45 0 0 0",  // too few fields (the parser's count)
      "servo 2 500",      // out of range
      "servo 14 10",      // no such servo
      "cal",              // usage
  };
  EXPECT_EQ(send("#0 speed"), "ok #0 60.0\r\n");
  uint16_t seq = 1;
  for (const char* line : refused) {
    const std::string n = "#" + std::to_string(seq);
    const std::string reply = send(n + " " + line);
    EXPECT_EQ(reply.rfind("error: " + n + " ", 0), 0u) << line << ": " << reply;
    EXPECT_EQ(reply.find("sequence"), std::string::npos) << line << ": " << reply;
    ++seq;
  }
  EXPECT_EQ(send("#" + std::to_string(seq) + " speed"), "ok #" + std::to_string(seq) + " 60.0\r\n");
  // Strict mode: a numbered line without its checksum may be a fragment of a damaged line, so
  // it is refused as damaged: its number is not used up and the answer does not repeat it.
  EXPECT_EQ(send("strict on"), "ok\r\n");
  ++seq;
  const std::string n = "#" + std::to_string(seq);
  EXPECT_EQ(send(n + " speed"), "error: strict: checksum and sequence required\r\n");
  const std::string next = "#" + std::to_string(seq) + " speed";
  EXPECT_EQ(send(checksummed(next)), checksummed("ok #" + std::to_string(seq) + " 60.0") + "\r\n");
  // Damaged lines do not: a bad checksum, a bad character, an overlong line.
  std::string bad = checksummed("#" + std::to_string(seq + 1) + " speed");
  bad[1] = bad[1] == '9' ? '8' : '9';
  EXPECT_EQ(send(bad), "error: bad checksum\r\n");
  EXPECT_EQ(send(checksummed("#" + std::to_string(seq + 1) +
                             " sp\x01"
                             "eed")),
            "error: bad character\r\n");
  EXPECT_EQ(send("#" + std::to_string(seq + 1) + std::string(90, ' ') + "x"),
            "error: line too long\r\n");
  const std::string last = "#" + std::to_string(seq + 1) + " speed";
  EXPECT_EQ(send(checksummed(last)),
            checksummed("ok #" + std::to_string(seq + 1) + " 60.0") + "\r\n");
}

TEST_F(ProtocolTest, ALineWithLostBytesIsRefusedNeverExecuted) {
  EXPECT_EQ(send("speed 45"), "ok\r\n");
  // "speed 126.4": the gap falls inside it; what arrives is "speed 12" + "6.4".
  for (char c : std::string("speed 12")) protocol.receive(c, now);
  protocol.inputLost();
  for (char c : std::string("6.4\n")) protocol.receive(c, now);
  EXPECT_EQ(out.take(), "error: input lost\r\n");
  EXPECT_EQ(controller.maxSpeed(), 45.0f);
  // A gap at a line boundary damages the next line; its number is not used up.
  EXPECT_EQ(send("#0 speed"), "ok #0 45.0\r\n");
  protocol.inputLost();
  EXPECT_EQ(send("#1 speed 90"), "error: input lost\r\n");
  EXPECT_EQ(send("#1 speed 90"), "ok #1\r\n");
  EXPECT_EQ(controller.maxSpeed(), 90.0f);
}

TEST(InputGaps, MarksTheByteAfterEveryRunAFullBufferHeld) {
  InputGaps gaps;
  // Bytes 0..2 read with the buffer never full.
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(gaps.afterRead());
  // Full with 5 bytes (indices 3..7): byte 8 is the first after the gap.
  gaps.seenFull(5);
  std::string marks;
  for (int i = 3; i < 12; ++i) marks += gaps.afterRead() ? 'x' : '.';
  EXPECT_EQ(marks, ".....x...");
  // Two gaps before the first is read past: everything from the first to the second is
  // marked (never too few).
  gaps.seenFull(4);  // indices 12..15, gap before 16
  EXPECT_FALSE(gaps.afterRead());
  gaps.seenFull(4);  // indices 13..16, gap before 17
  marks.clear();
  for (int i = 13; i < 20; ++i) marks += gaps.afterRead() ? 'x' : '.';
  EXPECT_EQ(marks, "...xx..");
}

TEST_F(ProtocolTest, PoseReadBackAfterACalibrationChangeSaysWhy) {
  ASSERT_EQ(send("pose 0 30 0 0 0 0").rfind("ok move", 0), 0u);
  wait(controller.moveDuration() + 1);
  EXPECT_EQ(send("cal reset"), "ok\r\n");  // the defaults already: nothing changed
  EXPECT_EQ(send("pose"), "ok 0.00 30.00 0.00 0.00 0.00 0.00\r\n");
  EXPECT_EQ(send("cal zero 5 10").rfind("ok zero=", 0), 0u);
  EXPECT_EQ(send("pose"), "error: pose unknown after a calibration change\r\n");
  EXPECT_EQ(send("servo 3 20").rfind("ok move", 0), 0u);
  EXPECT_EQ(send("pose"), "error: pose unknown after a calibration change\r\n")
      << "the first reason stays";
  EXPECT_EQ(send("pose 0 0 0 0 0 0").rfind("ok move", 0), 0u);
  EXPECT_EQ(send("servo 3 20").rfind("ok move", 0), 0u);
  EXPECT_EQ(send("pose"), "error: pose unknown after raw servo moves\r\n");
}

TEST_F(ProtocolTest, AGripperOrServoCommandLetsAMoveGoOn) {
  ASSERT_EQ(send("speed 300"), "ok\r\n");
  ASSERT_EQ(send("pose 0 60 90 30 180 20").rfind("ok move", 0), 0u);
  wait(100);
  ASSERT_EQ(send("gripper close").rfind("ok move", 0), 0u);
  wait(20000);
  EXPECT_EQ(send("pose"), "ok 0.00 60.00 90.00 30.00 180.00 20.00\r\n");
  // Every tendon servo reached its target (angle = target), and so did the gripper.
  for (int ch = 0; ch <= 12; ++ch) {
    const std::string r = send("servo " + std::to_string(ch));
    ASSERT_EQ(r.rfind("ok angle=", 0), 0u) << r;
    const size_t angle = r.find("angle="), target = r.find("target=");
    EXPECT_EQ(r.substr(angle + 6, r.find(' ', angle) - angle - 6),
              r.substr(target + 7, r.find(' ', target) - target - 7))
        << "channel " << ch << ": " << r;
  }
  EXPECT_EQ(send("gripper"), "ok angle=90.00 target=90.00\r\n");
  // Two raw moves: the first goes on while the second runs.
  ASSERT_EQ(send("servo 0 150").rfind("ok move", 0), 0u);
  wait(100);
  ASSERT_EQ(send("servo 4 20").rfind("ok move", 0), 0u);
  wait(20000);
  EXPECT_EQ(send("servo 0").rfind("ok angle=150.00 target=150.00", 0), 0u);
  EXPECT_EQ(send("servo 4").rfind("ok angle=20.00 target=20.00", 0), 0u);
}

}  // namespace
}  // namespace endo
