// Integration: the twin_probe sketch (built with avr-g++) runs in simavr; the test speaks its
// line protocol through the twin's UART queues and checks PCA9685 registers and servo angles.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "endo/twin/twin.hpp"

using namespace endo::twin;

namespace {

std::string probeElf() { return std::string(ENDO_TWIN_SKETCH_DIR) + "/twin_probe/twin_probe.elf"; }

TwinOptions probeOptions() {
  TwinOptions o;
  o.firmware_elf = probeElf();
  return o;  // default robot: kEndoRobot, 13 servos, 586-2441 us, PCA9685 at 0x40, 25 MHz
}

// Sends one line and runs until a full reply line arrives; returns it without "\r\n".
std::string command(Twin& twin, const std::string& line, double max_us = 200000) {
  twin.takeUartOutput();
  twin.writeUart(line + "\n");
  EXPECT_TRUE(twin.runUntilOutput("\n", max_us)) << "no reply to " << line;
  std::string out = twin.takeUartOutput();
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) {
    out.pop_back();
  }
  return out;
}

class TwinProbe : public ::testing::Test {
 protected:
  void SetUp() override {
    twin = std::make_unique<Twin>(probeOptions());
    ASSERT_TRUE(twin->runUntilOutput("ready\r\n", 500000)) << twin->uartOutput();
  }
  std::unique_ptr<Twin> twin;
};

}  // namespace

TEST_F(TwinProbe, BootBannerIsKeptAndPcaIsFound) {
  const std::string banner = twin->takeUartOutput();
  EXPECT_EQ(banner.find("# twin_probe"), 0u) << banner;  // nothing lost at the start
  EXPECT_NE(banner.find("# pca9685 at 0x40: found"), std::string::npos) << banner;
  EXPECT_GT(banner.size(), 64u);  // more than the Serial TX buffer
  // The sketch's init: prescale 121 while asleep, then awake with AI, RESTART done.
  EXPECT_EQ(twin->pca().reg(0xFE), 121);
  EXPECT_EQ(twin->pca().reg(0x00), 0x21);
  EXPECT_FALSE(twin->pca().sleeping());
  EXPECT_EQ(twin->pca().counters().restart_too_early, 0u);
  EXPECT_NEAR(twin->pca().frameRate_hz(), 25e6 / (4096.0 * 122), 1e-9);
}

TEST_F(TwinProbe, SerialRoundTrip) {
  EXPECT_EQ(command(*twin, "echo hello twin"), "ok hello twin");
  EXPECT_EQ(command(*twin, "bogus"), "error: unknown command or missing fields");
  EXPECT_EQ(command(*twin, std::string(60, 'x')), "error: line too long");
}

TEST_F(TwinProbe, OnlyTheConfiguredAddressAnswers) {
  EXPECT_EQ(command(*twin, "probe 0x40"), "ok 0");
  // simavr 1.6 reports a missing device as a data NACK (3), real AVRs as an address NACK (2).
  const std::string missing = command(*twin, "probe 0x41");
  EXPECT_TRUE(missing == "ok 2" || missing == "ok 3") << missing;
  std::printf("probe of a missing address: %s\n", missing.c_str());
  EXPECT_GE(twin->busStats().address_nacks, 1u);
}

TEST_F(TwinProbe, ChannelWriteMovesTheServoAtItsSpeed) {
  // 300 ticks of a 4096-tick frame at prescale 121: 300 * 122 / 25 MHz = 1464 us.
  ASSERT_EQ(command(*twin, "pwm 5 300"), "ok");
  EXPECT_EQ(twin->pca().offCount(5), 300);
  EXPECT_EQ(twin->pca().onCount(5), 0);
  const double pulse_us = 300 * 122 / 25.0;
  // The default robot is kEndoRobot: channel 5 is segment 1's tendon 1, an MG996R at
  // 586-2441 us over 180 deg.
  const endo::ServoConfig servo = endo::twin::defaultTwinRobot().segments[1].tendons[1].servo;
  ASSERT_EQ(servo.channel, 5);
  const double target = (pulse_us - servo.min_pulse_us) /
                        (servo.max_pulse_us - servo.min_pulse_us) * servo.range_deg;  // 85.19 deg
  const ServoSlot* s = twin->servoOnChannel(5);
  ASSERT_NE(s, nullptr);
  twin->runFor_us(50000);  // a frame or two: the servo has the pulse and is on its way
  EXPECT_NEAR(s->servo.target_deg(), target, 1e-6);
  EXPECT_NEAR(s->servo.lastPulse_us(), pulse_us, 1e-6);
  const double a1 = s->servo.angle_deg();
  EXPECT_GT(a1, 0);
  EXPECT_LT(a1, target);
  twin->runFor_us(100000);
  // 100 ms at 352.9 deg/s (one servo step of slack either side).
  EXPECT_NEAR(s->servo.angle_deg() - a1, 35.29, 0.8);
  twin->runFor_us(300000);
  EXPECT_NEAR(s->servo.angle_deg(), target, 1e-6);
  // Other servos got no pulse: full off, they stay where they were.
  EXPECT_DOUBLE_EQ(twin->servoOnChannel(4)->servo.angle_deg(), 0);
  EXPECT_FALSE(twin->servoOnChannel(4)->servo.driven());
}

