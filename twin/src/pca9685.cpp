// PCA9685 model: see pca9685.hpp for what is modelled and the datasheet rules it follows.
#include "endo/twin/pca9685.hpp"

namespace endo::twin {

using namespace pca9685;

Pca9685::Pca9685(const Pca9685Params& params) : params_(params) { powerOnReset(); }

std::vector<RegisterWrite> Pca9685::writesSince(uint64_t first) const {
  std::vector<RegisterWrite> out;
  for (const RegisterWrite& w : write_log_)
    if (w.index >= first) out.push_back(w);
  return out;
}

void Pca9685::powerOnReset() {
  regs_.fill(0);
  regs_[kMode1] = kSleep | kAllCall;  // 0x11: asleep, answering LED All Call
  regs_[kMode2] = 0x04;               // OUTDRV: totem pole
  regs_[kSubAdr1] = 0xE2;
  regs_[kSubAdr2] = 0xE4;
  regs_[kSubAdr3] = 0xE8;
  regs_[kAllCallAdr] = 0xE0;
  for (int ch = 0; ch < kChannels; ++ch) {
    regs_[kLed0OnL + led(ch, 3)] = kFullBit;  // every channel starts full off
  }
  regs_[kPrescale] = 0x1E;  // 200 Hz with the nominal 25 MHz oscillator
  for (size_t i = 0; i < kLedRegisters; ++i) {
    latched_[i] = regs_[kLed0OnL + i];
  }
  mode_ = Mode::kIdle;
  pointer_ = 0;
  led_written_ = false;
  swrst_armed_ = false;
  restart_hold_ = false;
  wake_ns_ = 0;
}

bool Pca9685::validRegister(uint8_t address) {
  // Registers 0x46..0xF9 are reserved and "will not be acknowledged".
  return address <= kLastLedReg || address >= kAllLedOnL;
}

bool Pca9685::onAddress(uint8_t address_rw, uint64_t /*now_ns*/) {
  const uint8_t address8 = address_rw & 0xFE;
  const bool read = (address_rw & 1) != 0;
  const uint8_t mode1 = regs_[kMode1];
  swrst_armed_ = false;
  if (address8 == 0) {  // general call: only the write form (software reset) is answered
    mode_ = read ? Mode::kIdle : Mode::kGeneralCall;
    return !read;
  }
  const bool match = (address8 == (params_.address7 << 1)) ||
                     ((mode1 & kAllCall) && address8 == (regs_[kAllCallAdr] & 0xFE)) ||
                     ((mode1 & kSub1) && address8 == (regs_[kSubAdr1] & 0xFE)) ||
                     ((mode1 & kSub2) && address8 == (regs_[kSubAdr2] & 0xFE)) ||
                     ((mode1 & kSub3) && address8 == (regs_[kSubAdr3] & 0xFE));
  if (!match) {
    // Another device's transaction (or a repeated START to one): we are no longer addressed.
    mode_ = Mode::kIdle;
    return false;
  }
  mode_ = read ? Mode::kRead : Mode::kPointer;
  return true;
}

bool Pca9685::onWrite(uint8_t data, uint64_t now_ns) {
  switch (mode_) {
    case Mode::kIdle:
    case Mode::kRead:
      return false;
    case Mode::kGeneralCall:
      // SWRST is exactly one data byte 0x06; anything else (or a second byte) is not acked.
      if (data == kSoftwareResetByte && !swrst_armed_) {
        swrst_armed_ = true;
        return true;
      }
      swrst_armed_ = false;
      ++counters_.nacked_bytes;
      return false;
    case Mode::kPointer:
      if (!validRegister(data)) {
        ++counters_.nacked_bytes;
        return false;
      }
      pointer_ = data;
      mode_ = Mode::kWriteData;
      return true;
    case Mode::kWriteData:
      write_log_.push_back({write_count_++, pointer_, data});
      if (write_log_.size() > kWriteLogSize) write_log_.pop_front();
      writeRegister(pointer_, data, now_ns);
      advancePointer();
      if (regs_[kMode2] & kOutputChangeOnAck) {
        latchOutputs();
      }
      return true;
  }
  return false;
}

uint8_t Pca9685::onRead(uint64_t /*now_ns*/) {
  if (mode_ != Mode::kRead) {
    return 0xFF;
  }
  const uint8_t value = reg(pointer_);
  advancePointer();
  return value;
}

void Pca9685::onStop(uint64_t /*now_ns*/) {
  if (mode_ == Mode::kGeneralCall && swrst_armed_) {
    powerOnReset();
    ++counters_.software_resets;
    return;
  }
  if (mode_ != Mode::kIdle) {
    ++counters_.transactions;
  }
  if (led_written_) {
    // OCH = 0: outputs change on STOP. A PWM write followed by STOP also clears RESTART.
    latchOutputs();
    if (regs_[kMode1] & kRestart) {
      regs_[kMode1] &= static_cast<uint8_t>(~kRestart);
      restart_hold_ = false;
    }
  }
  led_written_ = false;
  mode_ = Mode::kIdle;
}

void Pca9685::advancePointer() {
  if (!(regs_[kMode1] & kAutoIncrement)) {
    return;
  }
  if (pointer_ == kLastLedReg || pointer_ == kPrescale || pointer_ == kTestMode) {
    pointer_ = kMode1;  // datasheet: past 69 and past 254 the pointer rolls over to MODE1
  } else {
    ++pointer_;
  }
}

void Pca9685::writeRegister(uint8_t address, uint8_t value, uint64_t now_ns) {
  if (address == kMode1) {
    writeMode1(value, now_ns);
  } else if (address == kMode2) {
    regs_[kMode2] = value & 0x1F;  // bits 7:5 reserved, read 0
  } else if (address <= kAllCallAdr) {
    regs_[address] = value;
  } else if (address <= kLastLedReg) {
    const bool high_byte = ((address - kLed0OnL) & 1) != 0;
    regs_[address] = high_byte ? (value & 0x1F) : value;  // ON_H/OFF_H bits 7:5 reserved
    led_written_ = true;
  } else if (address >= kAllLedOnL && address <= kAllLedOffH) {
    const int byte = address - kAllLedOnL;  // 0 ON_L, 1 ON_H, 2 OFF_L, 3 OFF_H
    const uint8_t v = (byte & 1) ? (value & 0x1F) : value;
    for (int ch = 0; ch < kChannels; ++ch) {
      regs_[kLed0OnL + led(ch, byte)] = v;
    }
    led_written_ = true;
  } else if (address == kPrescale) {
    if (sleeping()) {
      regs_[kPrescale] = value < kMinPrescale ? kMinPrescale : value;
    } else {
      ++counters_.prescale_writes_ignored;
    }
  } else if (address == kTestMode) {
    regs_[kTestMode] = value;
    ++counters_.test_mode_writes;
  }
}

void Pca9685::writeMode1(uint8_t value, uint64_t now_ns) {
  const uint8_t old = regs_[kMode1];
  const bool was_sleeping = (old & kSleep) != 0;
  const bool sleep = (value & kSleep) != 0;
  // EXTCLK is sticky: only a reset clears it. RESTART cannot be set by a write.
  uint8_t next = static_cast<uint8_t>((value & 0x7F) | (old & kExtClk) | (old & kRestart));
  if (!was_sleeping && sleep) {
    // Going to sleep with PWM running: the chip sets RESTART so the channels can be resumed.
    if (!restart_hold_ && anyChannelActive()) {
      next |= kRestart;
    }
  }
  if (was_sleeping && !sleep) {
    wake_ns_ = now_ns;
    restart_hold_ = (next & kRestart) != 0;
  }
  if ((value & kRestart) && (next & kRestart) && !sleep) {
    // Writing 1 to RESTART clears it and restarts the held channels. The datasheet requires
    // SLEEP to have been clear for 500 us first; count the violation, restart anyway.
    if (now_ns < wake_ns_ + kOscillatorStartup_ns) {
      ++counters_.restart_too_early;
    }
    next &= static_cast<uint8_t>(~kRestart);
    restart_hold_ = false;
  }
  regs_[kMode1] = next;
}

void Pca9685::latchOutputs() {
  for (size_t i = 0; i < kLedRegisters; ++i) {
    latched_[i] = regs_[kLed0OnL + i];
  }
}

bool Pca9685::anyChannelActive() const {
  for (int ch = 0; ch < kChannels; ++ch) {
    if (!(latched_[led(ch, 3)] & kFullBit)) {
      return true;
    }
  }
  return false;
}

uint8_t Pca9685::reg(uint8_t address) const {
  if (address >= kAllLedOnL && address <= kAllLedOffH) {
    return 0;  // write-only in effect: "read zero"
  }
  return regs_[address];
}

uint16_t Pca9685::onCount(int ch) const {
  return static_cast<uint16_t>(latched_[led(ch, 0)] | ((latched_[led(ch, 1)] & 0x1F) << 8));
}

uint16_t Pca9685::offCount(int ch) const {
  return static_cast<uint16_t>(latched_[led(ch, 2)] | ((latched_[led(ch, 3)] & 0x1F) << 8));
}

bool Pca9685::outputsRunning(uint64_t now_ns) const {
  return !sleeping() && !restart_hold_ && now_ns >= wake_ns_ + kOscillatorStartup_ns;
}

double Pca9685::frameRate_hz() const {
  return static_cast<double>(params_.oscillator_hz) / (4096.0 * (regs_[kPrescale] + 1.0));
}

PwmOutput Pca9685::output(int ch, uint64_t now_ns) const {
  PwmOutput out;
  const bool invert = (regs_[kMode2] & kInvert) != 0;
  if (ch < 0 || ch >= kChannels || !outputsRunning(now_ns)) {
    out.constant_high = false;  // oscillator stopped: outputs low (sleep turns LEDs off)
    return out;
  }
  out.period_us = framePeriod_us();
  const uint16_t on = onCount(ch);
  const uint16_t off = offCount(ch);
  int high_ticks;
  if (off & 0x1000) {
    high_ticks = 0;  // full off wins over full on
  } else if (on & 0x1000) {
    high_ticks = 4096;
  } else {
    high_ticks = ((off & 0x0FFF) - (on & 0x0FFF) + 4096) % 4096;
  }
  if (invert) {
    high_ticks = 4096 - high_ticks;
  }
  if (high_ticks == 0 || high_ticks == 4096) {
    out.constant_high = high_ticks == 4096;
    return out;
  }
  out.pulsing = true;
  out.high_us = out.period_us * high_ticks / 4096.0;
  return out;
}

}  // namespace endo::twin
