// PoseBenchmark: CPU cycles to parse, map and write a full 3-segment pose, on the Uno (or in
// simavr at 16 MHz). Timer1 counts every CPU cycle (prescaler 1, overflows counted), so the
// figures are exact cycles including interrupts that fire meanwhile (millis()).
//
// Measured per pose, averaged over the poses below: the protocol handling "pose ..." (parse,
// validate, map, clamp, plan) plus the first update() with a bus that discards the writes,
// i.e. the CPU cost of a pose; the controller's share of it; then the core's calls alone (both
// mappings); and the deepest the stack went (free RAM painted with a pattern at start-up,
// searched for the lowest overwritten byte), after booting with a valid calibration in EEPROM. I2C
// time is not included: a full pose is 2 bursts, 56 bytes, about 1.3 ms at 400 kHz (the digital
// twin measures it on its bus). Output: one line per figure, then the sketch sleeps with interrupts
// off (simavr exits).
#include <EndoContinuum.h>
#include <avr/interrupt.h>

#include "../bench_support.h"

namespace {

volatile uint16_t overflows = 0;
volatile uint16_t keep = 0;  // results go here, so the optimiser cannot drop the timed calls

// Discards the writes: the figures are CPU time. I2C time is the digital twin's to measure
// (issue 4) and the bus's to spend: a full pose is 56 bytes, about 1.3 ms at 400 kHz.
class BenchBus : public endo::ServoBus {
 public:
  bool writeTicks(uint8_t, const uint16_t*, uint8_t) override { return true; }
  bool allOff() override { return true; }
  bool setPrescale(uint8_t) override { return true; }
};

class NullSink : public endo::TextSink {
 public:
  void write(const char*, uint8_t) override {}
};

const char kPoses[][28] PROGMEM = {
    "pose 10 45 100 30 200 60", "pose 0 90 90 45 180 30",   "pose 45 20 135 70 225 10",
    "pose 300 60 30 60 120 80", "pose 90 0 0 90 270 45",    "pose 12.5 33.3 80 5 359 89",
    "pose 180 75 270 25 0 55",  "pose 225 40 315 80 45 35",
};
const uint8_t kPoseCount = sizeof kPoses / sizeof kPoses[0];
char line_buffer[28];

// The i-th pose line, copied from flash (RAM is kept for the stack measurement).
const char* poseLine(uint8_t i) {
  strcpy_P(line_buffer, kPoses[i]);
  return line_buffer;
}

void startTimer() {
  TCCR1A = 0;
  TCCR1B = 0;
  TCNT1 = 0;
  overflows = 0;
  TIFR1 = _BV(TOV1);
  TIMSK1 = _BV(TOIE1);
  TCCR1B = _BV(CS10);  // clk/1: one count per CPU cycle
}

uint32_t stopTimer() {
  // Read before stopping the clock (simavr updates TCNT1 from the running timer).
  const uint8_t sreg = SREG;
  cli();
  const uint16_t count = TCNT1;
  const bool pending = TIFR1 & _BV(TOV1);
  const uint16_t wraps = overflows;
  TCCR1B = 0;
  SREG = sreg;
  uint32_t cycles = (static_cast<uint32_t>(wraps) << 16) | count;
  if (pending && count < 0x8000) cycles += 65536UL;  // an overflow not yet serviced
  return cycles;
}

void report(const __FlashStringHelper* what, uint32_t cycles) {
  Serial.print(what);
  Serial.print(F(": "));
  Serial.print(cycles);
  Serial.print(F(" cycles = "));
  Serial.print(cycles / 16UL);
  Serial.println(F(" us at 16 MHz"));
}

// The pose of a parsed "pose T1 T2 T1 T2 T1 T2" line, degrees to binary angles as the
// protocol converts them (integers only).
endo::FixedPose fixedPoseOf(const endo::Command& cmd) {
  endo::FixedPose pose = endo::FixedPose();
  for (uint8_t s = 0; s < 3; ++s) {
    int32_t theta1 = 0;
    const endo::Decimal& t1 = cmd.fields[2 * s].number;
    const endo::Decimal& t2 = cmd.fields[2 * s + 1].number;
    endo::binaryFromDegrees(t1.mantissa, t1.decimals, theta1);
    endo::binaryFromDegrees(t2.mantissa, t2.decimals, pose.theta2[s]);
    pose.theta1[s] = static_cast<endo::BinaryAngle>(theta1);
  }
  return pose;
}

// Cycles of the pieces of a pose, straight through the integer core (no protocol, no
// planner): parse, degrees to binary angles, the mapping, and pull -> pulse -> ticks for the
// twelve tendon servos, as the controller runs them.
void breakdown(endo::Mapping mapping) {
  endo::BoardConfig board;
  memcpy_P(&board, endo::defaultBoard_P(), sizeof board);
  const endo::RobotGeometry& geometry = board.geometry;
  endo::ServoLine lines[12];
  for (uint8_t s = 0; s < 12; ++s) lines[s] = endo::servoLine(board.servos[s]);
  const int32_t ticks_per_q4 = endo::ticksPerPulseQ4_q32(board.oscillator_hz, 121);
  endo::Command cmd;
  uint32_t parse = 0, convert = 0, map = 0, servos = 0;
  for (uint8_t i = 0; i < kPoseCount; ++i) {
    startTimer();
    const char* line = poseLine(i);
    endo::parseCommand(line, static_cast<uint8_t>(strlen(line)), cmd);
    parse += stopTimer();
    startTimer();
    const endo::FixedPose fixed = fixedPoseOf(cmd);
    convert += stopTimer();
    endo::TendonPullsUm pulls;
    startTimer();
    endo::tendonPulls(mapping, geometry, fixed, pulls);
    map += stopTimer();
    uint16_t ticks = 0;
    startTimer();
    for (uint8_t s = 0; s < 12; ++s) {
      uint8_t limit;
      const uint16_t pulse = endo::pullToPulseQ4(lines[s], pulls.pull_um[s / 4][s % 4], limit);
      ticks = static_cast<uint16_t>(ticks + endo::pulseQ4ToTicks(pulse, ticks_per_q4));
    }
    servos += stopTimer();
    keep = static_cast<uint16_t>(keep + ticks);
  }
  report(F("  parse"), parse / kPoseCount);
  report(F("  degrees to binary angles"), convert / kPoseCount);
  report(F("  tendonPulls"), map / kPoseCount);
  report(F("  12 x pullToPulseQ4 + pulseQ4ToTicks"), servos / kPoseCount);
}

uint32_t measure(endo::Protocol& protocol, endo::Controller& controller, uint32_t& now) {
  uint32_t total = 0;
  for (uint8_t i = 0; i < kPoseCount; ++i) {
    const char* line = poseLine(i);
    startTimer();
    protocol.handleLine(line, static_cast<uint8_t>(strlen(line)), now);
    controller.update(now);  // the first write of the move
    total += stopTimer();
    // Let the move finish so every measured pose starts from holding.
    now += controller.moveDuration() + 1;
    controller.update(now);
  }
  return total / kPoseCount;
}

// Cycles of the controller's share of a pose (the protocol's share is the rest of "pose
// compute"): setPose (validate, map, clamp, plan) and the first update() (interpolate, write).
__attribute__((noinline)) void controllerBreakdown(endo::Controller& controller, uint32_t& now) {
  endo::Command cmd;
  uint32_t set = 0, write = 0;
  for (uint8_t i = 0; i < kPoseCount; ++i) {
    const char* line = poseLine(i);
    endo::parseCommand(line, static_cast<uint8_t>(strlen(line)), cmd);
    const endo::FixedPose pose = fixedPoseOf(cmd);
    startTimer();
    controller.setPose(pose, now);
    set += stopTimer();
    startTimer();
    controller.update(now);
    write += stopTimer();
    now += controller.moveDuration() + 1;
    controller.update(now);
  }
  report(F("  setPose"), set / kPoseCount);
  report(F("  first update"), write / kPoseCount);
}

}  // namespace

