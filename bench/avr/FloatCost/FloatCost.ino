// FloatCost: CPU cycles of one soft-float operation and of the libm calls the mappings use,
// on the Uno's ATmega328P (no FPU) or in simavr at 16 MHz. These are the unit costs behind the
// pose budget in docs/firmware.md: a 2 ms pose is 32,000 cycles, about 200 float multiplies.
//
// Each figure is one call timed with Timer1 at clk/1, interrupts off, operands volatile so the
// compiler cannot fold them; the timer read itself is subtracted ("empty"). Output: one line
// per operation, then the sketch sleeps with interrupts off (simavr exits).
#include <math.h>

#include "../bench_support.h"

namespace {

volatile float a = 0.7f;
volatile float b = 1.3f;
volatile float r;
volatile int32_t i32 = 123456;
volatile int32_t r32;
volatile int64_t i64 = 123456789LL;
volatile int64_t r64;
volatile int16_t i16 = 12345;

uint16_t empty_cycles = 0;

void startTimer() {
  TCCR1A = 0;
  TCCR1B = 0;
  TCNT1 = 0;
  TCCR1B = _BV(CS10);
}

uint16_t stopTimer() {
  const uint16_t count = TCNT1;
  TCCR1B = 0;
  return count;
}

void report(const __FlashStringHelper* what, uint16_t cycles) {
  Serial.print(what);
  Serial.print(F(": "));
  Serial.print(cycles - empty_cycles);
  Serial.println(F(" cycles"));
}

#define TIME(label, statement)     \
  do {                             \
    startTimer();                  \
    statement;                     \
    report(F(label), stopTimer()); \
  } while (0)

}  // namespace

void setup() {
  Serial.begin(115200);
  cli();
  startTimer();
  empty_cycles = stopTimer();
  TIME("float add", r = a + b);
  TIME("float multiply", r = a * b);
  TIME("float divide", r = a / b);
  TIME("float compare", r32 = a < b);
  TIME("float to int32", r32 = static_cast<int32_t>(b));
  TIME("int32 to float", r = static_cast<float>(i32));
  TIME("sinf", r = sinf(a));
  TIME("cosf", r = cosf(a));
  TIME("atanf", r = atanf(b));
  TIME("sqrtf", r = sqrtf(a));
  TIME("int32 multiply", r32 = i32 * 12345L);
  TIME("int32 divide", r32 = i32 / 10L);
  TIME("int16 x int16 -> int32", r32 = static_cast<int32_t>(i16) * i16);
  TIME("int64 multiply", r64 = i64 * 98765LL);
  TIME("int32 x int32 -> int64", r64 = static_cast<int64_t>(i32) * i32);
  sei();
  endBenchmark();
}

void loop() {}
