/**
 * @file decimal_text.h
 * @brief Decimal text in integers: what the protocol prints and reads, with no float and no
 * 32-bit division on the board's reply path.
 */
#ifndef ENDO_CORE_DECIMAL_TEXT_H
#define ENDO_CORE_DECIMAL_TEXT_H

#include <stdint.h>

#include "command_parser.h"

namespace endo {

/**
 * Formats value / 10^decimals (decimals 0..9) into buf (at least 13 bytes), with exactly that
 * many digits after the point ("-0.05" for -5 with 2 decimals); returns the length. The
 * protocol prints every quantity this way, in integers: no float on the board's reply path.
 */
uint8_t formatDecimal(int32_t value, uint8_t decimals, char* buf);

/**
 * The decimal as typed, scaled to `decimals` digits after the point and rounded to nearest
 * (halves away from zero) when it was typed with more: "12.345" with 2 decimals is 1235.
 * False when the result does not fit 32 bits.
 */
bool scaleDecimal(const Decimal& number, uint8_t decimals, int32_t& out);

/// Formats an unsigned integer into buf (at least 11 bytes); returns the length.
uint8_t formatUint(uint32_t value, char* buf);

/// 10^n for n in 0..9 (from a table in flash).
uint32_t powerOfTen(uint8_t n);

}  // namespace endo

#endif  // ENDO_CORE_DECIMAL_TEXT_H
