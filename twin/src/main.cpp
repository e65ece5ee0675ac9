// endo-twin: the ENDO digital twin. Runs a firmware ELF, unmodified, in simavr with a modelled
// PCA9685 and servos, its UART on a pty (or stdin/stdout). See docs/twin.md.
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <thread>

#include "endo/host/robot_description.hpp"
#include "endo/twin/pty_bridge.hpp"
#include "endo/twin/telemetry.hpp"
#include "endo/twin/twin.hpp"

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

std::vector<uint8_t> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
}

}  // namespace

/// The command line: simulation options and what to do around the simulation.
struct Args {
  endo::twin::TwinOptions opt;
  std::string robot_path, pty_link, stream_path, stream_format = "jsonl", eeprom_path;
  bool stdio = false, realtime = false, reset_on_connect = false, pulls = false, tip = false;
  bool builtin_robot = false, stats = false;
  double speed = 0;  ///< --time-scale: simulated seconds per wall-clock second, 0: no pacing
  double duration_s = 0, interval_ms = 20, linger_s = 1.0;
};

static void addOptions(CLI::App& app, Args& a) {
  app.add_option("firmware", a.opt.firmware_elf, "firmware ELF for the atmega328p")->required();
  app.add_option("--robot", a.robot_path, "robot description (TOML); default robots/endo.toml");
  app.add_flag(
      "--builtin-robot", a.builtin_robot,
      "no file: the firmware's default ENDO (kEndoRobot, generated from robots/endo.toml)");
  app.add_option("--pty-link", a.pty_link, "also make this symlink to the pty (a fixed name)");
  app.add_flag("--stdio", a.stdio, "UART on stdin/stdout instead of a pty");
  app.add_flag("--realtime", a.realtime, "lock simulated time to wall-clock time");
  app.add_option("--time-scale", a.speed,
                 "simulated seconds per wall-clock second (0: as fast as possible)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--duration", a.duration_s, "stop after this much simulated time, s (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--linger", a.linger_s, "--stdio: keep running this long (simulated s) after EOF")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--reset-on-connect", a.reset_on_connect,
               "reset the MCU when a client opens the pty, as the Uno's DTR line does");
  app.add_option("--stream", a.stream_path, "write servo angles to FILE ('-' for stdout)");
  app.add_option("--stream-format", a.stream_format, "jsonl or csv")
      ->check(CLI::IsMember({"jsonl", "csv"}));
  app.add_option("--stream-interval-ms", a.interval_ms, "simulated ms between rows")
      ->check(CLI::PositiveNumber);
  app.add_flag("--stream-pulls", a.pulls, "add tendon displacements");
  app.add_flag("--stream-tip", a.tip, "add the constant-curvature tip position");
  app.add_option("--eeprom", a.eeprom_path, "load EEPROM from FILE if it exists, save it at exit");
  app.add_option("--clock-hz", a.opt.frequency_hz, "CPU clock, Hz")->default_val(16000000);
  app.add_option("--noise-corrupt", a.opt.input_noise.corrupt_per_byte,
                 "line noise: chance that a byte from the host arrives with bits flipped")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--noise-drop", a.opt.input_noise.drop_per_line,
                 "line noise: chance that a whole line from the host never arrives")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--noise-seed", a.opt.input_noise.seed, "line noise: seed (runs replay exactly)");
  app.add_flag("--stats", a.stats, "print simulation speed (and the line noise) at exit");
  app.add_flag("--verbose", a.opt.log_simavr, "show simavr's own messages");
}

/// Where the servo stream goes (nullptr: nowhere) and how it is written.
struct Stream {
  std::FILE* file = nullptr;
  endo::twin::StreamOptions options;
};

/// Runs the simulation until a signal, --duration, or the end of stdin plus --linger: pumps
/// the UART bridge, resets on a pty connection if asked, writes stream rows, paces time.
/// Returns the wall-clock start, for --stats.
static std::chrono::steady_clock::time_point simulate(endo::twin::Twin& twin, const Args& a,
                                                      endo::twin::PtyBridge* pty,
                                                      endo::twin::StdioBridge* io,
                                                      const Stream& stream) {
  const uint64_t chunk = a.opt.frequency_hz / 1000;  // 1 ms of simulated time per step
  const auto wall0 = std::chrono::steady_clock::now();
  double next_sample_s = 0;
  double eof_at_s = -1;
  unsigned seen_connections = 0;
  while (!g_stop) {
    twin.runCycles(chunk);
    const double t = twin.time_s();
    if (pty) {
      pty->pump(twin);
      if (pty->connections() != seen_connections) {
        seen_connections = pty->connections();
        if (a.opt.log_simavr) {
          std::fprintf(stderr, "endo-twin: client connected at %.3f s (simulated)\n", t);
        }
        if (a.reset_on_connect) {
          twin.resetMcu();
        }
      }
    } else if (!io->pump(twin) && eof_at_s < 0) {
      eof_at_s = t;
    }
    if (stream.file && t >= next_sample_s) {
      std::fputs(endo::twin::streamRow(twin, stream.options).c_str(), stream.file);
      next_sample_s += a.interval_ms / 1000.0;
    }
    if ((a.duration_s > 0 && t >= a.duration_s) || (eof_at_s >= 0 && t >= eof_at_s + a.linger_s)) {
      break;
    }
    if (a.speed > 0) {
      std::this_thread::sleep_until(wall0 + std::chrono::duration<double>(t / a.speed));
    }
  }
  return wall0;
}

