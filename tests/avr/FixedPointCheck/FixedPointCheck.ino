// FixedPointCheck: the AVR forms of the integer primitives (fixed_point.cpp: the MUL-
// instruction mulShift16, and mulHigh16; the planner's smoothstep; the PCA9685 tick factor)
// against plain 64-bit formulas, on the chip. The host tests check the portable forms; this
// sketch checks the code as avr-gcc compiles it (16-bit int, its own 32-bit arithmetic).
//
// Edge values, then pseudo-random pairs of every magnitude. Output: one line per primitive
// ("NAME mismatches: N of M"), then "done"; simavr exits when the sketch sleeps.
#include <EndoContinuum.h>

#include "../../../bench/avr/bench_support.h"

namespace {

uint32_t state = 0x2545F491UL;

// xorshift32: a fixed sequence, so a failure is reproducible.
uint32_t next() {
  state ^= state << 13;
  state ^= state >> 17;
  state ^= state << 5;
  return state;
}

// A random value of a random magnitude (1 to 32 bits), either sign.
int32_t randomValue() {
  const uint8_t bits = static_cast<uint8_t>(1 + next() % 32);
  uint32_t v = next();
  if (bits < 32) v &= (1UL << bits) - 1;
  return (next() & 1) ? -static_cast<int32_t>(v) : static_cast<int32_t>(v);
}

const int32_t kEdges[] = {
    0,      1,       -1,       2,        -2,        0x7FFF,      0x8000,           -0x8000,
    0xFFFF, 0x10000, -0x10000, 0x7FFFFF, 0x1000000, 0x7FFFFFFFL, -0x7FFFFFFFL - 1, -0x7FFFFFFFL,
    113034, -113034, 102944,   12216795};
const uint8_t kEdgeCount = sizeof kEdges / sizeof kEdges[0];

int32_t referenceMulShift16(int32_t a, int32_t b) {
  // Modulo 2^32, as the primitive (its result is exact whenever it fits in 32 bits).
  return static_cast<int32_t>(static_cast<uint32_t>((static_cast<int64_t>(a) * b + 0x8000) >> 16));
}

uint16_t referenceMulHigh16(uint16_t a, uint32_t b) {
  return static_cast<uint16_t>((static_cast<uint64_t>(a) * b + 0x80000000ULL) >> 32);
}

void report(const __FlashStringHelper* name, uint32_t mismatches, uint32_t count) {
  Serial.print(name);
  Serial.print(F(" mismatches: "));
  Serial.print(mismatches);
  Serial.print(F(" of "));
  Serial.println(count);
}

}  // namespace

void setup() {
  Serial.begin(115200);
  uint32_t count = 0;
  uint32_t bad = 0;
  for (uint8_t i = 0; i < kEdgeCount; ++i) {
    for (uint8_t j = 0; j < kEdgeCount; ++j) {
      ++count;
      if (endo::mulShift16(kEdges[i], kEdges[j]) != referenceMulShift16(kEdges[i], kEdges[j]))
        ++bad;
    }
  }
  for (uint16_t n = 0; n < 20000; ++n) {
    const int32_t a = randomValue();
    const int32_t b = randomValue();
    ++count;
    if (endo::mulShift16(a, b) != referenceMulShift16(a, b)) {
      if (bad < 5) {
        Serial.print(F("mulShift16("));
        Serial.print(a);
        Serial.print(F(", "));
        Serial.print(b);
        Serial.println(F(") differs"));
      }
      ++bad;
    }
  }
  report(F("mulShift16"), bad, count);

  count = 0;
  bad = 0;
  for (uint16_t n = 0; n < 20000; ++n) {
    const uint16_t a = static_cast<uint16_t>(next());
    const uint32_t b = next() >> (next() % 32);
    // The primitive's contract: a result below 65536.
    if ((static_cast<uint64_t>(a) * b + 0x80000000ULL) >> 48) continue;
    ++count;
    if (endo::mulHigh16(a, b) != referenceMulHigh16(a, b)) ++bad;
  }
  report(F("mulHigh16"), bad, count);

  // Every input of the smoothstep, against its exact rounding (mirrored above the middle).
  count = 0;
  bad = 0;
  for (uint32_t u = 0; u <= 65536UL; ++u) {
    const uint64_t low = u <= 32768UL ? u : 65536UL - u;
    const uint32_t nearest =
        static_cast<uint32_t>((low * low * (196608ULL - 2 * low) + 0x80000000ULL) >> 32);
    const uint32_t expected = u <= 32768UL ? nearest : 65536UL - nearest;
    ++count;
    if (endo::smoothstepQ16(u) != expected) ++bad;
  }
  report(F("smoothstepQ16"), bad, count);

  // The tick factor for every prescale and oscillators across the calibration's range.
  count = 0;
  bad = 0;
  for (uint16_t prescale = 3; prescale <= 255; ++prescale) {
    for (uint32_t osc = endo::kMinOscillator_hz; osc <= endo::kMaxOscillator_hz; osc += 999983UL) {
      const uint64_t d = 16000000ULL * (prescale + 1u);
      const uint32_t expected =
          static_cast<uint32_t>(((static_cast<uint64_t>(osc) << 32) + d / 2) / d);
      ++count;
      if (static_cast<uint32_t>(endo::ticksPerPulseQ4_q32(osc, static_cast<uint8_t>(prescale))) !=
          expected) {
        ++bad;
      }
    }
  }
  report(F("ticksPerPulseQ4_q32"), bad, count);
  endBenchmark();
}

void loop() {}
