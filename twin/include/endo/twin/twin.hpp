/**
 * @file twin.hpp
 * @brief The digital twin: an unmodified firmware ELF in simavr (atmega328p, 16 MHz) with a
 * modelled PCA9685 on the TWI bus and modelled servos on its channels.
 *
 * This is the library (twin_core) that both the endo-twin program and the integration tests
 * use. Tests run the firmware for a number of cycles or simulated microseconds, write bytes to
 * its UART, take what it sent, and read the PCA9685 registers and the servo angles.
 *
 * The UART side is a byte queue in each direction: writeUart() queues bytes that are fed to
 * simavr's UART as fast as its receive FIFO accepts them (at the line rate the firmware set);
 * every byte the firmware transmits is kept until takeUartOutput() — nothing is lost while no
 * client listens. The pty and stdio front ends live in pty_bridge.hpp.
 */
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "endo/core/robot_config.h"
#include "endo/twin/pca9685.hpp"
#include "endo/twin/servo.hpp"

struct avr_t;
struct avr_irq_t;

namespace endo::twin {

/// The firmware could not be loaded, crashed, or the twin was misused.
class TwinError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One modelled servo and where it is wired.
struct ServoSlot {
  std::string name;  ///< "s<segment>t<tendon>" or "gripper"
  int segment = -1;  ///< -1 for the gripper
  int tendon = -1;
  uint8_t channel = 0;
  Servo servo;
};

/// Noise on the host -> board line, for soak tests of the link (docs/twin.md, "Line noise").
struct LineNoise {
  double corrupt_per_byte = 0;  ///< chance that a byte arrives with random bits flipped
  double drop_per_line = 0;     ///< chance that a whole line ('\n'-terminated) never arrives
  uint64_t seed = 1;            ///< the noise is reproducible for a seed
  bool enabled() const { return corrupt_per_byte > 0 || drop_per_line > 0; }
};

/// What the line noise did.
struct LineNoiseStats {
  uint64_t bytes = 0;            ///< bytes the host sent
  uint64_t corrupted_bytes = 0;  ///< of those, arrived changed
  uint64_t lines = 0;            ///< complete lines the host sent
  uint64_t dropped_lines = 0;    ///< of those, never arrived
};

/// Everything needed to build a twin.
struct TwinOptions {
  std::string firmware_elf;  ///< path of the firmware ELF (avr-gcc output)
  std::string mcu = "atmega328p";
  uint32_t frequency_hz = 16000000;   ///< the Uno's crystal
  RobotConfig robot{};                ///< channel map, pulse bounds, PCA9685 address/oscillator
  bool have_robot = false;            ///< false: 13 MG996R-like servos on channels 0..12
  double servo_band_margin_us = 100;  ///< see ServoParams::band_margin_us
  double servo_update_us = 1000;      ///< servo integration step (simulated)
  bool log_simavr = false;            ///< pass simavr's own messages to stderr
  LineNoise input_noise{};            ///< noise on the bytes writeUart() feeds the board
};

/// Bus activity counters, for tests and the benchmark.
struct BusStats {
  uint64_t starts = 0;  ///< address bytes sent (START or repeated START)
  uint64_t bytes = 0;   ///< address and data bytes on the bus
  uint64_t stops = 0;
  uint64_t address_nacks = 0;       ///< address bytes nobody acknowledged
  uint64_t last_stop_cycle = 0;     ///< CPU cycle of the latest STOP
  uint64_t last_uart_in_cycle = 0;  ///< cycle at which the latest input byte was fed to the UART
};

/// The simulated board: MCU, PCA9685, servos.
class Twin {
 public:
  /// Loads the ELF and powers the board up. Throws TwinError on a bad file or MCU name.
  explicit Twin(const TwinOptions& options);
  ~Twin();
  Twin(const Twin&) = delete;
  Twin& operator=(const Twin&) = delete;

  /// Runs the MCU for n CPU cycles. Throws TwinError if the firmware crashes or stops.
  void runCycles(uint64_t n);
  /// Runs for a span of simulated time.
  void runFor_us(double us);
  /**
   * Runs until the UART output (not yet taken) contains needle, or max_us of simulated time.
   * @return true when found
   */
  bool runUntilOutput(const std::string& needle, double max_us);
  /// Queues bytes for the firmware's UART receiver.
  void writeUart(const std::string& bytes);
  /// What TwinOptions::input_noise did to the bytes written so far.
  const LineNoiseStats& noiseStats() const { return noise_stats_; }
  /// Bytes still queued for the firmware (not yet accepted by simavr's UART FIFO).
  size_t pendingUartInput() const { return uart_in_.size(); }
  /// Returns and clears everything the firmware transmitted since the last call.
  std::string takeUartOutput();
  /// Everything transmitted and not yet taken (without clearing it).
  const std::string& uartOutput() const { return uart_out_; }
  /// Resets the MCU as the Uno's DTR line does; PCA9685, servos and EEPROM keep their state.
  void resetMcu();

  /// The modelled PCA9685.
  const Pca9685& pca() const { return pca_; }
  /// Every modelled servo (12 tendon servos then the gripper, for the default ENDO).
  const std::vector<ServoSlot>& servos() const { return servos_; }
  /// Servo on a PCA9685 channel, or nullptr.
  const ServoSlot* servoOnChannel(int channel) const;
  /// CPU cycles since power-up.
  uint64_t cycles() const;
  /// Simulated time since power-up, seconds.
  double time_s() const;
  /// Simulated time since power-up, nanoseconds.
  uint64_t time_ns() const;
  /// CPU frequency.
  uint32_t frequency_hz() const { return options_.frequency_hz; }
  /// CPU cycles one UART frame (start, 8 data, stop) takes at the baud rate the firmware set.
  uint64_t uartByteCycles() const;
  /// Bus counters.
  const BusStats& busStats() const { return bus_; }
  /// EEPROM contents (1 KB on the atmega328p).
  std::vector<uint8_t> eeprom() const;
  /// Overwrites EEPROM from offset 0 (e.g. restore a saved image).
  void setEeprom(const std::vector<uint8_t>& data);
  /// The robot configuration the twin was wired from.
  const RobotConfig& robot() const { return options_.robot; }
  /// The options the twin was built with.
  const TwinOptions& options() const { return options_; }

 private:
  friend struct TwinHooks;  // simavr callbacks (C function pointers), in twin.cpp
  void handleTwi(uint32_t value);
  void feedUart();
  void servoTick();
  void buildServos();

  TwinOptions options_;
  avr_t* avr_ = nullptr;
  avr_irq_t* twi_reply_ = nullptr;  ///< our IRQ connected to the TWI's input
  avr_irq_t* uart_in_irq_ = nullptr;
  Pca9685 pca_;
  std::vector<ServoSlot> servos_;
  std::deque<uint8_t> uart_in_;
  std::string noisy_line_;  ///< input_noise: the line being received, held until its '\n'
  uint64_t noise_state_ = 0;
  LineNoiseStats noise_stats_;
  double noiseUniform();
  std::string uart_out_;
  bool uart_xoff_ = false;
  BusStats bus_;
  uint64_t servo_period_cycles_ = 16000;
  uint64_t last_servo_tick_ns_ = 0;
  uint64_t next_frame_ns_ = 0;
};

/// The fallback robot when no description is given: the firmware's default ENDO (kEndoRobot in
/// src/endo/firmware/default_robot.h, generated from robots/endo.toml), 13 servos on 0..12.
RobotConfig defaultTwinRobot();

}  // namespace endo::twin
