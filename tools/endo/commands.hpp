/**
 * @file commands.hpp
 * @brief The `endo` tool's subcommands: each file in tools/endo adds one with addXCommand().
 */
#pragma once

#include <CLI/CLI.hpp>

#include "endo/host/protocol_client.hpp"

namespace endo::tool {

void addDesignCommand(CLI::App& app);
void addFkCommand(CLI::App& app);
void addFirmwareConfigCommand(CLI::App& app);
void addWorkspaceCommand(CLI::App& app);
void addSerialCommands(CLI::App& app);  // connect, send, run (cmd_serial.cpp)

/// Exit code of a serial failure: 3 disconnected, 4 silent or timeout, 5 open
/// (protocol_client.hpp).
using host::exitCodeFor;

}  // namespace endo::tool
