/**
 * @file progmem.h
 * @brief Read-only data in program memory on AVR, ordinary memory elsewhere.
 *
 * The Uno has 2 KB of RAM and 32 KB of flash. The robot description (about 530 bytes for
 * ENDO) lives in flash on AVR and is copied to the stack only while a pose is computed, so it
 * costs no static RAM. On the host the same code reads ordinary memory.
 */
#ifndef ENDO_CORE_PROGMEM_H
#define ENDO_CORE_PROGMEM_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#if defined(__AVR__)
#include <avr/pgmspace.h>
/// Places a constant in program memory (flash) on AVR.
#define ENDO_PROGMEM PROGMEM
#else
#define ENDO_PROGMEM
#endif

/// Keeps a function out of line. The functions that copy the robot (about 530 bytes) onto
/// the stack carry it, so that link-time inlining cannot place two such copies in one frame:
/// the Uno has 2 KB of RAM for everything.
#if defined(__GNUC__)
#define ENDO_NOINLINE __attribute__((noinline))
#else
#define ENDO_NOINLINE
#endif

namespace endo {

/// Copies n bytes that were declared ENDO_PROGMEM into RAM.
inline void copyFromProgmem(void* dst, const void* src_P, size_t n) {
#if defined(__AVR__)
  memcpy_P(dst, src_P, n);
#else
  memcpy(dst, src_P, n);
#endif
}

/// Reads a pointer from a table declared ENDO_PROGMEM (e.g. a table of flash strings).
inline const char* readProgmemPointer(const char* const* p) {
#if defined(__AVR__)
  return reinterpret_cast<const char*>(pgm_read_word(p));
#else
  return *p;
#endif
}

/// Reads one byte declared ENDO_PROGMEM.
inline uint8_t readProgmemByte(const uint8_t* p) {
#if defined(__AVR__)
  return pgm_read_byte(p);
#else
  return *p;
#endif
}

/// Reads one character declared ENDO_PROGMEM.
inline char readProgmemChar(const char* p) {
#if defined(__AVR__)
  return static_cast<char>(pgm_read_byte(p));
#else
  return *p;
#endif
}

}  // namespace endo

#endif  // ENDO_CORE_PROGMEM_H