TEST_F(TwinProbe, BurstAndAllLedAndRegisterReads) {
  ASSERT_EQ(command(*twin, "burst 0 7 250"), "ok");
  for (int ch = 0; ch < 7; ++ch) {
    EXPECT_EQ(twin->pca().offCount(ch), 250) << ch;
  }
  EXPECT_EQ(twin->pca().offCount(7), 0x1000);  // the 8th channel untouched: full off
  EXPECT_EQ(command(*twin, "read 254"), "ok 121");
  EXPECT_EQ(command(*twin, "read 250"), "ok 0");  // ALL_LED reads zero
  ASSERT_EQ(command(*twin, "all 333"), "ok");
  for (int ch = 0; ch < 16; ++ch) {
    EXPECT_EQ(twin->pca().offCount(ch), 333) << ch;
  }
  EXPECT_EQ(command(*twin, "read 16"), "ok 77");  // LED2_OFF_L (0x10) = 333 & 0xFF
}

TEST_F(TwinProbe, OutOfBandPulseIsIgnored) {
  ASSERT_EQ(command(*twin, "pwm 3 300"), "ok");
  twin->runFor_us(1000000);
  const ServoSlot* s = twin->servoOnChannel(3);
  const double held = s->servo.angle_deg();
  ASSERT_GT(held, 80);
  ASSERT_EQ(command(*twin, "pwm 3 40"), "ok");  // 195 us: outside 400..2600 us
  twin->runFor_us(200000);
  EXPECT_DOUBLE_EQ(s->servo.angle_deg(), held);
  EXPECT_GT(s->servo.pulsesIgnored(), 0u);
}

TEST_F(TwinProbe, PrescaleWhileAwakeIsIgnoredAndSoftwareResetWorks) {
  ASSERT_EQ(command(*twin, "write 254 30"), "ok");
  EXPECT_EQ(twin->pca().reg(0xFE), 121);
  EXPECT_EQ(twin->pca().counters().prescale_writes_ignored, 1u);
  ASSERT_EQ(command(*twin, "pwm 1 300"), "ok");
  ASSERT_EQ(command(*twin, "swrst"), "ok");
  EXPECT_EQ(twin->pca().counters().software_resets, 1u);
  EXPECT_EQ(twin->pca().reg(0x00), 0x11);
  EXPECT_EQ(twin->pca().reg(0xFE), 30);
  EXPECT_EQ(twin->pca().offCount(1), 0x1000);
}

TEST_F(TwinProbe, McuResetKeepsBoardState) {
  ASSERT_EQ(command(*twin, "pwm 2 300"), "ok");
  twin->takeUartOutput();
  twin->resetMcu();
  ASSERT_TRUE(twin->runUntilOutput("ready\r\n", 500000));
  EXPECT_EQ(twin->takeUartOutput().find("# twin_probe"), 0u);
  // The sketch re-initialises the PCA9685 but does not touch channel 2.
  EXPECT_EQ(twin->pca().offCount(2), 300);
}

TEST(Twin, BadFirmwarePathIsAClearError) {
  TwinOptions o;
  o.firmware_elf = "/nonexistent/firmware.elf";
  try {
    Twin twin(o);
    FAIL() << "no error";
  } catch (const TwinError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/firmware.elf"), std::string::npos);
  }
}

TEST_F(TwinProbe, EepromSurvivesResetAndCanBeImaged) {
  ASSERT_EQ(command(*twin, "ee 17 201"), "ok");
  EXPECT_EQ(twin->eeprom().at(17), 201);
  twin->resetMcu();
  ASSERT_TRUE(twin->runUntilOutput("ready\r\n", 500000));
  EXPECT_EQ(command(*twin, "ee 17"), "ok 201");
  // An image saved from one twin boots the next (endo-twin --eeprom FILE).
  std::vector<uint8_t> image = twin->eeprom();
  ASSERT_EQ(image.size(), 1024u);
  image[3] = 42;
  Twin second(probeOptions());
  second.setEeprom(image);
  ASSERT_TRUE(second.runUntilOutput("ready\r\n", 500000));
  EXPECT_EQ(command(second, "ee 3"), "ok 42");
  EXPECT_EQ(command(second, "ee 17"), "ok 201");
  EXPECT_THROW(second.setEeprom(std::vector<uint8_t>(2048)), TwinError);
}
