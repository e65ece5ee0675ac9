// Calibration record: round trip, CRC, version, absent and corrupt memory, range checks.
#include <gtest/gtest.h>

#include <cmath>

#include "helpers.h"

namespace endo {
namespace {

using test::RamStore;

Calibration sample() {
  Calibration c;
  calibrationDefaults(kEndoBoard, c);
  for (uint8_t s = 0; s < c.servo_count; ++s) c.zero_cdeg[s] = static_cast<uint16_t>(150 * s);
  c.direction[3] = -1;
  c.oscillator_hz = 26100000UL;
  return c;
}

TEST(Calibration, DefaultsComeFromTheRobotFile) {
  Calibration c;
  calibrationDefaults(kEndoBoard, c);
  EXPECT_EQ(c.servo_count, 12);
  EXPECT_EQ(c.oscillator_hz, 25000000UL);
  EXPECT_EQ(c.zero_cdeg[5], std::lround(kEndoRobot.segments[1].tendons[1].servo.zero_deg * 100));
  EXPECT_EQ(c.direction[11], 1);
  EXPECT_EQ(checkCalibration(c, kEndoBoard), CalibrationStatus::kOk);
}

TEST(Calibration, RoundTripsThroughTheStore) {
  RamStore store;
  const Calibration c = sample();
  ASSERT_EQ(saveCalibration(store, 16, c), CalibrationStatus::kOk);
  EXPECT_EQ(store.bytes[16], 0x45);
  EXPECT_EQ(store.bytes[17], 0x4E);
  EXPECT_EQ(store.bytes[18], kCalibrationVersion);
  EXPECT_EQ(store.bytes[19], 12);
  EXPECT_EQ(calibrationRecordSize(12), 46);  // 8 + 3 x 12 + 2
  Calibration read;
  ASSERT_EQ(loadCalibration(store, 16, kEndoBoard, read), CalibrationStatus::kOk);
  EXPECT_EQ(read.oscillator_hz, 26100000UL);
  EXPECT_EQ(read.direction[3], -1);
  for (uint8_t s = 0; s < 12; ++s) EXPECT_EQ(read.zero_cdeg[s], c.zero_cdeg[s]);
}

TEST(Calibration, ErasedMemoryIsAbsentAndGivesDefaults) {
  RamStore store;
  Calibration read = sample();
  EXPECT_EQ(loadCalibration(store, 0, kEndoBoard, read), CalibrationStatus::kAbsent);
  EXPECT_EQ(read.zero_cdeg[4], 0);
  EXPECT_EQ(read.oscillator_hz, 25000000UL);
}

TEST(Calibration, EverySingleByteCorruptionIsDetected) {
  RamStore clean;
  ASSERT_EQ(saveCalibration(clean, 0, sample()), CalibrationStatus::kOk);
  for (uint16_t at = 0; at < calibrationRecordSize(12); ++at) {
    RamStore store = clean;
    store.bytes[at] ^= 0x04;
    Calibration read;
    const CalibrationStatus st = loadCalibration(store, 0, kEndoBoard, read);
    EXPECT_NE(st, CalibrationStatus::kOk) << "byte " << at;
    EXPECT_EQ(read.zero_cdeg[1], 0) << "defaults on failure, byte " << at;
  }
}

TEST(Calibration, OtherVersionAndOtherRobotAreRefused) {
  RamStore store;
  ASSERT_EQ(saveCalibration(store, 0, sample()), CalibrationStatus::kOk);
  store.bytes[2] = kCalibrationVersion + 1;
  Calibration read;
  EXPECT_EQ(loadCalibration(store, 0, kEndoBoard, read), CalibrationStatus::kBadVersion);
  BoardConfig two = kEndoBoard;
  two.tendon_servo_count = 8;  // a robot of 2 segments
  ASSERT_EQ(saveCalibration(store, 0, sample()), CalibrationStatus::kOk);
  EXPECT_EQ(loadCalibration(store, 0, two, read), CalibrationStatus::kMismatch);
}

TEST(Calibration, ValuesOutsideTheLimitsAreRefusedEvenWithAGoodCrc) {
  RamStore store;
  Calibration c = sample();
  c.zero_cdeg[2] = static_cast<uint16_t>(kEndoBoard.servos[2].max_cdeg + 1);
  ASSERT_EQ(saveCalibration(store, 0, c), CalibrationStatus::kOk);
  Calibration read;
  EXPECT_EQ(loadCalibration(store, 0, kEndoBoard, read), CalibrationStatus::kOutOfRange);
  c = sample();
  c.zero_cdeg[0] = 36001;  // past every servo's range
  EXPECT_EQ(checkCalibration(c, kEndoBoard), CalibrationStatus::kOutOfRange);
  c = sample();
  c.direction[0] = 0;
  EXPECT_EQ(checkCalibration(c, kEndoBoard), CalibrationStatus::kOutOfRange);
  c = sample();
  c.oscillator_hz = 40000000UL;
  EXPECT_EQ(checkCalibration(c, kEndoBoard), CalibrationStatus::kOutOfRange);
}

TEST(Calibration, AVersion1RecordIsAnotherVersion) {
  // Firmware 1.0.0 wrote version 1 (zeros as floats, 70 bytes for 12 servos): the board says
  // so and starts from the robot file's zeros instead of reading floats as integers.
  RamStore store;
  ASSERT_EQ(saveCalibration(store, 0, sample()), CalibrationStatus::kOk);
  store.bytes[2] = 1;
  Calibration read = sample();
  EXPECT_EQ(loadCalibration(store, 0, kEndoBoard, read), CalibrationStatus::kBadVersion);
  EXPECT_EQ(read.zero_cdeg[3], 0);
}

TEST(Calibration, StoreTooSmall) {
  RamStore store;
  store.bytes.resize(40);
  EXPECT_EQ(saveCalibration(store, 0, sample()), CalibrationStatus::kTooSmall);
}

TEST(Calibration, Crc16CcittFalseCheckValue) {
  // The standard check value of CRC-16/CCITT-FALSE over "123456789" is 0x29B1.
  uint16_t crc = 0xFFFF;
  for (const char* p = "123456789"; *p; ++p) crc = crc16Update(crc, static_cast<uint8_t>(*p));
  EXPECT_EQ(crc, 0x29B1);
}

}  // namespace
}  // namespace endo
