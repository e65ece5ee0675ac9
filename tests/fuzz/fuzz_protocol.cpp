// libFuzzer target: arbitrary bytes into the serial protocol of the default ENDO.
//
// Beyond "no crash, no UB" (ASan/UBSan), it checks the protocol's promises on every input:
// - each non-blank line is answered by exactly one "ok..." or "error: ..." line (plus any
//   "warning:"/"info:" lines the robot sends on its own);
// - no PCA9685 write is ever outside the servos' configured limits;
// - a line answered "error" changes no servo target.
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include <string>

#include "endo/core/controller.h"
#include "endo/core/protocol.h"
#include "endo/firmware/default_robot.h"

namespace {

class LimitCheckingBus : public endo::ServoBus {
 public:
  bool writeTicks(uint8_t first, const uint16_t* ticks, uint8_t count) override {
    for (uint8_t i = 0; i < count; ++i) {
      const uint8_t ch = static_cast<uint8_t>(first + i);
      if (ch > 15 || ticks[i] < lo[ch] || ticks[i] > hi[ch]) abort();
    }
    return true;
  }
  bool allOff() override { return true; }
  bool setPrescale(uint8_t p) override {
    prescale = p;
    return true;
  }
  uint16_t lo[16];
  uint16_t hi[16];
  uint8_t prescale = 121;
};

class Sink : public endo::TextSink {
 public:
  void write(const char* text, uint8_t length) override { out.append(text, length); }
  std::string out;
};

class RamStore : public endo::ByteStore {
 public:
  RamStore() {
    for (uint8_t& b : bytes) b = 0xFF;
  }
  uint8_t read(uint16_t a) const override { return bytes[a]; }
  void write(uint16_t a, uint8_t v) override { bytes[a] = v; }
  uint16_t size() const override { return sizeof bytes; }
  uint8_t bytes[1024];
};

// Widens bus's bounds by the ticks of each servo's limits at oscillator osc.
void addBounds(LimitCheckingBus& bus, uint32_t osc) {
  const endo::RobotConfig& r = kEndoRobot;
  const uint8_t p = endo::pca9685Prescale(osc, r.pca9685.frame_hz);
  for (uint8_t i = 0; i < r.segment_count; ++i) {
    for (uint8_t k = 0; k < r.segments[i].tendon_count; ++k) {
      const endo::ServoConfig& s = r.segments[i].tendons[k].servo;
      const uint16_t a = endo::pulseToTicks(endo::servoAngleToPulse_us(s, s.min_angle_deg), osc, p);
      const uint16_t b = endo::pulseToTicks(endo::servoAngleToPulse_us(s, s.max_angle_deg), osc, p);
      if (a < bus.lo[s.channel]) bus.lo[s.channel] = a;
      if (b > bus.hi[s.channel]) bus.hi[s.channel] = b;
    }
  }
  endo::ServoConfig g{};
  g.min_pulse_us = r.gripper.min_pulse_us;
  g.max_pulse_us = r.gripper.max_pulse_us;
  g.range_deg = r.gripper.range_deg;
  const uint16_t a = endo::pulseToTicks(endo::servoAngleToPulse_us(g, r.gripper.open_deg), osc, p);
  const uint16_t b =
      endo::pulseToTicks(endo::servoAngleToPulse_us(g, r.gripper.closed_deg), osc, p);
  if (a < bus.lo[r.gripper.channel]) bus.lo[r.gripper.channel] = a;
  if (b > bus.hi[r.gripper.channel]) bus.hi[r.gripper.channel] = b;
}

// Ticks bounds for the limits at any calibrated oscillator the protocol accepts. Ticks are not
// monotonic in the oscillator: the prescale is rounded, so within one prescale value ticks grow
// with the oscillator and drop where the prescale steps up ("cal osc 21000000" writes fewer
// ticks than both ends of the range). The extremes are at the ends of each prescale's range:
// every prescale step is found (1 kHz scan, then bisection to the exact hertz) and both of its
// sides are included. Computed once: the robot and the range never change.
const LimitCheckingBus& bounds() {
  static LimitCheckingBus bus;
  static bool done = false;
  if (done) return bus;
  for (int ch = 0; ch < 16; ++ch) {
    bus.lo[ch] = 0xFFFF;
    bus.hi[ch] = 0;
  }
  const float frame_hz = kEndoRobot.pca9685.frame_hz;
  addBounds(bus, endo::kMinOscillator_hz);
  addBounds(bus, endo::kMaxOscillator_hz);
  uint32_t prev = endo::kMinOscillator_hz;
  for (uint32_t osc = prev + 1000; prev < endo::kMaxOscillator_hz; prev = osc, osc += 1000) {
    if (osc > endo::kMaxOscillator_hz) osc = endo::kMaxOscillator_hz;
    if (endo::pca9685Prescale(osc, frame_hz) == endo::pca9685Prescale(prev, frame_hz)) continue;
    uint32_t lo = prev;  // same prescale as prev
    uint32_t hi = osc;   // a larger one
    while (hi - lo > 1) {
      const uint32_t mid = lo + (hi - lo) / 2;
      if (endo::pca9685Prescale(mid, frame_hz) == endo::pca9685Prescale(prev, frame_hz)) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    addBounds(bus, lo);
    addBounds(bus, hi);
  }
  done = true;
  return bus;
}

size_t countAnswers(const std::string& out) {
  size_t answers = 0;
  size_t pos = 0;
  while (pos < out.size()) {
    const size_t end = out.find("\r\n", pos);
    if (end == std::string::npos) abort();  // every output line is terminated
    const std::string line = out.substr(pos, end - pos);
    if (line.rfind("ok", 0) == 0 || line.rfind("error: ", 0) == 0) {
      ++answers;
    } else if (line.rfind("warning: ", 0) != 0 && line.rfind("info: ", 0) != 0) {
      abort();  // an unknown kind of line
    }
    pos = end + 2;
  }
  return answers;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  LimitCheckingBus bus;
  const LimitCheckingBus& limits = bounds();
  for (int ch = 0; ch < 16; ++ch) {
    bus.lo[ch] = limits.lo[ch];
    bus.hi[ch] = limits.hi[ch];
  }
  Sink sink;
  RamStore store;
  endo::Controller controller(&kEndoBoard, bus, endo::Mapping::kPaper);
  endo::Protocol protocol(controller, sink, &store, 0);
  protocol.begin(0);
  sink.out.clear();
  uint32_t now = 0;
  std::string line;
  for (size_t i = 0; i < size; ++i) {
    const char c = static_cast<char>(data[i]);
    if (c == '\n' || c == '\r') {
      float before[endo::kMaxServos];
      for (uint8_t s = 0; s < controller.servoCount(); ++s)
        before[s] = controller.servoTarget_deg(s);
      sink.out.clear();
      protocol.receive(c, now);
      bool blank = true;
      // Blank: only spaces and tabs (a line of separators such as ",,," is answered as an
      // unknown command, docs/protocol.md).
      for (char ch : line) blank = blank && (ch == ' ' || ch == '\t');
      // A line past the length limit is answered "line too long" even when it is all blanks.
      if (line.size() > endo::kMaxLineLength) blank = false;
      const size_t answers = countAnswers(sink.out);
      if (answers != (blank ? 0u : 1u)) abort();
      if (sink.out.rfind("error: ", 0) == 0) {
        for (uint8_t s = 0; s < controller.servoCount(); ++s) {
          if (controller.servoTarget_deg(s) != before[s] &&
              controller.state() != endo::MotionState::kRelaxed) {
            abort();  // a rejected line moved a servo
          }
        }
      }
      line.clear();
      // Time passes between lines: moves run, the watchdog may fire.
      now += static_cast<uint32_t>(data[i]) * 7u;
      for (int k = 0; k < 4; ++k) protocol.update(now += 25);
    } else {
      line.push_back(c);
      protocol.receive(c, now);
    }
  }
  return 0;
}
