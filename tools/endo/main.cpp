// endo: the ENDO toolkit's command-line tool. `endo --help` lists the subcommands and the
// exit codes (exit_codes.hpp) every one of them uses.
#include <cstdio>
#include <exception>
#include <string>

#include "commands.hpp"
#include "endo/host/robot_description.hpp"

namespace {

using namespace endo::tool;

// A usage error, named with the command it came from: "endo: fk: --theta2: ...".
int usageFailure(CLI::App& app, const char* what) {
  std::string command;
  for (const CLI::App* sub : app.get_subcommands()) command = " " + sub->get_name();
  std::fprintf(stderr, "endo:%s%s %s (see endo%s --help)\n", command.c_str(),
               command.empty() ? "" : ":", what, command.c_str());
  return kExitUsage;
}

// CLI11's own parse errors (unknown option, a value not in a set, a missing argument) get the
// tool's prefix and the usage exit code; --help, --version and a command's own exit code
// (CLI::RuntimeError) pass through CLI11's handling.
int parseFailure(CLI::App& app, const CLI::ParseError& e) {
  const std::string name = e.get_name();
  if (name == "CallForHelp" || name == "CallForAllHelp" || name == "CallForVersion" ||
      name == "RuntimeError") {
    return app.exit(e);
  }
  return usageFailure(app, e.what());
}

int run(int argc, char** argv) {
  CLI::App app{"endo: design, simulate and drive the ENDO continuum robot"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("endo ") + ENDO_VERSION);
  app.footer(exitCodeTable());
  addDesignCommand(app);
  addFkCommand(app);
  addFirmwareConfigCommand(app);
  addWorkspaceCommand(app);
  addSerialCommands(app);
  addEvaluateCommand(app);
  addCalibrateCommand(app);
  addPredictCommand(app);
  addIkCommand(app);
  addPathCommand(app);
  addMergeCommand(app);
  addRecordCommand(app);
  addServeCommand(app);
  // A first word that is neither an option nor a command: say so plainly (CLI11 would only
  // report that a subcommand is required).
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const CLI::App* sub : app.get_subcommands({})) {
      known |= sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::fprintf(stderr, "endo: unknown command '%s' (commands: %s; see endo --help)\n", argv[1],
                   names.c_str());
      return kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return parseFailure(app, e);
  } catch (const UsageError& e) {
    return usageFailure(app, e.what());
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const endo::host::DescriptionError& e) {
    std::fprintf(stderr, "endo: %s\n", e.what());
    return kExitRobotFile;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "endo: %s\n", e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "endo: error: %s\n", e.what());
    return kExitFailed;
  } catch (...) {
    std::fprintf(stderr, "endo: error: unknown exception\n");
    return kExitFailed;
  }
}
