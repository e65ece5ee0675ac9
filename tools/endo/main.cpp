// endo: the ENDO toolkit's command-line tool. `endo --help` lists the subcommands.
#include <cstdio>
#include <exception>
#include <string>

#include "commands.hpp"
#include "endo/host/robot_description.hpp"

namespace {

int run(int argc, char** argv) {
  CLI::App app{"endo: design, simulate and drive the ENDO continuum robot"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "endo 0.1.0");
  endo::tool::addDesignCommand(app);
  endo::tool::addFkCommand(app);
  endo::tool::addFirmwareConfigCommand(app);
  endo::tool::addWorkspaceCommand(app);
  endo::tool::addSerialCommands(app);
  endo::tool::addEvaluateCommand(app);
  endo::tool::addCalibrateCommand(app);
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
      std::fprintf(stderr, "endo: unknown command '%s' (commands: %s; see endo --help)\n", argv[1], names.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const endo::host::DescriptionError& e) {
    std::fprintf(stderr, "endo: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "endo: error: %s\n", e.what());
    return 1;
  } catch (...) {
    std::fprintf(stderr, "endo: error: unknown exception\n");
    return 1;
  }
}
