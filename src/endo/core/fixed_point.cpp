#include "fixed_point.h"

#include "progmem.h"

namespace endo {

namespace {
// kSinQuarter[i] = round(65536 sin(i pi / 256)), i = 0..127: one quarter wave in 128 steps
// (the 129th, sin(pi / 2) = 65536, does not fit in 16 bits and is written in sinQ16). Q16
// rather than Q15: the paper's boundary factor multiplies a small sine by 2 gaps.
const uint16_t kSinQuarter[128] ENDO_PROGMEM = {
    0,     804,   1608,  2412,  3216,  4019,  4821,  5623,  6424,  7224,  8022,  8820,  9616,
    10411, 11204, 11996, 12785, 13573, 14359, 15143, 15924, 16703, 17479, 18253, 19024, 19792,
    20557, 21320, 22078, 22834, 23586, 24335, 25080, 25821, 26558, 27291, 28020, 28745, 29466,
    30182, 30893, 31600, 32303, 33000, 33692, 34380, 35062, 35738, 36410, 37076, 37736, 38391,
    39040, 39683, 40320, 40951, 41576, 42194, 42806, 43412, 44011, 44604, 45190, 45769, 46341,
    46906, 47464, 48015, 48559, 49095, 49624, 50146, 50660, 51166, 51665, 52156, 52639, 53114,
    53581, 54040, 54491, 54934, 55368, 55794, 56212, 56621, 57022, 57414, 57798, 58172, 58538,
    58896, 59244, 59583, 59914, 60235, 60547, 60851, 61145, 61429, 61705, 61971, 62228, 62476,
    62714, 62943, 63162, 63372, 63572, 63763, 63944, 64115, 64277, 64429, 64571, 64704, 64827,
    64940, 65043, 65137, 65220, 65294, 65358, 65413, 65457, 65492, 65516, 65531,
};

// kWave[i] = round(32768 atan(4 cos(i pi / 512)) / atan(4)), i = 0..256: the paper's smoothed
// square wave over one quarter turn, 256 steps.
const uint16_t kWave[257] ENDO_PROGMEM = {
    32768, 32768, 32768, 32767, 32766, 32765, 32764, 32763, 32761, 32759, 32757, 32755, 32752,
    32749, 32746, 32743, 32740, 32736, 32732, 32728, 32724, 32719, 32715, 32710, 32704, 32699,
    32693, 32687, 32681, 32675, 32668, 32661, 32654, 32647, 32639, 32631, 32623, 32615, 32607,
    32598, 32589, 32579, 32570, 32560, 32550, 32540, 32529, 32518, 32507, 32496, 32484, 32472,
    32460, 32447, 32435, 32422, 32408, 32395, 32381, 32367, 32352, 32337, 32322, 32307, 32291,
    32275, 32259, 32242, 32225, 32208, 32191, 32173, 32154, 32136, 32117, 32098, 32078, 32058,
    32038, 32017, 31996, 31974, 31952, 31930, 31908, 31885, 31861, 31837, 31813, 31789, 31764,
    31738, 31712, 31686, 31659, 31632, 31604, 31576, 31547, 31518, 31488, 31458, 31428, 31397,
    31365, 31333, 31300, 31267, 31233, 31199, 31164, 31128, 31092, 31055, 31018, 30980, 30941,
    30902, 30862, 30821, 30780, 30738, 30695, 30652, 30608, 30563, 30517, 30471, 30424, 30375,
    30327, 30277, 30226, 30175, 30122, 30069, 30015, 29960, 29903, 29846, 29788, 29729, 29669,
    29607, 29545, 29481, 29416, 29351, 29283, 29215, 29145, 29074, 29002, 28928, 28853, 28777,
    28699, 28620, 28539, 28456, 28372, 28286, 28199, 28110, 28019, 27926, 27831, 27735, 27636,
    27536, 27433, 27328, 27221, 27112, 27001, 26887, 26771, 26652, 26531, 26407, 26281, 26151,
    26019, 25884, 25746, 25604, 25460, 25312, 25161, 25006, 24848, 24686, 24521, 24351, 24177,
    23999, 23817, 23631, 23440, 23244, 23044, 22839, 22628, 22413, 22192, 21965, 21733, 21495,
    21251, 21000, 20744, 20480, 20210, 19934, 19650, 19358, 19059, 18753, 18439, 18116, 17786,
    17447, 17099, 16743, 16378, 16003, 15620, 15227, 14824, 14412, 13991, 13559, 13118, 12666,
    12205, 11734, 11254, 10763, 10263, 9754,  9235,  8707,  8171,  7626,  7073,  6513,  5945,
    5371,  4790,  4204,  3613,  3017,  2418,  1816,  1212,  606,   0,
};

int32_t readTable(const uint16_t* table_P, uint16_t i) {
#if defined(__AVR__)
  return static_cast<int32_t>(pgm_read_word(table_P + i));
#else
  return static_cast<int32_t>(table_P[i]);
#endif
}

// a + (b - a) f / 65536, rounded. Neighbouring entries of either table differ by at most 805,
// so the product is 16 x 16 bits.
int32_t lerp(int32_t a, int32_t b, uint16_t f) {
  return a + ((static_cast<int32_t>(static_cast<int16_t>(b - a)) * f + 32768) >> 16);
}
}  // namespace

// a * b for 16-bit operands. avr-gcc at -Os calls its 32 x 32-bit routine for this (about
// 60 cycles with the call); the four MUL instructions take 20.
__attribute__((always_inline)) inline uint32_t mul16x16(uint16_t a, uint16_t b) {
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
  uint32_t product;
  asm("mul %A1, %A2\n\t"
      "movw %A0, r0\n\t"
      "mul %B1, %B2\n\t"
      "movw %C0, r0\n\t"
      "mul %A1, %B2\n\t"
      "add %B0, r0\n\t"
      "adc %C0, r1\n\t"
      "clr r1\n\t"
      "adc %D0, r1\n\t"
      "mul %B1, %A2\n\t"
      "add %B0, r0\n\t"
      "adc %C0, r1\n\t"
      "clr r1\n\t"
      "adc %D0, r1"
      : "=&r"(product)
      : "r"(a), "r"(b));
  return product;
#else
  return static_cast<uint32_t>(a) * b;
#endif
}

// Out of line: one copy of the sequence below. Neither form uses a 64-bit product, which
// avr-gcc expands into long code and slow library calls (280 cycles; this is about 100).
ENDO_NOINLINE int32_t mulShift16(int32_t a, int32_t b) {
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
  // The unsigned 64-bit product's bytes 2..5 from the 8 x 8-bit products that reach them,
  // plus 2^15 for the rounding, then the two's-complement corrections of the C form below.
  // tests/avr/FixedPointCheck compares it with the 64-bit formula on the chip.
  int32_t result;
  uint8_t byte1;
  uint8_t zero;
  asm("clr %[z]\n\t"
      "clr %A[r]\n\t"
      "clr %B[r]\n\t"
      "clr %C[r]\n\t"
      "clr %D[r]\n\t"
      "ldi %[c], 0x80\n\t"
      // byte 0 of a0 b0 is dropped: nothing else reaches byte 0, so it never carries.
      "mul %A[a], %A[b]\n\t"
      "add %[c], r1\n\t"
      "adc %A[r], %[z]\n\t"
      // bytes 1-2: a0 b1, a1 b0
      "mul %A[a], %B[b]\n\t"
      "add %[c], r0\n\t"
      "adc %A[r], r1\n\t"
      "adc %B[r], %[z]\n\t"
      "adc %C[r], %[z]\n\t"
      "adc %D[r], %[z]\n\t"
      "mul %B[a], %A[b]\n\t"
      "add %[c], r0\n\t"
      "adc %A[r], r1\n\t"
      "adc %B[r], %[z]\n\t"
      "adc %C[r], %[z]\n\t"
      "adc %D[r], %[z]\n\t"
      // bytes 2-3: a0 b2, a1 b1, a2 b0
      "mul %A[a], %C[b]\n\t"
      "add %A[r], r0\n\t"
      "adc %B[r], r1\n\t"
      "adc %C[r], %[z]\n\t"
      "adc %D[r], %[z]\n\t"
      "mul %B[a], %B[b]\n\t"
      "add %A[r], r0\n\t"
      "adc %B[r], r1\n\t"
      "adc %C[r], %[z]\n\t"
      "adc %D[r], %[z]\n\t"
      "mul %C[a], %A[b]\n\t"
      "add %A[r], r0\n\t"
      "adc %B[r], r1\n\t"
      "adc %C[r], %[z]\n\t"
      "adc %D[r], %[z]\n\t"
      // bytes 3-4: a0 b3, a1 b2, a2 b1, a3 b0
      "mul %A[a], %D[b]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "mul %B[a], %C[b]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "mul %C[a], %B[b]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "mul %D[a], %A[b]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      // bytes 4-5: a1 b3, a2 b2, a3 b1
      "mul %B[a], %D[b]\n\t"
      "add %C[r], r0\n\t"
      "adc %D[r], r1\n\t"
      "mul %C[a], %C[b]\n\t"
      "add %C[r], r0\n\t"
      "adc %D[r], r1\n\t"
      "mul %D[a], %B[b]\n\t"
      "add %C[r], r0\n\t"
      "adc %D[r], r1\n\t"
      // byte 5: the low bytes of a2 b3, a3 b2
      "mul %C[a], %D[b]\n\t"
      "add %D[r], r0\n\t"
      "mul %D[a], %C[b]\n\t"
      "add %D[r], r0\n\t"
      "clr r1\n\t"
      // signed: a < 0 takes b's low half off bytes 4-5, b < 0 takes a's
      "sbrs %D[a], 7\n\t"
      "rjmp 1f\n\t"
      "sub %C[r], %A[b]\n\t"
      "sbc %D[r], %B[b]\n"
      "1:\n\t"
      "sbrs %D[b], 7\n\t"
      "rjmp 2f\n\t"
      "sub %C[r], %A[a]\n\t"
      "sbc %D[r], %B[a]\n"
      "2:"
      : [r] "=&r"(result), [c] "=&d"(byte1), [z] "=&r"(zero)
      : [a] "r"(a), [b] "r"(b));
  return result;
#else
  // Unsigned first: with a = ah 2^16 + al and b = bh 2^16 + bl,
  // a b / 2^16 = ah bh 2^16 + ah bl + al bh + al bl / 2^16, summed modulo 2^32 (the result
  // is exact whenever it fits in 32 bits).
  const uint32_t ua = static_cast<uint32_t>(a);
  const uint32_t ub = static_cast<uint32_t>(b);
  const uint16_t al = static_cast<uint16_t>(ua);
  const uint16_t bl = static_cast<uint16_t>(ub);
  const uint16_t ah = static_cast<uint16_t>(ua >> 16);
  const uint16_t bh = static_cast<uint16_t>(ub >> 16);
  uint32_t sum = (mul16x16(al, bl) + static_cast<uint32_t>(0x8000)) >> 16;
  sum += mul16x16(ah, bl);
  sum += mul16x16(al, bh);
  uint16_t top = static_cast<uint16_t>(static_cast<uint32_t>(ah) * bh);
  // Signed: a negative a is ua - 2^32, which takes 2^16 b (modulo 2^32: bl 2^16) off the
  // result; the same for b.
  if (a < 0) top = static_cast<uint16_t>(top - bl);
  if (b < 0) top = static_cast<uint16_t>(top - al);
  sum += static_cast<uint32_t>(top) << 16;
  return static_cast<int32_t>(sum);
#endif
}

ENDO_NOINLINE uint16_t mulHigh16(uint16_t a, uint32_t b) {
  // a b = a bh 2^16 + a bl; rounded, (a b + 2^31) / 2^32 = (a bh + a bl / 2^16 + 2^15) / 2^16.
  const uint32_t low = mul16x16(a, static_cast<uint16_t>(b));
  const uint32_t mid = mul16x16(a, static_cast<uint16_t>(b >> 16)) + (low >> 16);
  return static_cast<uint16_t>((mid + 0x8000UL) >> 16);
}

// Out of line: used at every float edge, it saved 194 bytes of flash on the AVR (measured).
ENDO_NOINLINE int32_t roundToInt(float x) {
  // The cast truncates towards zero, so adding half of the sign rounds halves away from it.
  // NOLINTNEXTLINE(bugprone-incorrect-roundings): intended, and no lroundf call on the AVR.
  return static_cast<int32_t>(x >= 0.0f ? x + 0.5f : x - 0.5f);
}

int32_t binaryFromRadians(float angle_rad) { return roundToInt(angle_rad * kBinaryPerRad); }

bool binaryFromDegrees(int32_t mantissa, uint8_t decimals, int32_t& out) {
  // To millidegrees first: exact for up to three decimals (one product), rounded beyond.
  const int32_t kLimit_mdeg = 1000000;
  int32_t mdeg = mantissa;
  if (decimals > 3) {
    int32_t divisor = 1;
    for (uint8_t k = 3; k < decimals; ++k) divisor *= 10;
    mdeg = (mdeg >= 0 ? mdeg + divisor / 2 : mdeg - divisor / 2) / divisor;
  } else {
    // 10^(3 - decimals), and the largest mantissa that stays within 1000 deg at that scale
    // (if-else, not a switch: avr-gcc turns a switch of constants into a table in RAM).
    int32_t scale = 1;
    int32_t limit = kLimit_mdeg;
    if (decimals == 0) {
      scale = 1000;
      limit = 1000;
    } else if (decimals == 1) {
      scale = 100;
      limit = 10000;
    } else if (decimals == 2) {
      scale = 10;
      limit = 100000;
    }
    if (mdeg > limit || mdeg < -limit) return false;
    mdeg *= scale;
  }
  if (mdeg > kLimit_mdeg || mdeg < -kLimit_mdeg) return false;
  // units = mdeg * 65536 / 360000 = mdeg * 1024 / 5625. A product with the rounded factor
  // 3054199 / 2^24 comes within 0.02 of it (shifts by whole bytes: cheap on the AVR); the
  // remainder then settles the rounding exactly (5625 is odd: never a tie), with no division.
  const int32_t kUnitsPerMdegQ24 = 3054199;
  int32_t units = (mulShift16(mdeg, kUnitsPerMdegQ24) + 128) >> 8;
  const int32_t remainder = mdeg * 1024 - units * 5625;
  if (remainder > 2812) ++units;
  if (remainder < -2812) --units;
  out = units;
  return true;
}

int32_t centidegreesFromBinary(int32_t angle) {
  // 36000 / 65536 = 1125 / 2048, rounded on the magnitude: halves away from zero.
  if (angle < 0) return -centidegreesFromBinary(-angle);
  return static_cast<int32_t>((static_cast<uint32_t>(angle) * 1125UL + 1024UL) >> 11);
}

float radiansFromBinary(int32_t angle) { return static_cast<float>(angle) / kBinaryPerRad; }

int32_t sinQ16(BinaryAngle32 angle) {
  const uint8_t quadrant = static_cast<uint8_t>(angle >> 24) >> 6;
  uint32_t within = angle & static_cast<uint32_t>(0x3FFFFFFF);  // 2^30 = a quarter turn
  // sin rises over quadrants 0 and 2 and falls over 1 and 3: mirror the falling ones.
  if (quadrant & 1) within = static_cast<uint32_t>(0x40000000) - within;
  // 128 steps of 2^23: the step is bits 23..29, the fraction bits 7..22 (built from
  // byte-aligned pieces; the AVR shifts 32 bits by one bit per instruction pair).
  const uint16_t i = static_cast<uint16_t>(static_cast<uint16_t>(within >> 16) >> 7);
  const uint16_t f = static_cast<uint16_t>((static_cast<uint16_t>(within >> 8) << 1) |
                                           (static_cast<uint8_t>(within) >> 7));
  int32_t value = kOneQ16;
  if (i < 128) {
    value = readTable(kSinQuarter, i);
    if (f != 0) {
      // The step past the table's end is sin(pi / 2) = 1.
      value =
          lerp(value, i == 127 ? kOneQ16 : readTable(kSinQuarter, static_cast<uint16_t>(i + 1)), f);
    }
  }
  return quadrant & 2 ? -value : value;
}

int32_t smoothedWaveQ15(uint32_t phi) {
  if (phi >= kWaveQuarter) return 0;
  // 256 steps of 256: the step is the high byte, the fraction the low one scaled to 16 bits.
  const uint16_t i = static_cast<uint16_t>(phi) >> 8;
  const uint16_t f = static_cast<uint16_t>(static_cast<uint16_t>(phi) << 8);
  const int32_t a = readTable(kWave, i);
  return f == 0 ? a : lerp(a, readTable(kWave, static_cast<uint16_t>(i + 1)), f);
}

}  // namespace endo
