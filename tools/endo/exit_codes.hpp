/**
 * @file exit_codes.hpp
 * @brief The `endo` tool's exit codes: one table for every command.
 *
 * Every command exits with one of these, and `endo --help` and the README print the same
 * table (exitCodeTable()). A new command picks from this list rather than inventing a code.
 */
#pragma once

#include <stdexcept>

#include "endo/host/protocol_client.hpp"

namespace endo::tool {

/// Exit codes shared by every `endo` command.
enum ExitCode : int {
  kExitOk = 0,  ///< the command did what was asked
  /// A failure after the command started: the robot answered `error: ...` or replied out of
  /// protocol, a model did not converge, a result was not finite, a file could not be written.
  kExitFailed = 1,
  kExitRobotFile = 2,     ///< the robot description file cannot be read or is invalid
  kExitDisconnected = 3,  ///< the serial device hung up (or an I/O error on it)
  kExitTimeout = 4,       ///< no reply, or an incomplete one, within the timeout
  kExitPortOpen = 5,      ///< the serial port could not be opened
  kExitUsage = 64,        ///< bad command line: unknown option, wrong count, value out of range
};

/// The table above as text, for `endo --help` (one line per code).
const char* exitCodeTable();

/// A command-line value the command refuses (exit kExitUsage, message prefixed by `endo:`).
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Exit code of a link failure: 3 disconnected or I/O, 4 silent or timeout, 5 open, 1 an
/// `error:` reply (protocol_client.hpp).
using host::exitCodeFor;

}  // namespace endo::tool
