// Integration: the twin's UART on a real pty, spoken to by the host serial client
// (endo::host::SerialPort), the same code that talks to /dev/ttyACM0.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "endo/host/protocol_client.hpp"
#include "endo/twin/pty_bridge.hpp"
#include "endo/twin/twin.hpp"
#include "running_twin.hpp"

using namespace endo::twin;
using endo::host::SerialError;
using endo::host::SerialPort;

namespace {

using endo::twin::test::RunningTwin;

// The twin_probe sketch, paced at most 4x faster than real time.
TwinOptions probeOptions() {
  TwinOptions o;
  o.firmware_elf = std::string(ENDO_TWIN_SKETCH_DIR) + "/twin_probe/twin_probe.elf";
  return o;
}

}  // namespace

TEST(TwinPty, BootOutputWaitsForTheClientAndCommandsRoundTrip) {
  RunningTwin board(probeOptions(), 4,
                    0.5);  // half a simulated second of boot before anyone connects
  EXPECT_GT(board.held(), 64u);
  SerialPort port = SerialPort::open(board.path());
  const std::vector<std::string> boot = port.waitForBoot(300, 3000);
  ASSERT_GE(boot.size(), 4u);
  EXPECT_EQ(boot.front(), "# twin_probe: a test sketch for the ENDO digital twin");
  EXPECT_EQ(boot.back(), "ready");
  const endo::host::Reply echo = endo::host::transact(port, "echo over the pty", 2000);
  EXPECT_TRUE(echo.ok);
  EXPECT_EQ(echo.final_line, "ok over the pty");
  const endo::host::Reply bad = endo::host::transact(port, "nonsense", 2000);
  EXPECT_FALSE(bad.ok);
  EXPECT_EQ(bad.errorReason(), "unknown command or missing fields");
  ASSERT_TRUE(endo::host::transact(port, "pwm 7 300", 2000).ok);
  EXPECT_EQ(board.twin().pca().offCount(7), 300);
  EXPECT_EQ(endo::host::transact(port, "read 254", 2000).final_line, "ok 121");
}

TEST(TwinPty, SilenceIsReportedAsSuch) {
  RunningTwin board(probeOptions(), 4, 0.5);
  SerialPort port = SerialPort::open(board.path());
  port.waitForBoot(300, 3000);
  board.pause(true);
  try {
    endo::host::transact(port, "echo anyone", 300);
    FAIL() << "a paused twin answered";
  } catch (const SerialError& e) {
    EXPECT_EQ(e.kind(), SerialError::Kind::kSilent) << e.what();
    EXPECT_NE(std::string(e.what()).find("no reply"), std::string::npos) << e.what();
  }
}

TEST(TwinPty, DisappearingDeviceIsADisconnect) {
  RunningTwin board(probeOptions(), 4, 0.5);
  SerialPort port = SerialPort::open(board.path());
  port.waitForBoot(300, 3000);
  board.stopAndClose();  // like pulling the USB cable: the device side is gone
  try {
    port.readLine(1000);
    FAIL() << "no error after the pty closed";
  } catch (const SerialError& e) {
    EXPECT_EQ(e.kind(), SerialError::Kind::kDisconnected) << e.what();
  }
}

TEST(SerialPort, OpenErrorsNameThePort) {
  try {
    SerialPort::open("/dev/nonexistent-endo-port");
    FAIL();
  } catch (const SerialError& e) {
    EXPECT_EQ(e.kind(), SerialError::Kind::kOpen);
    EXPECT_NE(std::string(e.what()).find("/dev/nonexistent-endo-port"), std::string::npos);
  }
  try {
    SerialPort::open("/dev/null");
    FAIL();
  } catch (const SerialError& e) {
    EXPECT_NE(std::string(e.what()).find("not a serial port"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SerialPort::open("/dev/null", 12345), SerialError);
}

TEST(ReplyMatching, OkAndErrorEndARepliesOtherLinesDoNot) {
  using endo::host::classifyReplyLine;
  using K = endo::host::ReplyLineKind;
  EXPECT_EQ(classifyReplyLine("ok"), K::kOk);
  EXPECT_EQ(classifyReplyLine("ok 12 34"), K::kOk);
  EXPECT_EQ(classifyReplyLine("  ok\r"), K::kOk);
  EXPECT_EQ(classifyReplyLine("error: out of range"), K::kError);
  EXPECT_EQ(classifyReplyLine("error"), K::kError);
  EXPECT_EQ(classifyReplyLine("okay"), K::kOther);
  EXPECT_EQ(classifyReplyLine("errors: 0"), K::kOther);
  EXPECT_EQ(classifyReplyLine("OK"), K::kOther);
  EXPECT_EQ(classifyReplyLine("# servo 3 at 90"), K::kOther);
  EXPECT_EQ(classifyReplyLine(""), K::kOther);
  EXPECT_EQ(classifyReplyLine("ok #5 45.0*3A"), K::kOk);
  EXPECT_EQ(classifyReplyLine("error: #3 sequence: expected #2"), K::kError);
  EXPECT_EQ(classifyReplyLine("info: endo-fw 1.0.0 ready, relaxed; type help"), K::kNotice);
  EXPECT_EQ(classifyReplyLine("warning: watchdog: host silent for 500 ms, holding"), K::kNotice);
  endo::host::Reply r;
  r.final_line = "error:   line too long ";
  EXPECT_EQ(r.errorReason(), "line too long");
}

TEST(TwinPty, FiveSecondsOfOutputBeforeTheClientConnectsArriveWhole) {
  TwinOptions o;
  o.firmware_elf = std::string(ENDO_TWIN_SKETCH_DIR) + "/twin_chatter/twin_chatter.elf";
  Twin twin(o);
  PtyBridge bridge;
  for (int i = 0; i < 5200; ++i) {  // 5.2 simulated seconds, nobody connected
    twin.runFor_us(1000);
    bridge.pump(twin);
  }
  ASSERT_FALSE(bridge.clientConnected());
  EXPECT_GT(bridge.heldBytes(), 4096u);  // more than the kernel's pty buffer
  SerialPort port = SerialPort::open(bridge.path());
  std::vector<std::string> lines;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while ((lines.empty() || lines.back() != "done") && std::chrono::steady_clock::now() < deadline) {
    twin.runFor_us(1000);
    bridge.pump(twin);
    while (auto line = port.readLine(0)) {
      lines.push_back(*line);
    }
  }
  ASSERT_EQ(lines.size(), 501u);
  for (int i = 0; i < 500; ++i) {
    ASSERT_EQ(lines[static_cast<size_t>(i)], "line " + std::to_string(i));
  }
  EXPECT_EQ(lines.back(), "done");
}
