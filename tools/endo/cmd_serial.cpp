// endo connect / send / run: talk to the robot (or the digital twin's pty) over a serial line.
//
// Exit codes: 0 every command answered ok; 1 a command was answered "error: ..." (or, with
// --strict, a reply was corrupted or out of sequence); 3 the device disconnected; 4 no reply /
// incomplete reply within the timeout; 5 the port could not be opened. The conversation is a
// host::ProtocolClient (protocol_client.hpp).
#include <poll.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "endo/host/protocol_client.hpp"

namespace endo::tool {

namespace {

using host::DeviceError;
using host::ProtocolClient;
using host::SerialError;
using host::SerialPort;

struct SerialSettings {
  std::string port;
  int baud = 115200;
  int timeout_ms = 2000;
  int boot_max_ms = 2500;
  int boot_quiet_ms = 300;
  bool no_boot_wait = false;
  bool quiet = false;
  bool strict = false;
};

template <typename Error>
[[noreturn]] void failWith(const Error& e) {
  std::fprintf(stderr, "endo: %s\n", e.what());
  throw CLI::RuntimeError(exitCodeFor(e));
}

void addCommon(CLI::App* cmd, SerialSettings& s) {
  cmd->add_option("port", s.port, "serial port: /dev/ttyACM0, or the twin's pty")->required();
  cmd->add_option("--baud", s.baud, "baud rate")->capture_default_str();
  cmd->add_option("--timeout-ms", s.timeout_ms, "longest wait for each reply line")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--boot-wait-ms", s.boot_max_ms,
                  "after opening, wait at most this long for the board's boot output (an Uno "
                  "resets when its port is opened)")
      ->capture_default_str();
  cmd->add_option("--boot-quiet-ms", s.boot_quiet_ms,
                  "the boot output is over after this much silence")
      ->capture_default_str();
  cmd->add_flag("--no-boot-wait", s.no_boot_wait, "send at once after opening");
  cmd->add_flag("-q,--quiet", s.quiet, "do not echo the boot output to stderr");
  cmd->add_flag("--strict", s.strict,
                "number and checksum every line (#SEQ ...*HH), check every reply, and switch the "
                "firmware's strict mode on for the session (restored at the end)");
}

host::ClientOptions clientOptions(const SerialSettings& s) {
  host::ClientOptions o;
  o.timeout_ms = s.timeout_ms;
  o.strict = s.strict;
  return o;
}

/// Strict mode frames lines itself: a line that brings its own number or checksum is refused.
void checkStrictLine(const SerialSettings& s, const std::string& line) {
  const size_t first = line.find_first_not_of(" \t");
  if (s.strict &&
      (line.find('*') != std::string::npos || (first != std::string::npos && line[first] == '#'))) {
    throw CLI::ValidationError("--strict",
                               "'" + line + "' has its own #SEQ or *HH; --strict adds them");
  }
}

void printReply(const host::Reply& reply) {
  for (const std::string& l : reply.notices) std::fprintf(stderr, "%s\n", l.c_str());
  for (const std::string& l : reply.lines) std::printf("%s\n", l.c_str());
  std::printf("%s\n", reply.final_line.c_str());
  std::fflush(stdout);
}

SerialPort openAndBoot(const SerialSettings& s) {
  SerialPort port = SerialPort::open(s.port, s.baud);
  if (!s.no_boot_wait) {
    for (const std::string& line : port.waitForBoot(s.boot_quiet_ms, s.boot_max_ms)) {
      if (!s.quiet) {
        std::fprintf(stderr, "%s\n", line.c_str());
      }
    }
  }
  return port;
}

/// Sends the lines in order; returns 0, or 1 after the first error reply (or at the end with
/// keep_going).
int sendLines(const SerialSettings& s, const std::vector<std::string>& lines, bool echo,
              bool keep_going) {
  for (const std::string& line : lines) checkStrictLine(s, line);
  try {
    SerialPort port = openAndBoot(s);
    ProtocolClient client(port, clientOptions(s));
    int rc = 0;
    for (const std::string& line : lines) {
      if (echo) {
        std::printf("> %s\n", line.c_str());
      }
      if (line.find_first_not_of(" \t\r") == std::string::npos) {
        continue;  // the firmware ignores blank lines and does not answer them
      }
      const host::Reply reply = client.request(line);
      printReply(reply);
      if (!reply.ok) {
        std::fprintf(stderr, "endo: '%s' rejected: %s\n", line.c_str(),
                     reply.errorReason().c_str());
        rc = kExitFailed;
        if (!keep_going) {
          return rc;
        }
      }
    }
    client.close();
    return rc;
  } catch (const SerialError& e) {
    failWith(e);
  } catch (const DeviceError& e) {
    failWith(e);
  }
}

int console(const SerialSettings& s) {
  try {
    SerialPort port = openAndBoot(s);
    ProtocolClient client(port, clientOptions(s));
    std::fprintf(stderr, "endo: connected to %s at %d baud%s; Ctrl-D to quit\n", s.port.c_str(),
                 s.baud, s.strict ? ", strict (lines numbered and checksummed)" : "");
    std::string pending;
    bool stdin_open = true;
    int drain_ms = 0;
    for (;;) {
      if (stdin_open) {
        pollfd p{STDIN_FILENO, POLLIN, 0};
        if (poll(&p, 1, 0) > 0) {
          char buf[256];
          const ssize_t n = read(STDIN_FILENO, buf, sizeof buf);
          if (n <= 0) {
            stdin_open = false;  // Ctrl-D / end of a piped script: drain replies, then quit
          } else {
            pending.append(buf, static_cast<size_t>(n));
            for (size_t nl; (nl = pending.find('\n')) != std::string::npos;) {
              std::string line = pending.substr(0, nl);
              pending.erase(0, nl + 1);
              if (!line.empty() && line.back() == '\r') line.pop_back();
              if (!s.strict) {
                port.writeLine(line, s.timeout_ms);
              } else if (line.find_first_not_of(" \t") != std::string::npos) {
                // Framed, one at a time: the reply is checked and printed as it came.
                printReply(client.request(line));
              }
            }
          }
        }
      }
      const std::string got = port.readSome(20);
      if (!got.empty()) {
        std::fwrite(got.data(), 1, got.size(), stdout);
        std::fflush(stdout);
        drain_ms = 0;
      } else if (!stdin_open && (drain_ms += 20) >= s.timeout_ms) {
        client.close();
        return 0;
      }
    }
  } catch (const SerialError& e) {
    failWith(e);
  } catch (const DeviceError& e) {
    failWith(e);
  }
}

std::vector<std::string> readScript(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw CLI::FileError::Missing(path);
  }
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;  // blank or comment
    lines.push_back(line);
  }
  return lines;
}

}  // namespace

