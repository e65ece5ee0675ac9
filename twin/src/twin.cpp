// The digital twin on simavr's C API: see twin.hpp.
#include "endo/twin/twin.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "endo/firmware/default_robot.h"

extern "C" {
#include <simavr/avr_eeprom.h>
#include <simavr/avr_twi.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_io.h>
#include <simavr/sim_irq.h>
}

namespace endo::twin {

namespace {

// atmega328p data-space addresses of the USART0 registers (datasheet, register summary).
constexpr uint16_t kUcsr0a = 0xC0;
constexpr uint16_t kUcsr0b = 0xC1;
constexpr uint16_t kUbrr0l = 0xC4;
constexpr uint16_t kUbrr0h = 0xC5;
constexpr uint8_t kU2x0 = 1 << 1;
constexpr uint8_t kRxen0 = 1 << 4;

bool g_log_simavr = false;

// simavr logs through one global function; keep its chatter ("Loaded ...", UART setup) off
// stdout, which may carry the UART in --stdio mode.
void twinLogger(avr_t* /*avr*/, const int level, const char* format, va_list ap) {
  if (g_log_simavr || level <= LOG_ERROR) {
    std::vfprintf(stderr, format, ap);
  }
}

// The raw run loop would usleep() while the MCU sleeps; the twin paces itself instead.
void noSleep(avr_t* /*avr*/, avr_cycle_count_t /*how_long*/) {}

}  // namespace

/// C callbacks registered with simavr; each forwards to the Twin in param.
struct TwinHooks {
  static void twiOutput(avr_irq_t* /*irq*/, uint32_t value, void* param) {
    static_cast<Twin*>(param)->handleTwi(value);
  }
  static void uartOutput(avr_irq_t* /*irq*/, uint32_t value, void* param) {
    static_cast<Twin*>(param)->uart_out_.push_back(static_cast<char>(value & 0xFF));
  }
  static void uartXon(avr_irq_t* /*irq*/, uint32_t /*value*/, void* param) {
    static_cast<Twin*>(param)->uart_xoff_ = false;
  }
  static void uartXoff(avr_irq_t* /*irq*/, uint32_t /*value*/, void* param) {
    static_cast<Twin*>(param)->uart_xoff_ = true;
  }
  static avr_cycle_count_t servoTick(avr_t* /*avr*/, avr_cycle_count_t when, void* param) {
    Twin* twin = static_cast<Twin*>(param);
    twin->servoTick();
    return when + twin->servo_period_cycles_;
  }
  static avr_cycle_count_t uartFeed(avr_t* /*avr*/, avr_cycle_count_t when, void* param) {
    Twin* twin = static_cast<Twin*>(param);
    twin->feedUart();
    // One byte per frame time at the baud rate the firmware set: the host's bytes arrive as
    // they would on the wire, never faster than the UART can take them.
    return when + twin->uartByteCycles();
  }
};

RobotConfig defaultTwinRobot() {
  // The firmware's own default robot, generated from robots/endo.toml: the twin without a
  // robot file models the servos the firmware drives by default (on the host, ENDO_PROGMEM is
  // empty and the constant is an ordinary one).
  return kEndoRobot;
}

Twin::Twin(const TwinOptions& options) : options_(options) {
  noise_state_ = options_.input_noise.seed;
  if (!options_.have_robot) {
    options_.robot = defaultTwinRobot();
    options_.have_robot = true;
  }
  pca_ = Pca9685(
      Pca9685Params{options_.robot.pca9685.i2c_address, options_.robot.pca9685.oscillator_hz});
  buildServos();

  g_log_simavr = options_.log_simavr;
  avr_global_logger_set(twinLogger);
  if (access(options_.firmware_elf.c_str(), R_OK) != 0) {
    throw TwinError("twin: cannot read firmware '" + options_.firmware_elf +
                    "': " + std::strerror(errno));
  }
  elf_firmware_t firmware;
  std::memset(&firmware, 0, sizeof firmware);
  // elf_read_firmware prints to stdout; keep stdout clean (it may be the UART).
  std::fflush(stdout);
  const int saved_stdout = dup(STDOUT_FILENO);
  dup2(STDERR_FILENO, STDOUT_FILENO);
  const int rc = elf_read_firmware(options_.firmware_elf.c_str(), &firmware);
  std::fflush(stdout);
  dup2(saved_stdout, STDOUT_FILENO);
  close(saved_stdout);
  if (rc != 0) {
    throw TwinError("twin: '" + options_.firmware_elf + "' is not a readable AVR ELF file");
  }
  avr_ = avr_make_mcu_by_name(options_.mcu.c_str());
  if (!avr_) {
    std::free(firmware.flash);
    throw TwinError("twin: simavr does not know the MCU '" + options_.mcu + "'");
  }
  avr_init(avr_);
  // The ELF carries no .mmcu section (plain Arduino build): set the clock ourselves, after
  // avr_init and again after loading (avr_load_firmware copies the ELF's value, 0).
  avr_->frequency = options_.frequency_hz;
  avr_load_firmware(avr_, &firmware);
  avr_->frequency = options_.frequency_hz;
  std::free(firmware.flash);
  std::free(firmware.eeprom);
  avr_->sleep = noSleep;

  // UART: no stdio echo, no poll-sleeping (we run faster than real time).
  uint32_t flags = 0;
  avr_ioctl(avr_, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
  avr_ioctl(avr_, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  avr_irq_t* uart_out = avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT);
  uart_in_irq_ = avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  avr_irq_t* xon = avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON);
  avr_irq_t* xoff = avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF);
  twi_reply_ = avr_io_getirq(avr_, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
  avr_irq_t* twi_out = avr_io_getirq(avr_, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT);
  if (!uart_out || !uart_in_irq_ || !xon || !xoff || !twi_reply_ || !twi_out) {
    throw TwinError("twin: simavr's " + options_.mcu + " lacks a UART0 or TWI peripheral");
  }
  avr_irq_register_notify(uart_out, TwinHooks::uartOutput, this);
  avr_irq_register_notify(xon, TwinHooks::uartXon, this);
  avr_irq_register_notify(xoff, TwinHooks::uartXoff, this);
  avr_irq_register_notify(twi_out, TwinHooks::twiOutput, this);

  servo_period_cycles_ =
      static_cast<uint64_t>(std::llround(options_.servo_update_us * 1e-6 * options_.frequency_hz));
  if (servo_period_cycles_ == 0) {
    servo_period_cycles_ = 1;
  }
  avr_cycle_timer_register(avr_, servo_period_cycles_, TwinHooks::servoTick, this);
  avr_cycle_timer_register(avr_, 1000, TwinHooks::uartFeed, this);
}

Twin::~Twin() {
  if (avr_) {
    avr_terminate(avr_);
    std::free(avr_);
  }
}

void Twin::buildServos() {
  const RobotConfig& robot = options_.robot;
  auto add = [&](const std::string& name, int seg, int tendon, uint8_t channel, double min_us,
                 double max_us, double range_deg, double speed, double initial_deg) {
    if (channel >= pca9685::kChannels) {
      throw TwinError("twin: servo " + name + " on PCA9685 channel " + std::to_string(channel) +
                      " (only 0..15 exist)");
    }
    if (servoOnChannel(channel)) {
      throw TwinError("twin: servo " + name + " shares channel " + std::to_string(channel));
    }
    ServoParams p;
    p.min_pulse_us = min_us;
    p.max_pulse_us = max_us;
    p.range_deg = range_deg;
    p.speed_deg_per_s = speed > 0 ? speed : 352.9;
    p.band_margin_us = options_.servo_band_margin_us;
    p.initial_deg = initial_deg;
    servos_.push_back(ServoSlot{name, seg, tendon, channel, Servo(p)});
  };
  for (int i = 0; i < robot.segment_count; ++i) {
    const SegmentConfig& seg = robot.segments[i];
    for (int k = 0; k < seg.tendon_count; ++k) {
      const ServoConfig& s = seg.tendons[k].servo;
      // At power-up the horn is where calibration left it: the tendon's taut zero.
      add("s" + std::to_string(i) + "t" + std::to_string(k), i, k, s.channel, s.min_pulse_us,
          s.max_pulse_us, s.range_deg, s.speed_deg_per_s, s.zero_deg);
    }
  }
  if (robot.gripper.channel != kNoChannel) {
    const GripperConfig& g = robot.gripper;
    const double speed =
        robot.segment_count > 0 ? robot.segments[0].tendons[0].servo.speed_deg_per_s : 352.9;
    add("gripper", -1, -1, g.channel, g.min_pulse_us, g.max_pulse_us, g.range_deg, speed,
        g.open_deg);
  }
}

const ServoSlot* Twin::servoOnChannel(int channel) const {
  for (const ServoSlot& s : servos_) {
    if (s.channel == channel) {
      return &s;
    }
  }
  return nullptr;
}

uint64_t Twin::cycles() const { return avr_->cycle; }

uint64_t Twin::uartByteCycles() const {
  const uint16_t ubrr =
      static_cast<uint16_t>(avr_->data[kUbrr0l] | (avr_->data[kUbrr0h] & 0x0F) << 8);
  const uint64_t divisor = (avr_->data[kUcsr0a] & kU2x0) ? 8u : 16u;
  return 10 * divisor * (ubrr + 1u);  // start + 8 data + stop bits
}

uint64_t Twin::time_ns() const {
  // cycles * 1e9 / f without overflow for any realistic run (2^64 ns = 584 years).
  const uint64_t c = avr_->cycle;
  const uint64_t f = options_.frequency_hz;
  return (c / f) * 1000000000ull + (c % f) * 1000000000ull / f;
}

double Twin::time_s() const { return static_cast<double>(avr_->cycle) / options_.frequency_hz; }

void Twin::runCycles(uint64_t n) {
  const uint64_t target = avr_->cycle + n;
  while (avr_->cycle < target) {
    const int state = avr_run(avr_);
    if (state == cpu_Done || state == cpu_Crashed) {
      char where[96];
      std::snprintf(where, sizeof where, " at cycle %llu, PC 0x%04x",
                    static_cast<unsigned long long>(avr_->cycle), avr_->pc);
      throw TwinError(std::string("twin: firmware ") +
                      (state == cpu_Done ? "stopped (cli; sleep)" : "crashed") + where);
    }
  }
}

void Twin::runFor_us(double us) {
  runCycles(static_cast<uint64_t>(std::llround(us * 1e-6 * options_.frequency_hz)));
}

bool Twin::runUntilOutput(const std::string& needle, double max_us) {
  const uint64_t end = avr_->cycle + static_cast<uint64_t>(max_us * 1e-6 * options_.frequency_hz);
  const uint64_t step = options_.frequency_hz / 10000;  // check every 100 us
  while (uart_out_.find(needle) == std::string::npos) {
    if (avr_->cycle >= end) {
      return false;
    }
    runCycles(std::min<uint64_t>(step, end - avr_->cycle));
  }
  return true;
}

// splitmix64: a small, seedable generator, so a noisy run replays exactly for its seed.
double Twin::noiseUniform() {
  uint64_t z = (noise_state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);  // [0, 1)
}

void Twin::writeUart(const std::string& bytes) {
  const LineNoise& noise = options_.input_noise;
  if (!noise.enabled()) {
    uart_in_.insert(uart_in_.end(), bytes.begin(), bytes.end());
    return;
  }
  // Whole lines are dropped or passed on at their terminator; bytes are corrupted on the way
  // (a flipped '\n' merges two lines, a byte flipped into '\n' splits one, as on a real wire).
  for (char c : bytes) {
    ++noise_stats_.bytes;
    if (c == '\n') ++noise_stats_.lines;
    if (noiseUniform() < noise.corrupt_per_byte) {
      uint8_t flip = 0;
      while (flip == 0) flip = static_cast<uint8_t>(noiseUniform() * 256);
      c = static_cast<char>(static_cast<uint8_t>(c) ^ flip);
      ++noise_stats_.corrupted_bytes;
    }
    noisy_line_.push_back(c);
    if (c != '\n') continue;
    if (noiseUniform() < noise.drop_per_line) {
      ++noise_stats_.dropped_lines;
    } else {
      uart_in_.insert(uart_in_.end(), noisy_line_.begin(), noisy_line_.end());
    }
    noisy_line_.clear();
  }
}

std::string Twin::takeUartOutput() {
  std::string out;
  out.swap(uart_out_);
  return out;
}

void Twin::feedUart() {
  // Hold bytes while the receiver is off (boot): the client waits for the banner anyway.
  if (uart_in_.empty() || uart_xoff_ || !(avr_->data[kUcsr0b] & kRxen0)) {
    return;
  }
  const uint8_t byte = uart_in_.front();
  uart_in_.pop_front();
  bus_.last_uart_in_cycle = avr_->cycle;
  avr_raise_irq(uart_in_irq_, byte);
}

void Twin::resetMcu() {
  avr_reset(avr_);
  avr_->frequency = options_.frequency_hz;
  uart_in_.clear();
  uart_xoff_ = false;
  // avr_reset clears the cycle timers: re-arm ours.
  avr_cycle_timer_register(avr_, servo_period_cycles_, TwinHooks::servoTick, this);
  avr_cycle_timer_register(avr_, 1000, TwinHooks::uartFeed, this);
}

void Twin::handleTwi(uint32_t value) {
  avr_twi_msg_irq_t msg;
  msg.u.v = value;
  const uint8_t cond = msg.u.twi.msg;
  const uint64_t now = time_ns();
  if (cond & TWI_COND_STOP) {
    ++bus_.stops;
    bus_.last_stop_cycle = avr_->cycle;
    pca_.onStop(now);
    return;
  }
  if (cond & TWI_COND_START) {
    // simavr sends the address byte as a START message and expects the ACK synchronously.
    ++bus_.starts;
    ++bus_.bytes;
    const bool ack = pca_.onAddress(msg.u.twi.addr, now);
    if (!ack) {
      ++bus_.address_nacks;
    }
    avr_raise_irq(twi_reply_, avr_twi_irq_msg(TWI_COND_ACK, msg.u.twi.addr, ack ? 1 : 0));
    return;
  }
  if (cond & TWI_COND_WRITE) {
    ++bus_.bytes;
    const bool ack = pca_.onWrite(msg.u.twi.data, now);
    avr_raise_irq(twi_reply_, avr_twi_irq_msg(TWI_COND_ACK, msg.u.twi.addr, ack ? 1 : 0));
    return;
  }
  if (cond & TWI_COND_READ) {
    ++bus_.bytes;
    const uint8_t data = pca_.onRead(now);
    avr_raise_irq(twi_reply_, avr_twi_irq_msg(TWI_COND_READ, msg.u.twi.addr, data));
  }
}

void Twin::servoTick() {
  const uint64_t now = time_ns();
  if (now >= next_frame_ns_) {
    // A PWM frame starts: every servo gets its channel's pulse (or nothing).
    double period_us = 0;
    for (ServoSlot& slot : servos_) {
      const PwmOutput out = pca_.output(slot.channel, now);
      if (out.pulsing) {
        slot.servo.receivePulse(out.high_us, out.period_us);
        period_us = out.period_us;
      } else {
        slot.servo.noSignal();
      }
    }
    if (period_us <= 0 && pca_.outputsRunning(now)) {
      period_us = pca_.framePeriod_us();
    }
    next_frame_ns_ = now + static_cast<uint64_t>(period_us > 0 ? period_us * 1000 : 1e6);
  }
  const double dt_s = static_cast<double>(now - last_servo_tick_ns_) * 1e-9;
  last_servo_tick_ns_ = now;
  for (ServoSlot& slot : servos_) {
    slot.servo.advance(dt_s);
  }
}

std::vector<uint8_t> Twin::eeprom() const {
  avr_eeprom_desc_t desc{nullptr, 0, avr_->e2end + 1u};
  avr_ioctl(avr_, AVR_IOCTL_EEPROM_GET, &desc);
  if (!desc.ee) {
    return {};
  }
  return std::vector<uint8_t>(desc.ee, desc.ee + desc.size);
}

void Twin::setEeprom(const std::vector<uint8_t>& data) {
  if (data.size() > avr_->e2end + 1u) {
    throw TwinError("twin: EEPROM image of " + std::to_string(data.size()) +
                    " bytes is larger than the MCU's " + std::to_string(avr_->e2end + 1u));
  }
  std::vector<uint8_t> copy(data);
  avr_eeprom_desc_t desc{copy.data(), 0, static_cast<uint32_t>(copy.size())};
  avr_ioctl(avr_, AVR_IOCTL_EEPROM_SET, &desc);
}

}  // namespace endo::twin
