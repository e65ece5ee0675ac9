#include "dataset_args.hpp"

#include <CLI/CLI.hpp>
#include <cstdio>

#include "exit_codes.hpp"

namespace endo::tool {

host::calibration::Dataset loadDatasetArg(const std::string& path, const std::string& mapping_path,
                                          const host::RobotDescription& robot) {
  try {
    return mapping_path.empty() ? host::calibration::readDataset(path, robot)
                                : host::calibration::readMappedDataset(path, mapping_path, robot);
  } catch (const host::calibration::DatasetError& e) {
    std::fprintf(stderr, "endo: %s\n", e.what());
    throw CLI::RuntimeError(kExitFailed);
  }
}

host::calibration::RowProgress rowProgress(const std::string& what, bool quiet) {
  if (quiet) return {};
  return [what](size_t done, size_t total) {
    if (done % 100 == 0 || done == total) {
      std::fprintf(stderr, "\r  %s: %zu / %zu rows", what.c_str(), done, total);
      if (done == total) std::fprintf(stderr, "\n");
    }
  };
}

}  // namespace endo::tool