ISR(TIMER1_OVF_vect) { ++overflows; }

// Stack depth: paint the free RAM between the end of .bss and the stack with a pattern, run
// the measurements, then find the lowest painted byte that was overwritten.
extern uint8_t __heap_start;
const uint8_t kPaint = 0xA5;

void paintStack() {
  uint8_t here;
  for (uint8_t* p = &__heap_start; p < &here - 16; ++p) *p = kPaint;
}

uint16_t stackDepth() {
  const uint8_t* p = &__heap_start;
  while (*p == kPaint && p < reinterpret_cast<uint8_t*>(RAMEND)) ++p;
  return static_cast<uint16_t>(RAMEND + 1 - reinterpret_cast<uintptr_t>(p));
}

NullSink sink;
BenchBus bus;
endo::Controller controller(endo::defaultBoard_P(), bus, endo::Mapping::kPaper);
endo::EepromStore eeprom;
endo::Protocol protocol(controller, sink, &eeprom, 0);

void setup() {
  paintStack();
  Serial.begin(115200);
  uint32_t now = 0;
  {
    // A valid calibration in EEPROM, so begin() takes its deepest path (read, check, apply).
    endo::Calibration defaults;
    controller.defaultCalibration(defaults);
    endo::saveCalibration(eeprom, 0, defaults);
    protocol.begin(now);
    protocol.handleLine("pose 0 10 0 10 0 10", 19, now);  // leave Relaxed first
    now += controller.moveDuration() + 1;
    controller.update(now);
    report(F("pose compute, paper mapping"), measure(protocol, controller, now));
    protocol.handleLine("mapping cc", 10, now);
    report(F("pose compute, cc mapping"), measure(protocol, controller, now));
    // The deepest the stack went in the protocol's pose path (SerialControl's path).
    Serial.print(F("peak stack, protocol pose path: "));
    Serial.print(stackDepth());
    Serial.println(F(" bytes"));
    protocol.handleLine("mapping paper", 13, now);
    Serial.println(F("paper mapping, controller:"));
    controllerBreakdown(controller, now);
    Serial.println(F("paper mapping, core calls alone:"));
    breakdown(endo::Mapping::kPaper);
    Serial.println(F("cc mapping, core calls alone:"));
    breakdown(endo::Mapping::kConstantCurvature);
  }
  endBenchmark();
}

void loop() {}
