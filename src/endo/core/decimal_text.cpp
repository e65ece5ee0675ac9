#include "decimal_text.h"

#include "progmem.h"

namespace endo {

namespace {
// Powers of ten for digit extraction by subtraction: on the AVR a 32-bit division costs about
// 630 cycles and pulls in the library's divider; at most 9 subtractions per digit cost less.
const uint32_t kPow10[10] ENDO_PROGMEM = {
    1000000000UL, 100000000UL, 10000000UL, 1000000UL, 100000UL, 10000UL, 1000UL, 100UL, 10UL, 1UL};

uint32_t readPow10(const uint32_t* p_P) {
#if defined(__AVR__)
  return pgm_read_dword(p_P);
#else
  return *p_P;
#endif
}

// Writes value in decimal, with a '.' before its last `decimals` digits (as many leading
// zeros as that needs: 5 with 2 decimals is "0.05"); returns the length.
uint8_t formatFixed(uint32_t value, uint8_t decimals, char* buf) {
  char* out = buf;
  const uint8_t last_leading = static_cast<uint8_t>(decimals + 1);
  const uint32_t* p_P = kPow10;
  for (uint8_t k = 10; k > 0; --k, ++p_P) {  // k: digits left, this one included
    const uint32_t p = readPow10(p_P);
    char d = '0';
    while (value >= p) {
      value = value - p;
      ++d;
    }
    if (out == buf && d == '0' && k > last_leading) continue;  // a leading zero
    if (k == decimals) *out++ = '.';
    *out++ = d;
  }
  return static_cast<uint8_t>(out - buf);
}
}  // namespace

uint8_t formatUint(uint32_t value, char* buf) { return formatFixed(value, 0, buf); }

uint8_t formatDecimal(int32_t value, uint8_t decimals, char* buf) {
  uint8_t n = 0;
  uint32_t magnitude = static_cast<uint32_t>(value);
  if (value < 0) {
    buf[n++] = '-';
    magnitude = 0u - magnitude;  // also right for the most negative value
  }
  return static_cast<uint8_t>(n + formatFixed(magnitude, decimals, buf + n));
}

bool scaleDecimal(const Decimal& number, uint8_t decimals, int32_t& out) {
  uint32_t magnitude = static_cast<uint32_t>(number.mantissa);
  const bool negative = number.mantissa < 0;
  if (negative) magnitude = 0u - magnitude;
  uint8_t have = number.decimals;
  for (; have < decimals; ++have) {  // more digits wanted: times ten, while it fits
    if (magnitude > 214748364UL) return false;
    magnitude *= 10u;
  }
  if (have > decimals) {  // fewer: one division by the power of ten, rounded once
    const uint32_t p = readPow10(&kPow10[9 - (have - decimals)]);
    magnitude = (magnitude + p / 2u) / p;
  }
  if (magnitude > 0x7FFFFFFFUL) return false;
  out = negative ? -static_cast<int32_t>(magnitude) : static_cast<int32_t>(magnitude);
  return true;
}

uint32_t powerOfTen(uint8_t n) { return readPow10(&kPow10[9 - n]); }

}  // namespace endo
