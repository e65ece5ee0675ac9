/**
 * @file pca9685.h
 * @brief Driver for the NXP PCA9685 16-channel 12-bit PWM controller over Wire.
 *
 * Our own, small and explicit (no Adafruit dependency):
 * - begin() reports a missing board instead of pretending;
 * - the prescaler comes from a calibratable oscillator frequency (datasheet: 25 MHz nominal,
 *   real chips run 23-27 MHz, which moves every servo pulse by up to 8 %);
 * - the prescaler is written with the datasheet's sleep / write / wake / 500 us / restart
 *   sequence, with register auto-increment on;
 * - multi-channel writes go in bursts of at most 7 channels: Wire's buffer is 32 bytes and a
 *   burst is 1 register byte + 4 bytes per channel;
 * - every call returns false on an I2C error (lastError() holds Wire's code); with Wire's
 *   timeout enabled in begin(), a stuck bus cannot hang the sketch.
 */
#ifndef ENDO_FIRMWARE_PCA9685_H
#define ENDO_FIRMWARE_PCA9685_H

#include <Arduino.h>
#include <Wire.h>

#include "../core/controller.h"

namespace endo {

/// PCA9685 on an I2C bus; also the Controller's ServoBus.
class Pca9685 : public ServoBus {
 public:
  static const uint8_t kDefaultAddress = 0x40;
  static const uint32_t kNominalOscillator_hz = 25000000UL;
  /// Most channels one burst carries (Wire's 32-byte buffer).
  static const uint8_t kMaxBurstChannels = 7;

  // Registers and MODE1 bits (datasheet section 7.3).
  static const uint8_t kRegMode1 = 0x00;
  static const uint8_t kRegMode2 = 0x01;
  static const uint8_t kRegLed0OnL = 0x06;
  static const uint8_t kRegAllLedOnL = 0xFA;
  static const uint8_t kRegAllLedOffH = 0xFD;
  static const uint8_t kRegPrescale = 0xFE;
  static const uint8_t kMode1Restart = 0x80;
  static const uint8_t kMode1AutoIncrement = 0x20;
  static const uint8_t kMode1Sleep = 0x10;
  static const uint8_t kMode1AllCall = 0x01;
  static const uint8_t kFullBit = 0x10;  ///< bit 4 of LEDn_ON_H / LEDn_OFF_H: full on / off

  /**
   * @param address 7-bit I2C address (0x40 with no jumpers)
   * @param wire    the bus (Wire on the Uno)
   */
  explicit Pca9685(uint8_t address = kDefaultAddress, TwoWire& wire = Wire);

  /**
   * Starts Wire (400 kHz, 25 ms timeout), checks that the board answers, switches every
   * output off and sets the prescaler for frame_hz (whole hertz, integer arithmetic;
   * setPwmFrequency() takes a fractional rate).
   * @return false when no device acknowledged at the address, or on any bus error
   */
  bool begin(uint32_t oscillator_hz = kNominalOscillator_hz, uint16_t frame_hz = 50);

  /// True when a device acknowledges at the address.
  bool isConnected();

  /// Oscillator frequency used for prescale and pulse conversions (calibration value).
  void setOscillatorFrequency(uint32_t oscillator_hz) { oscillator_hz_ = oscillator_hz; }
  uint32_t oscillatorFrequency() const { return oscillator_hz_; }

  /// Sets the PWM frame rate via the prescaler computed from the oscillator frequency.
  bool setPwmFrequency(float frame_hz);

  /// Writes PRESCALE (3..255) with the sleep / wake / restart sequence.
  bool setPrescale(uint8_t prescale) override;

  /// Prescale last written (0 before the first write).
  uint8_t prescale() const { return prescale_; }

  /// Reads PRESCALE back from the chip.
  bool readPrescale(uint8_t& prescale);

  /// Enters low-power sleep (oscillator off, outputs stop).
  bool sleep();

  /// Leaves sleep and restarts the PWM channels where they were.
  bool wakeup();

  /**
   * Raw channel write: the output goes high at tick on and low at tick off (0..4095).
   * on = 4096 is full on, off = 4096 full off (full off wins).
   */
  bool setPwm(uint8_t channel, uint16_t on, uint16_t off);

  /// Pulse of ticks on-time (from tick 0); 0 switches the channel fully off.
  bool setTicks(uint8_t channel, uint16_t ticks);

  /// Pulse width in microseconds (converted with the oscillator frequency and prescale).
  bool setPulse_us(uint8_t channel, float pulse_us);

  /// Switches one channel fully off.
  bool setFullOff(uint8_t channel);

  /// Switches every channel fully off in one write.
  bool allOff() override;

  /// Writes count consecutive channels' on-times, in bursts of at most 7 channels.
  bool writeTicks(uint8_t first_channel, const uint16_t* ticks, uint8_t count) override;

  /// Reads one register.
  bool readRegister(uint8_t reg, uint8_t& value);

  /// Writes one register.
  bool writeRegister(uint8_t reg, uint8_t value);

  /**
   * Writes count bytes to consecutive registers from first_reg in one transaction (the chip
   * must have auto-increment on, MODE1 bit 5), exactly as given: no clamping or masking.
   * @param count at most 31 (Wire's 32-byte buffer holds the register address too)
   */
  bool writeRegisters(uint8_t first_reg, const uint8_t* data, uint8_t count);

  /// Wire's status code of the last failed transfer (2: address NACK, 3: data NACK, 5: timeout;
  /// simavr answers a missing device with 3).
  uint8_t lastError() const { return last_error_; }

 private:
  bool finish();

  TwoWire& wire_;
  uint32_t oscillator_hz_;
  uint8_t address_;
  uint8_t prescale_;
  uint8_t last_error_;
};

}  // namespace endo

#endif  // ENDO_FIRMWARE_PCA9685_H
