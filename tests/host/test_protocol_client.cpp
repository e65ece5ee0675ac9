// ProtocolClient against a scripted device on a pty: the in-flight budget, strict framing,
// resending a line the device found damaged, corrupted replies, exit codes.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include "endo/host/protocol_client.hpp"

namespace {

using endo::host::ClientOptions;
using endo::host::DeviceError;
using endo::host::ProtocolClient;
using endo::host::Reply;
using endo::host::SerialError;
using endo::host::SerialPort;

/// A device behind a pty that answers like the firmware: sequence numbers (every intact
/// numbered line uses up its number), checksummed answers to checksummed lines, a
/// capability line, and lines it can be told to treat as damaged.
class FakeDevice {
 public:
  explicit FakeDevice(int inflight, int reply_delay_ms = 0)
      : inflight_(inflight), delay_ms_(reply_delay_ms) {
    master_ = posix_openpt(O_RDWR | O_NOCTTY);
    grantpt(master_);
    unlockpt(master_);
    path_ = ptsname(master_);
    thread_ = std::thread([this] { run(); });
  }
  ~FakeDevice() {
    stop_ = true;
    thread_.join();
    close(master_);
  }
  const std::string& path() const { return path_; }
  /// The n-th line received (from 0) is answered "error: input lost" instead.
  void damage(int n) { damaged_ = n; }
  /// The n-th line's answer gets a wrong checksum.
  void corruptReply(int n) { corrupt_ = n; }
  /// The n-th line received is swallowed: never executed, never answered (lost on the wire).
  void drop(int n) { dropped_ = n; }
  size_t maxUnanswered() const { return max_unanswered_; }
  int received() const { return received_; }

 private:
  void run() {
    std::string in;
    size_t unanswered = 0;
    while (!stop_) {
      pollfd p{master_, POLLIN, 0};
      if (poll(&p, 1, 2) > 0 && (p.revents & POLLIN)) {
        char buf[256];
        const ssize_t n = read(master_, buf, sizeof buf);
        if (n > 0) {
          in.append(buf, static_cast<size_t>(n));
          unanswered += static_cast<size_t>(n);
          max_unanswered_ = std::max(max_unanswered_.load(), unanswered);
        }
      }
      for (size_t nl; (nl = in.find('\n')) != std::string::npos;) {
        const std::string line = in.substr(0, nl);
        in.erase(0, nl + 1);
        if (delay_ms_) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms_));
        unanswered -= line.size() + 1;
        if (received_ == dropped_) {
          ++received_;
          continue;
        }
        const std::string reply = answer(line, received_++) + "\r\n";
        (void)!write(master_, reply.data(), reply.size());
      }
    }
  }

  std::string answer(std::string line, int index) {
    if (index == damaged_) return "error: input lost";
    bool checksummed = false;
    const size_t star = line.rfind('*');
    if (star != std::string::npos) {
      if (endo::host::withChecksum(line.substr(0, star)) != line) return "error: bad checksum";
      checksummed = true;
      line = line.substr(0, star);
    }
    std::string tag;
    if (!line.empty() && line[0] == '#') {
      const long seq = std::atol(line.c_str() + 1);
      tag = "#" + std::to_string(seq) + " ";
      line = line.substr(line.find(' ') + 1);
      if (seq != 0 && started_ && seq != expected_) {
        return finish("error: " + tag + "sequence: expected #" + std::to_string(expected_),
                      checksummed, index);
      }
      started_ = true;
      expected_ = seq + 1;
    }
    std::string data;
    if (line == "version") {
      data = "endo-fw 9.9.9 protocol 2 segments 3 servos 13 inflight " + std::to_string(inflight_) +
             " queue 0 options strict";
    } else if (line == "strict") {
      data = strict_ ? "on" : "off";
    } else if (line == "strict on" || line == "strict off") {
      strict_ = line == "strict on";
    } else if (line == "fly") {
      return finish("error: " + tag + "unknown command", checksummed, index);
    } else {
      data = "echo " + line;
    }
    std::string out = tag.empty() ? "ok" : "ok " + tag.substr(0, tag.size() - 1);
    if (!data.empty()) out += " " + data;
    return finish(out, checksummed, index);
  }

  std::string finish(const std::string& text, bool checksummed, int index) {
    if (!checksummed) return text;
    std::string framed = endo::host::withChecksum(text);
    if (index == corrupt_) framed.back() = framed.back() == '0' ? '1' : '0';
    return framed;
  }

  int master_ = -1;
  std::string path_;
  int inflight_;
  int delay_ms_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<int> damaged_{-1}, corrupt_{-1}, dropped_{-1}, received_{0};
  std::atomic<size_t> max_unanswered_{0};
  bool started_ = false, strict_ = false;
  long expected_ = 0;
};

std::vector<std::string> numbered(int n) {
  std::vector<std::string> lines;
  for (int i = 0; i < n; ++i) lines.push_back("servo " + std::to_string(i));
  return lines;
}

TEST(ProtocolClient, PipelinesWithinTheDevicesBudgetAndKeepsTheOrder) {
  FakeDevice device(30, 2);
  SerialPort port = SerialPort::open(device.path());
  ProtocolClient client(port);
  const std::vector<Reply> replies = client.requestAll(numbered(40));
  ASSERT_EQ(replies.size(), 40u);
  for (int i = 0; i < 40; ++i)
    EXPECT_EQ(replies[size_t(i)].data, "echo servo " + std::to_string(i));
  EXPECT_EQ(client.capabilities().inflight_bytes, 30);
  EXPECT_LE(device.maxUnanswered(), 30u);
  EXPECT_GT(device.maxUnanswered(), 16u) << "more than one line was in flight";
  EXPECT_LE(client.stats().max_inflight_bytes, 30);
}

