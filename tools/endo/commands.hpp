/**
 * @file commands.hpp
 * @brief The `endo` tool's subcommands: each file in tools/endo adds one with addXCommand().
 */
#pragma once

#include <CLI/CLI.hpp>

#include "exit_codes.hpp"

namespace endo::tool {

void addDesignCommand(CLI::App& app);
void addFkCommand(CLI::App& app);
void addFirmwareConfigCommand(CLI::App& app);
void addWorkspaceCommand(CLI::App& app);
void addSerialCommands(CLI::App& app);    // connect, send, run (cmd_serial.cpp)
void addEvaluateCommand(CLI::App& app);   // cmd_evaluate.cpp
void addCalibrateCommand(CLI::App& app);  // cmd_calibrate.cpp
void addPredictCommand(CLI::App& app);    // cmd_predict.cpp
void addIkCommand(CLI::App& app);         // cmd_ik.cpp
void addPathCommand(CLI::App& app);       // cmd_path.cpp
void addMergeCommand(CLI::App& app);      // cmd_merge.cpp
void addRecordCommand(CLI::App& app);     // cmd_record.cpp
void addServeCommand(CLI::App& app);      // cmd_serve.cpp

}  // namespace endo::tool
