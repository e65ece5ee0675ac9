// Shared by the AVR benchmark and check sketches (bench/avr, tests/avr): how a benchmark ends.
#ifndef ENDO_FIRMWARE_BENCH_SUPPORT_H
#define ENDO_FIRMWARE_BENCH_SUPPORT_H

#include <Arduino.h>
#include <avr/interrupt.h>
#include <avr/sleep.h>

/// Prints "done" (scripts/avr-bench.sh waits for it), then sleeps with interrupts off: on the
/// board the sketch stops, and simavr exits.
inline void endBenchmark() {
  Serial.println(F("done"));
  Serial.flush();
  cli();
  sleep_enable();
  sleep_cpu();
}

#endif  // ENDO_FIRMWARE_BENCH_SUPPORT_H
