#include "pca9685.h"

#include "../core/actuation.h"

namespace endo {

Pca9685::Pca9685(uint8_t address, TwoWire& wire)
    : wire_(wire),
      oscillator_hz_(kNominalOscillator_hz),
      address_(address),
      prescale_(0),
      last_error_(0) {}

bool Pca9685::finish() {
  const uint8_t result = wire_.endTransmission();
  if (result != 0) {
    last_error_ = result;
    return false;
  }
  return true;
}

bool Pca9685::begin(uint32_t oscillator_hz, uint16_t frame_hz) {
  wire_.begin();
  wire_.setClock(400000UL);  // the PCA9685 supports Fast-mode (and Fm+)
  // A device holding SDA low must not hang the sketch: give up after 25 ms and reset TWI.
  wire_.setWireTimeout(25000UL, true);
  oscillator_hz_ = oscillator_hz;
  if (!isConnected()) return false;
  // Outputs off before anything else: after an Arduino reset the chip keeps its old pulses.
  if (!allOff()) return false;
  return setPrescale(pca9685Prescale_centihz(oscillator_hz_, 100UL * frame_hz));
}

bool Pca9685::isConnected() {
  wire_.beginTransmission(address_);
  return finish();
}

bool Pca9685::setPwmFrequency(float frame_hz) {
  return setPrescale(pca9685Prescale(oscillator_hz_, frame_hz));
}

bool Pca9685::writeRegister(uint8_t reg, uint8_t value) {
  wire_.beginTransmission(address_);
  wire_.write(reg);
  wire_.write(value);
  return finish();
}

bool Pca9685::writeRegisters(uint8_t first_reg, const uint8_t* data, uint8_t count) {
  if (count > 31) return false;
  wire_.beginTransmission(address_);
  wire_.write(first_reg);
  for (uint8_t i = 0; i < count; ++i) wire_.write(data[i]);
  return finish();
}

bool Pca9685::readRegister(uint8_t reg, uint8_t& value) {
  wire_.beginTransmission(address_);
  wire_.write(reg);
  if (!finish()) return false;
  if (wire_.requestFrom(address_, static_cast<uint8_t>(1)) != 1 || !wire_.available()) {
    last_error_ = 4;
    return false;
  }
  value = static_cast<uint8_t>(wire_.read());
  return true;
}

bool Pca9685::setPrescale(uint8_t prescale) {
  if (prescale < 3) prescale = 3;  // the chip ignores smaller values
  uint8_t mode;
  if (!readRegister(kRegMode1, mode)) return false;
  const uint8_t awake =
      static_cast<uint8_t>((mode & ~(kMode1Restart | kMode1Sleep)) | kMode1AutoIncrement);
  // PRESCALE is writable only while the oscillator sleeps (datasheet 7.3.5).
  if (!writeRegister(kRegMode1, static_cast<uint8_t>(awake | kMode1Sleep))) return false;
  if (!writeRegister(kRegPrescale, prescale)) return false;
  if (!writeRegister(kRegMode1, awake)) return false;
  delayMicroseconds(500);  // oscillator start-up, datasheet: at most 500 us
  if (!writeRegister(kRegMode1, static_cast<uint8_t>(awake | kMode1Restart))) return false;
  prescale_ = prescale;
  return true;
}

bool Pca9685::readPrescale(uint8_t& prescale) { return readRegister(kRegPrescale, prescale); }

bool Pca9685::sleep() {
  uint8_t mode;
  if (!readRegister(kRegMode1, mode)) return false;
  return writeRegister(kRegMode1, static_cast<uint8_t>((mode & ~kMode1Restart) | kMode1Sleep));
}

bool Pca9685::wakeup() {
  uint8_t mode;
  if (!readRegister(kRegMode1, mode)) return false;
  const uint8_t awake = static_cast<uint8_t>(mode & ~(kMode1Sleep | kMode1Restart));
  if (!writeRegister(kRegMode1, awake)) return false;
  delayMicroseconds(500);
  // RESTART reads 1 when PWM was running before sleep; writing 1 resumes every channel.
  if (mode & kMode1Restart)
    return writeRegister(kRegMode1, static_cast<uint8_t>(awake | kMode1Restart));
  return true;
}

bool Pca9685::setPwm(uint8_t channel, uint16_t on, uint16_t off) {
  if (channel > 15) return false;
  wire_.beginTransmission(address_);
  wire_.write(static_cast<uint8_t>(kRegLed0OnL + 4 * channel));
  wire_.write(static_cast<uint8_t>(on & 0xFF));
  wire_.write(static_cast<uint8_t>((on >> 8) & 0x1F));
  wire_.write(static_cast<uint8_t>(off & 0xFF));
  wire_.write(static_cast<uint8_t>((off >> 8) & 0x1F));
  return finish();
}

bool Pca9685::setTicks(uint8_t channel, uint16_t ticks) { return writeTicks(channel, &ticks, 1); }

bool Pca9685::setPulse_us(uint8_t channel, float pulse_us) {
  return setTicks(channel, pulseToTicks(pulse_us, oscillator_hz_, prescale_ ? prescale_ : 121));
}

bool Pca9685::setFullOff(uint8_t channel) { return setPwm(channel, 0, 4096); }

bool Pca9685::allOff() { return writeRegister(kRegAllLedOffH, kFullBit); }

bool Pca9685::writeTicks(uint8_t first_channel, const uint16_t* ticks, uint8_t count) {
  if (first_channel > 15 || count > 16 - first_channel) return false;
  bool ok = true;
  while (count > 0) {
    const uint8_t burst = count < kMaxBurstChannels ? count : kMaxBurstChannels;
    wire_.beginTransmission(address_);
    wire_.write(static_cast<uint8_t>(kRegLed0OnL + 4 * first_channel));
    for (uint8_t i = 0; i < burst; ++i) {
      const uint16_t t = ticks[i] > 4095 ? 4095 : ticks[i];
      wire_.write(static_cast<uint8_t>(0));  // ON at tick 0
      wire_.write(static_cast<uint8_t>(0));
      wire_.write(static_cast<uint8_t>(t & 0xFF));
      // 0 ticks means no pulse: full off rather than a 1-tick glitch.
      wire_.write(static_cast<uint8_t>(t == 0 ? kFullBit : (t >> 8)));
    }
    if (!finish()) ok = false;  // keep going: the other bursts may still land
    first_channel = static_cast<uint8_t>(first_channel + burst);
    ticks += burst;
    count = static_cast<uint8_t>(count - burst);
  }
  return ok;
}

}  // namespace endo
