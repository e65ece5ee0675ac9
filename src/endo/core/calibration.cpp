#include "calibration.h"

#include <string.h>

#include "command_parser.h"
#include "progmem.h"

namespace endo {

namespace {
const uint8_t kMagic0 = 0x45;  // 'E'
const uint8_t kMagic1 = 0x4E;  // 'N'

// Reason texts in CalibrationStatus order, back to back (nthString_P).
const char kStatusTexts[] ENDO_PROGMEM =
    "ok\0absent\0other version\0bad crc\0servo count mismatch\0value out of range\0store too "
    "small";

// Moves n bytes between RAM and the store (to the store when writing), folding each into
// the CRC. One routine for both directions keeps the record layout in one place.
uint16_t transfer(ByteStore& store, uint16_t& address, uint8_t* bytes, uint8_t n, bool writing,
                  uint16_t crc) {
  for (uint8_t i = 0; i < n; ++i, ++address) {
    if (writing) {
      store.write(address, bytes[i]);
    } else {
      bytes[i] = store.read(address);
    }
    crc = crc16Update(crc, bytes[i]);
  }
  return crc;
}

// The record body after the 4-byte header: oscillator, zeros, directions. Integers go as
// their in-memory bytes: AVR and every host we build for are little-endian, which the layout
// in calibration.h specifies.
uint16_t transferBody(ByteStore& store, uint16_t& address, Calibration& c, bool writing,
                      uint16_t crc) {
  const uint8_t n = c.servo_count;
  crc = transfer(store, address, reinterpret_cast<uint8_t*>(&c.oscillator_hz), 4, writing, crc);
  for (uint8_t s = 0; s < n; ++s) {
    crc = transfer(store, address, reinterpret_cast<uint8_t*>(&c.zero_cdeg[s]), 2, writing, crc);
    crc = transfer(store, address, reinterpret_cast<uint8_t*>(&c.direction[s]), 1, writing, crc);
  }
  return crc;
}
}  // namespace

uint16_t crc16Update(uint16_t crc, uint8_t byte) {
  crc = static_cast<uint16_t>(crc ^ (static_cast<uint16_t>(byte) << 8));
  for (uint8_t bit = 0; bit < 8; ++bit) {
    crc = (crc & 0x8000) ? static_cast<uint16_t>((crc << 1) ^ 0x1021)
                         : static_cast<uint16_t>(crc << 1);
  }
  return crc;
}

void calibrationDefaults(const BoardConfig& board, Calibration& out) {
  out = Calibration();
  out.servo_count = board.tendon_servo_count;
  if (out.servo_count > kMaxCalibratedServos) out.servo_count = kMaxCalibratedServos;
  out.oscillator_hz = board.oscillator_hz;
  for (uint8_t s = 0; s < out.servo_count; ++s) {
    out.zero_cdeg[s] = board.servos[s].zero_cdeg;
    out.direction[s] = board.servos[s].direction;
  }
}

CalibrationStatus checkCalibration(const Calibration& calibration, const BoardConfig& board) {
  if (calibration.servo_count != board.tendon_servo_count ||
      calibration.servo_count > kMaxCalibratedServos) {
    return CalibrationStatus::kMismatch;
  }
  if (calibration.oscillator_hz < kMinOscillator_hz ||
      calibration.oscillator_hz > kMaxOscillator_hz) {
    return CalibrationStatus::kOutOfRange;
  }
  for (uint8_t s = 0; s < calibration.servo_count; ++s) {
    const BoardServo& servo = board.servos[s];
    const uint16_t zero = calibration.zero_cdeg[s];
    if (zero < servo.min_cdeg || zero > servo.max_cdeg) return CalibrationStatus::kOutOfRange;
    if (calibration.direction[s] != 1 && calibration.direction[s] != -1) {
      return CalibrationStatus::kOutOfRange;
    }
  }
  return CalibrationStatus::kOk;
}

void applyCalibration(const Calibration& calibration, RobotConfig& robot) {
  robot.pca9685.oscillator_hz = calibration.oscillator_hz;
  uint8_t s = 0;
  for (uint8_t i = 0; i < robot.segment_count; ++i) {
    for (uint8_t k = 0; k < robot.segments[i].tendon_count && s < calibration.servo_count;
         ++k, ++s) {
      robot.segments[i].tendons[k].servo.zero_deg =
          static_cast<float>(calibration.zero_cdeg[s]) / 100.0f;
      robot.segments[i].tendons[k].servo.direction = calibration.direction[s];
    }
  }
}

CalibrationStatus loadCalibration(const ByteStore& store, uint16_t base, const BoardConfig& board,
                                  Calibration& out) {
  calibrationDefaults(board, out);
  const uint8_t n = out.servo_count;
  if (static_cast<uint32_t>(base) + calibrationRecordSize(n) > store.size()) {
    return CalibrationStatus::kTooSmall;
  }
  // Reading never writes: the cast only lets one routine serve both directions.
  ByteStore& source = const_cast<ByteStore&>(store);
  uint16_t address = base;
  uint8_t header[4];
  uint16_t crc = transfer(source, address, header, 4, false, 0xFFFF);
  if (header[0] != kMagic0 || header[1] != kMagic1) return CalibrationStatus::kAbsent;
  if (header[2] != kCalibrationVersion) return CalibrationStatus::kBadVersion;
  if (header[3] != n) return CalibrationStatus::kMismatch;
  // Read over the defaults (same count, zeros past it), which are put back on any failure:
  // no second record on the stack.
  crc = transferBody(source, address, out, false, crc);
  uint8_t stored[2];
  transfer(source, address, stored, 2, false, 0);
  CalibrationStatus status = CalibrationStatus::kBadCrc;
  if (static_cast<uint16_t>(stored[0] | (stored[1] << 8)) == crc) {
    status = checkCalibration(out, board);
  }
  if (status != CalibrationStatus::kOk) calibrationDefaults(board, out);
  return status;
}

CalibrationStatus saveCalibration(ByteStore& store, uint16_t base, const Calibration& calibration) {
  const uint8_t n = calibration.servo_count;
  if (n > kMaxCalibratedServos) return CalibrationStatus::kMismatch;
  if (static_cast<uint32_t>(base) + calibrationRecordSize(n) > store.size()) {
    return CalibrationStatus::kTooSmall;
  }
  // Writing only reads the calibration: the cast lets one routine serve both directions.
  Calibration& source = const_cast<Calibration&>(calibration);
  uint16_t address = base;
  uint8_t header[4] = {kMagic0, kMagic1, kCalibrationVersion, n};
  uint16_t crc = transfer(store, address, header, 4, true, 0xFFFF);
  crc = transferBody(store, address, source, true, crc);
  uint8_t tail[2] = {static_cast<uint8_t>(crc & 0xFF), static_cast<uint8_t>(crc >> 8)};
  transfer(store, address, tail, 2, true, 0);
  return CalibrationStatus::kOk;
}

const char* calibrationStatusText_P(CalibrationStatus status) {
  uint8_t i = static_cast<uint8_t>(status);
  if (i > static_cast<uint8_t>(CalibrationStatus::kTooSmall)) i = 1;  // "absent"
  return nthString_P(kStatusTexts, i);
}

}  // namespace endo