TEST(ProtocolClient, WithoutACapabilityLineOneLineAtATime) {
  FakeDevice device(0, 1);
  SerialPort port = SerialPort::open(device.path());
  ProtocolClient client(port);
  const std::vector<Reply> replies = client.requestAll(numbered(10));
  ASSERT_EQ(replies.size(), 10u);
  EXPECT_LE(device.maxUnanswered(), std::string("servo 9\n").size());
}

TEST(ProtocolClient, StrictFramesChecksAndResendsADamagedLine) {
  FakeDevice device(62, 1);
  // Lines 0..2 are the session's set-up (version, strict, strict on); line 5 is damaged.
  device.damage(5);
  SerialPort port = SerialPort::open(device.path());
  ClientOptions o;
  o.strict = true;
  ProtocolClient client(port, o);
  const std::vector<Reply> replies = client.requestAll(numbered(12));
  ASSERT_EQ(replies.size(), 12u);
  for (int i = 0; i < 12; ++i) {
    EXPECT_TRUE(replies[size_t(i)].ok) << replies[size_t(i)].final_line;
    EXPECT_EQ(replies[size_t(i)].data, "echo servo " + std::to_string(i));
  }
  EXPECT_EQ(client.stats().resends, 1);
  EXPECT_THROW(client.call("fly"), DeviceError);
}

TEST(ProtocolClient, ErrorRepliesAreDeviceErrorsAndDamagedAnswersRecover) {
  FakeDevice device(62);
  SerialPort port = SerialPort::open(device.path());
  ClientOptions o;
  o.strict = true;
  ProtocolClient client(port, o);
  const Reply r = client.request("fly");  // set-up: strict, strict on; then #2 fly
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.final_line, endo::host::withChecksum("error: #2 unknown command"));
  EXPECT_EQ(r.errorReason(), "unknown command");
  EXPECT_THROW(client.call("fly"), DeviceError);
  // The answer to an executed line arrives damaged: the line goes again, the device refuses it
  // as already done (out of sequence), and the reply says its data was lost.
  device.corruptReply(device.received());
  const Reply lost = client.request("servo 1");
  EXPECT_TRUE(lost.ok);
  EXPECT_TRUE(lost.answer_lost);
  EXPECT_EQ(client.stats().answers_lost, 1);
  EXPECT_EQ(client.request("servo 2").data, "echo servo 2") << "the count goes on in step";
  EXPECT_EQ(endo::host::exitCodeFor(DeviceError("x")), 1);
}

TEST(ProtocolClient, ALostLineIsSentAgainAndEveryAnswerStaysInOrder) {
  FakeDevice device(62);
  SerialPort port = SerialPort::open(device.path());
  ClientOptions o;
  o.strict = true;
  ProtocolClient client(port, o);
  (void)client.capabilities();         // strict, strict on, version: 3 lines
  device.drop(device.received() + 2);  // the third of the lines below never arrives
  std::vector<std::string> lines;
  for (int i = 0; i < 8; ++i) lines.push_back("servo " + std::to_string(i));
  const std::vector<Reply> replies = client.requestAll(lines);
  ASSERT_EQ(replies.size(), lines.size());
  for (size_t i = 0; i < lines.size(); ++i) {
    EXPECT_TRUE(replies[i].ok) << i;
    EXPECT_FALSE(replies[i].answer_lost) << i;
    EXPECT_EQ(replies[i].data, "echo " + lines[i]) << i;
  }
  EXPECT_GE(client.stats().resends, 1);
}

TEST(ProtocolClient, AnswersThatNeverComeGiveUpAfterOneMoreTry) {
  FakeDevice device(62);
  SerialPort port = SerialPort::open(device.path());
  ClientOptions o;
  o.strict = true;
  o.timeout_ms = 200;
  ProtocolClient client(port, o);
  (void)client.capabilities();
  device.drop(device.received());  // lost once: the second try is answered
  EXPECT_EQ(client.request("servo 3").data, "echo servo 3");
  EXPECT_EQ(client.stats().resends, 1);
}

TEST(ProtocolClient, ExitCodesOfPortFailures) {
  using K = SerialError::Kind;
  EXPECT_EQ(endo::host::exitCodeFor(SerialError(K::kOpen, "")), 5);
  EXPECT_EQ(endo::host::exitCodeFor(SerialError(K::kDisconnected, "")), 3);
  EXPECT_EQ(endo::host::exitCodeFor(SerialError(K::kTimeout, "")), 4);
  EXPECT_EQ(endo::host::exitCodeFor(SerialError(K::kSilent, "")), 4);
}

TEST(ProtocolClient, CapabilityLinesOfThisAndOlderFirmware) {
  const endo::host::Capabilities c = endo::host::parseCapabilities(
      "ok endo-fw 1.2.0 protocol 2 segments 3 servos 13 inflight 62 queue 0 options "
      "strict,watchdog,eeprom,gripper");
  EXPECT_EQ(c.firmware, "1.2.0");
  EXPECT_EQ(c.protocol, 2);
  EXPECT_EQ(c.segments, 3);
  EXPECT_EQ(c.servos, 13);
  EXPECT_EQ(c.inflight_bytes, 62);
  EXPECT_TRUE(c.has("eeprom"));
  EXPECT_FALSE(c.has("queue"));
  const endo::host::Capabilities old =
      endo::host::parseCapabilities("ok endo-fw 1.1.0 protocol 1 segments 3 servos 13");
  EXPECT_EQ(old.inflight_bytes, 0);
  EXPECT_THROW(endo::host::parseCapabilities("ok 45.0"), DeviceError);
  EXPECT_EQ(endo::host::protocolChecksum("status"), 0x14u);  // docs/protocol.md: status*14
}

}  // namespace
