// endo-twin-bench: CPU cycles from the last byte of a command line to the last I2C STOP it
// causes (the bus counts as quiet after --settle-us without a STOP), and the sustained command
// rate at the firmware's baud rate (each line sent when the previous reply arrived), measured
// in the twin. A firmware that writes the PCA9685 on its own frame schedule (SerialControl:
// every 20 ms during a move) shows the wait for that frame in the cycles.
//
// simavr 1.6 clocks TWI at 1 us per bit whatever TWBR says, so the I2C part of the measured
// cycles is not the real bus's. The report therefore gives the bytes on the bus and what they
// take at 400 kHz, and a hardware estimate: measured cycles with the bus bits re-timed from
// simavr's 1 us to 400 kHz's 2.5 us.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <vector>

#include "endo/host/protocol_client.hpp"
#include "endo/host/robot_description.hpp"
#include "endo/twin/twin.hpp"

namespace {

struct Sample {
  uint64_t cycles = 0;  ///< last byte received -> last STOP
  uint64_t bytes = 0;
  uint64_t stops = 0;
  std::string reply;
};

// Runs until a final reply line (ok / error) arrives; returns it, or "" after max_us.
std::string runUntilReply(endo::twin::Twin& twin, std::string& text, double max_us) {
  const double end_s = twin.time_s() + max_us * 1e-6;
  while (twin.time_s() < end_s) {
    twin.runFor_us(20);
    text += twin.takeUartOutput();
    for (size_t nl; (nl = text.find('\n')) != std::string::npos;) {
      std::string line = text.substr(0, nl);
      text.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (endo::host::classifyReplyLine(line) != endo::host::ReplyLineKind::kOther) {
        return line;
      }
    }
  }
  return "";
}

Sample measure(endo::twin::Twin& twin, const std::string& line, double settle_us) {
  const endo::twin::BusStats before = twin.busStats();
  twin.writeUart(line + "\n");
  std::string text;
  Sample s;
  s.reply = runUntilReply(twin, text, 2e6);
  // The firmware may write the PCA9685 after replying: wait until the bus has been quiet
  // for settle_us.
  uint64_t last_stops = twin.busStats().stops;
  for (;;) {
    twin.runFor_us(settle_us);
    if (twin.busStats().stops == last_stops) break;
    last_stops = twin.busStats().stops;
  }
  const endo::twin::BusStats& after = twin.busStats();
  const uint64_t received = after.last_uart_in_cycle + twin.uartByteCycles();
  s.bytes = after.bytes - before.bytes;
  s.stops = after.stops - before.stops;
  s.cycles = s.stops > 0 && after.last_stop_cycle > received ? after.last_stop_cycle - received : 0;
  return s;
}

}  // namespace

/// The program; main() turns anything that escapes into a message and exit code 1.
static int run(int argc, char** argv) {
  CLI::App app{"endo-twin-bench: command -> last I2C STOP, in CPU cycles, in the twin"};
  endo::twin::TwinOptions opt;
  std::vector<std::string> lines;
  std::string robot_path, boot_text = "ready";
  bool builtin = false;
  int repeat = 20;
  double settle_us = 2000, boot_s = 3;
  app.add_option("firmware", opt.firmware_elf, "firmware ELF")->required();
  app.add_option("--line", lines, "command line to measure (repeatable)")->required();
  app.add_option("--repeat", repeat, "times each line is sent (stats and the rate)")
      ->check(CLI::PositiveNumber);
  app.add_option("--boot-text", boot_text, "boot is over when the output contains this");
  app.add_option("--boot-s", boot_s, "longest boot, simulated seconds");
  app.add_option("--settle-us", settle_us, "bus quiet time that ends a measurement");
  app.add_option("--robot", robot_path, "robot description");
  app.add_flag("--builtin-robot", builtin, "13 default servos instead of a description");
  CLI11_PARSE(app, argc, argv);
  if (!builtin) {
    opt.robot = endo::host::loadRobotDescription(robot_path.empty() ? endo::host::defaultRobotPath()
                                                                    : robot_path)
                    .core;
    opt.have_robot = true;
  }
  endo::twin::Twin twin(opt);
  if (!twin.runUntilOutput(boot_text, boot_s * 1e6)) {
    std::fprintf(stderr, "endo-twin-bench: no '%s' within %.1f s of boot\n", boot_text.c_str(),
                 boot_s);
    return 1;
  }
  twin.runFor_us(50000);
  twin.takeUartOutput();
  const double f = twin.frequency_hz();
  std::printf("%-28s %10s %10s %8s %6s %6s %10s %10s %9s\n", "line", "cycles_med", "cycles_max",
              "cpu_us", "i2c_B", "stops", "i2c400_us", "hw_est_us", "rate_hz");
  for (const std::string& line : lines) {
    std::vector<uint64_t> cycles;
    Sample s;
    const double t0 = twin.time_s();
    for (int i = 0; i < repeat; ++i) {
      s = measure(twin, line, settle_us);
      if (s.reply.empty()) {
        std::fprintf(stderr, "endo-twin-bench: no reply to '%s'\n", line.c_str());
        return 1;
      }
      cycles.push_back(s.cycles);
    }
    // Sustained rate: the same line again and again, each sent as soon as the previous
    // reply's final line arrived (what a host streaming at the firmware's baud rate gets).
    const double r0 = twin.time_s();
    for (int i = 0; i < repeat; ++i) {
      twin.writeUart(line + "\n");
      std::string text;
      if (runUntilReply(twin, text, 2e6).empty()) {
        std::fprintf(stderr, "endo-twin-bench: no reply to '%s'\n", line.c_str());
        return 1;
      }
    }
    const double per_s = (twin.time_s() - r0) / repeat;
    (void)t0;
    std::sort(cycles.begin(), cycles.end());
    const uint64_t med = cycles[cycles.size() / 2];
    const double bits = 9.0 * s.bytes + 2.0 * s.stops;  // 9 bits a byte, START and STOP
    const double sim_bus_us = bits * 1.0;               // simavr: 1 us per bit
    const double real_bus_us = bits / 0.4;              // 400 kHz
    const double cpu_us = med / f * 1e6;
    std::printf("%-28s %10llu %10llu %8.1f %6llu %6llu %10.1f %10.1f %9.1f   %s\n",
                line.substr(0, 28).c_str(), static_cast<unsigned long long>(med),
                static_cast<unsigned long long>(cycles.back()), cpu_us,
                static_cast<unsigned long long>(s.bytes), static_cast<unsigned long long>(s.stops),
                real_bus_us, cpu_us - sim_bus_us + real_bus_us, per_s > 0 ? 1.0 / per_s : 0.0,
                s.reply.c_str());
  }
  return 0;
}

// Errors thrown anywhere in run() end here: one message, exit code 1.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", "endo-twin-bench", e.what());
  } catch (...) {
    std::fprintf(stderr, "%s: unknown error\n", "endo-twin-bench");
  }
  return 1;
}