void addSerialCommands(CLI::App& app) {
  auto settings = std::make_shared<SerialSettings>();

  CLI::App* connect =
      app.add_subcommand("connect", "Interactive serial console to the robot (or the twin's pty)");
  addCommon(connect, *settings);
  connect->callback([settings] {
    const int rc = console(*settings);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });

  auto send_lines = std::make_shared<std::vector<std::string>>();
  CLI::App* send = app.add_subcommand(
      "send", "Send command lines, print the replies; non-zero exit on an error reply");
  addCommon(send, *settings);
  send->add_option("lines", *send_lines, "command lines (quote each)")->required();
  send->callback([settings, send_lines] {
    const int rc = sendLines(*settings, *send_lines, false, false);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });

  auto script = std::make_shared<std::string>();
  auto keep_going = std::make_shared<bool>(false);
  CLI::App* run =
      app.add_subcommand("run", "Send a script's lines one by one, each after the previous reply");
  addCommon(run, *settings);
  run->add_option("script", *script, "file: one command per line, # comments")->required();
  run->add_flag("--keep-going", *keep_going, "continue after an error reply (exit 1 at the end)");
  run->callback([settings, script, keep_going] {
    const int rc = sendLines(*settings, readScript(*script), true, *keep_going);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace endo::tool