/// The program; main() turns anything that escapes into a message and exit code 1.
static int run(int argc, char** argv) {
  CLI::App app{"endo-twin: the ENDO firmware in simavr with a modelled PCA9685 and servos"};
  Args a;
  addOptions(app, a);
  CLI11_PARSE(app, argc, argv);
  if (a.realtime) {
    a.speed = 1.0;
  }
  if (a.stdio && a.stream_path == "-") {
    std::fprintf(stderr, "endo-twin: --stdio uses stdout for the UART; stream to a file\n");
    return 2;
  }
  if (!a.builtin_robot) {
    const std::string path = a.robot_path.empty() ? endo::host::defaultRobotPath() : a.robot_path;
    a.opt.robot = endo::host::loadRobotDescription(path).core;
    a.opt.have_robot = true;
    std::fprintf(stderr, "endo-twin: robot %s\n", path.c_str());
  }
  endo::twin::Twin twin(a.opt);
  if (!a.eeprom_path.empty() && access(a.eeprom_path.c_str(), R_OK) == 0) {
    twin.setEeprom(readFile(a.eeprom_path));
  }
  std::unique_ptr<endo::twin::PtyBridge> pty;
  std::unique_ptr<endo::twin::StdioBridge> io;
  if (a.stdio) {
    io = std::make_unique<endo::twin::StdioBridge>();
  } else {
    pty = std::make_unique<endo::twin::PtyBridge>(a.pty_link);
    std::fprintf(stderr, "endo-twin: UART on %s%s%s\n", pty->path().c_str(),
                 a.pty_link.empty() ? "" : " linked as ", a.pty_link.c_str());
  }
  Stream stream;
  stream.options.format = a.stream_format == "csv" ? endo::twin::StreamFormat::kCsv
                                                   : endo::twin::StreamFormat::kJsonLines;
  stream.options.pulls = a.pulls;
  stream.options.tip = a.tip;
  if (!a.stream_path.empty()) {
    stream.file = a.stream_path == "-" ? stdout : std::fopen(a.stream_path.c_str(), "w");
    if (!stream.file) {
      std::fprintf(stderr, "endo-twin: cannot write %s\n", a.stream_path.c_str());
      return 2;
    }
    std::fputs(endo::twin::streamHeader(twin, stream.options).c_str(), stream.file);
  }
  signal(SIGINT, onSignal);
  signal(SIGTERM, onSignal);
  signal(SIGPIPE, SIG_IGN);

  const auto wall0 = simulate(twin, a, pty.get(), io.get(), stream);
  if (io) {
    io->pump(twin);
  }
  if (stream.file) {
    std::fflush(stream.file);
    if (stream.file != stdout) {
      std::fclose(stream.file);
    }
  }
  if (!a.eeprom_path.empty()) {
    const std::vector<uint8_t> ee = twin.eeprom();
    std::ofstream(a.eeprom_path, std::ios::binary)
        .write(reinterpret_cast<const char*>(ee.data()), static_cast<std::streamsize>(ee.size()));
  }
  if (a.stats) {
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    std::fprintf(stderr,
                 "endo-twin: %.3f s simulated in %.3f s wall: %.1f simulated MHz, %.2fx real "
                 "time; %llu I2C bytes, %llu STOPs\n",
                 twin.time_s(), wall_s, twin.cycles() / wall_s / 1e6, twin.time_s() / wall_s,
                 static_cast<unsigned long long>(twin.busStats().bytes),
                 static_cast<unsigned long long>(twin.busStats().stops));
    if (a.opt.input_noise.enabled()) {
      const endo::twin::LineNoiseStats& n = twin.noiseStats();
      std::fprintf(stderr,
                   "endo-twin: line noise: %llu of %llu bytes corrupted, %llu of %llu lines "
                   "dropped\n",
                   static_cast<unsigned long long>(n.corrupted_bytes),
                   static_cast<unsigned long long>(n.bytes),
                   static_cast<unsigned long long>(n.dropped_lines),
                   static_cast<unsigned long long>(n.lines));
    }
  }
  return 0;
}

// Errors thrown anywhere in run() end here: one message, exit code 1.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", "endo-twin", e.what());
  } catch (...) {
    std::fprintf(stderr, "%s: unknown error\n", "endo-twin");
  }
  return 1;
}
