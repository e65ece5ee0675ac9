/**
 * @file calibration.h
 * @brief Per-robot calibration (tendon zeros, servo directions, PCA9685 oscillator) and its
 * record in non-volatile memory, protected by a version and a CRC.
 *
 * The paper names manual tendon zeroing as a main source of error: each servo is jogged until
 * its tendon is just taut and that angle becomes the servo's zero (ServoConfig::zero_deg), kept
 * in 0.01 deg, the protocol's precision.
 *
 * Record layout at a base address (little-endian, so the host can write an image the board
 * reads):
 *
 *     offset  size  field
 *     0       2     magic "EN" (0x45, 0x4E)
 *     2       1     version (kCalibrationVersion)
 *     3       1     n = number of tendon servos
 *     4       4     PCA9685 oscillator, Hz
 *     8       3n    per servo: zero (uint16, 0.01 deg), direction (int8, +1 or -1)
 *     8+3n    2     CRC-16/CCITT-FALSE of bytes 0 .. 8+3n-1
 *
 * Version 1 (firmware 1.0.0) held each zero as an IEEE-754 float (5n bytes per record): such
 * a record reads as "other version", and the robot file's zeros are used until the next save.
 */
#ifndef ENDO_CORE_CALIBRATION_H
#define ENDO_CORE_CALIBRATION_H

#include <stdint.h>

#include "board_config.h"
#include "robot_config.h"

namespace endo {

/// Layout version of the stored record; bump when the layout changes.
const uint8_t kCalibrationVersion = 2;
/// Tendon servos a calibration holds.
const uint8_t kMaxCalibratedServos = kMaxSegments * kMaxTendons;
/// Accepted oscillator range: the PCA9685 datasheet's 25 MHz +-, real chips 23-27 MHz.
const uint32_t kMinOscillator_hz = 20000000UL;
const uint32_t kMaxOscillator_hz = 30000000UL;

/// The calibrated values, for tendon servos in segment order (servo index 4 i + k on ENDO).
struct Calibration {
  uint8_t servo_count;
  uint32_t oscillator_hz;
  uint16_t zero_cdeg[kMaxCalibratedServos];  ///< servo angle of the just-taut tendon, 0.01 deg
  int8_t direction[kMaxCalibratedServos];
};

/// Result of reading or checking a calibration.
enum class CalibrationStatus : uint8_t {
  kOk = 0,
  kAbsent,      ///< no record (erased memory or another program's data)
  kBadVersion,  ///< a record of another layout version
  kBadCrc,      ///< the record is corrupt
  kMismatch,    ///< the record is for a robot with another number of servos
  kOutOfRange,  ///< a value outside the robot's limits
  kTooSmall     ///< the store cannot hold the record
};

/// Byte-addressed non-volatile memory (EEPROM on the board, an array in tests).
class ByteStore {
 public:
  /// Reads the byte at address.
  virtual uint8_t read(uint16_t address) const = 0;
  /// Writes the byte at address (implementations skip unchanged bytes to save wear).
  virtual void write(uint16_t address, uint8_t value) = 0;
  /// Number of bytes.
  virtual uint16_t size() const = 0;

 protected:
  ~ByteStore() {}
};

/// Bytes the record takes for n servos.
inline uint16_t calibrationRecordSize(uint8_t n) { return static_cast<uint16_t>(8u + 3u * n + 2u); }

/// The robot file's values: its zeros, directions and oscillator.
void calibrationDefaults(const BoardConfig& board, Calibration& out);

/// Checks a calibration against the robot (count, zeros within limits, directions, oscillator).
CalibrationStatus checkCalibration(const Calibration& calibration, const BoardConfig& board);

/// Copies a calibration into a robot configuration (zero_deg, direction, oscillator_hz).
void applyCalibration(const Calibration& calibration, RobotConfig& robot);

/**
 * Reads and checks the record at base. On any failure out holds the robot's defaults, so the
 * caller always gets a safe calibration, and the status says what was wrong.
 */
CalibrationStatus loadCalibration(const ByteStore& store, uint16_t base, const BoardConfig& board,
                                  Calibration& out);

/// Writes the record at base (with magic, version and CRC).
CalibrationStatus saveCalibration(ByteStore& store, uint16_t base, const Calibration& calibration);

/// One step of CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF).
uint16_t crc16Update(uint16_t crc, uint8_t byte);

/// Reason text in program memory ("ok", "absent", "bad crc", ...).
const char* calibrationStatusText_P(CalibrationStatus status);

}  // namespace endo

#endif  // ENDO_CORE_CALIBRATION_H
