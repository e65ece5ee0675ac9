/**
 * @file fixed_point.h
 * @brief Integer arithmetic for the pose path: binary angles, table trigonometry, pulls in
 * micrometres.
 *
 * The Uno's ATmega328P has no FPU: a float multiply costs 166 cycles, sinf 1,661 and atanf
 * 2,823 (bench/avr/FloatCost), so the paper's mapping in float alone took 38,600 of the
 * 32,000 cycles a 2 ms pose may use. The pose path (mapping.h, actuation.h, the controller)
 * therefore computes in integers, on the host exactly as on the board, so the host's
 * prediction of the board's ticks is the board's own arithmetic. Float stays at the edges
 * (robot description, protocol numbers, read-back), where it costs nothing per pose.
 *
 * Units:
 * - BinaryAngle: 65536 per turn (9.6e-5 rad), wraps by unsigned overflow; BinaryAngle32:
 *   2^32 per turn, for arguments that need the finer steps (a gap's share of a bend).
 * - Q15 values: 32768 = 1.0; Q16 values: 65536 = 1.0.
 *
 * Accuracy (tests/core/test_fixed_point.cpp): sinQ16 within 3.5e-5 of sin, the smoothed wave
 * within 7e-5 of atan(4 cos phi) / atan(4); degrees and radians round to the nearest unit.
 */
#ifndef ENDO_CORE_FIXED_POINT_H
#define ENDO_CORE_FIXED_POINT_H

#include <stdint.h>

namespace endo {

/// An angle as a fraction of a turn: 65536 = 2 pi.
typedef uint16_t BinaryAngle;
/// An angle as a fraction of a turn: 2^32 = 2 pi.
typedef uint32_t BinaryAngle32;

/// One quarter turn (pi / 2) in BinaryAngle units.
const uint16_t kQuarterTurn = 16384;
/// Half a turn (pi) in BinaryAngle units.
const uint16_t kHalfTurn = 32768;
/// 1.0 in Q15.
const int32_t kOneQ15 = 32768;
/// 1.0 in Q16.
const int32_t kOneQ16 = 65536;

/// BinaryAngle units per radian (65536 / 2 pi).
const float kBinaryPerRad = 10430.3783505f;

/// x rounded to the nearest integer, halves away from zero (|x| < 2^31).
int32_t roundToInt(float x);

/**
 * Rounds an angle in radians to binary-angle units, without wrapping: |angle_rad| up to
 * 32768 turns. A pose's theta1 wraps (cast the result to BinaryAngle); theta2 does not.
 */
int32_t binaryFromRadians(float angle_rad);

/**
 * Binary-angle units of mantissa / 10^decimals degrees (a typed decimal), rounded, in
 * integers only: the protocol's pose path has no float. False when |degrees| > 1000.
 */
bool binaryFromDegrees(int32_t mantissa, uint8_t decimals, int32_t& out);

/**
 * Centidegrees (0.01 deg) of a signed binary-angle count, rounded to nearest (halves away from
 * zero). A binary step is 0.0055 deg, under half a centidegree: an angle typed with two decimals
 * and rounded to binary comes back exactly as typed. For |angle| below 2^20 (16 turns).
 */
int32_t centidegreesFromBinary(int32_t angle);

/// Radians of a signed binary-angle count.
float radiansFromBinary(int32_t angle);

/// sin in Q16 (-65536..65536), from a 128-step quarter-wave table, linearly interpolated.
int32_t sinQ16(BinaryAngle32 angle);

/// cos in Q16.
inline int32_t cosQ16(BinaryAngle32 angle) { return sinQ16(angle + 0x40000000UL); }

/// BinaryAngle widened to BinaryAngle32.
inline BinaryAngle32 widen(BinaryAngle angle) { return static_cast<BinaryAngle32>(angle) << 16; }

/// A quarter turn in the smoothed wave's phi units.
const uint32_t kWaveQuarter = 65536UL;

/**
 * The paper's smoothed square wave atan(4 cos phi) / atan(4) in Q15, for phi in
 * [0, pi / 2] given in 1/65536ths of a quarter turn (0..kWaveQuarter); from a 257-entry
 * table. It is 32768 (1.0) at phi = 0 and 0 at pi / 2.
 */
int32_t smoothedWaveQ15(uint32_t phi);

/// (a * b) / 2^16 rounded to nearest (halves up); exact whenever the result fits in 32 bits.
int32_t mulShift16(int32_t a, int32_t b);

/// (a * b) / 2^32 rounded to nearest (halves up), for a result below 65536.
uint16_t mulHigh16(uint16_t a, uint32_t b);

}  // namespace endo

#endif  // ENDO_CORE_FIXED_POINT_H
