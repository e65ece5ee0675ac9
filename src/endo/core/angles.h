/**
 * @file angles.h
 * @brief pi and the degree/radian factors: the one definition every layer uses.
 *
 * The core is C++11 for avr-g++ too, where double is 32 bits: the float constants are what
 * the firmware's arithmetic uses; the double ones are for the host (and equal the float ones
 * where double is float).
 */
#ifndef ENDO_CORE_ANGLES_H
#define ENDO_CORE_ANGLES_H

namespace endo {

constexpr double kPi = 3.14159265358979323846;  ///< pi
constexpr double kTwoPi = 2.0 * kPi;            ///< one turn, rad
constexpr double kRadPerDeg = kPi / 180.0;      ///< degrees -> radians
constexpr double kDegPerRad = 180.0 / kPi;      ///< radians -> degrees

constexpr float kPiF = 3.14159265358979323846f;         ///< pi as a float
constexpr float kTwoPiF = 6.28318530717958647692f;      ///< one turn as a float, rad
constexpr float kRadPerDegF = 0.0174532925199432958f;   ///< degrees -> radians, float
constexpr float kDegPerRadF = 57.2957795130823208768f;  ///< radians -> degrees, float

}  // namespace endo

#endif  // ENDO_CORE_ANGLES_H
