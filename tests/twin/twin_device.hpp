// The fixture of the tests that drive `endo` against `endo-twin`: the real SerialControl
// firmware in simavr behind a pty link in a fresh folder, stopped (SIGTERM) at the end.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "firmware_image.hpp"

namespace endo::twin::test {

inline const std::string kEndo = std::string(ENDO_BINARY_DIR) + "/endo";
inline const std::string kTwin = std::string(ENDO_BINARY_DIR) + "/endo-twin";

/// Runs a shell command; returns its exit status (or -1 when it did not exit normally).
inline int shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Rows of a CSV file, header first, fields split at commas.
inline std::vector<std::vector<std::string>> readCsv(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

/// Index of a named column in a header row (a test failure when absent).
inline int column(const std::vector<std::string>& header, const std::string& name) {
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return static_cast<int>(i);
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

/// The whole text of a file ("" when it cannot be read).
inline std::string fileText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// endo-twin with the SerialControl firmware behind `dir/tty`; `dir` is removed afterwards.
class TwinDeviceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!exists(firmwareElf())) GTEST_SKIP() << "SerialControl firmware not built in this tree";
    ASSERT_TRUE(exists(kEndo) && exists(kTwin)) << "build endo and endo-twin first";
    char tmpl[] = "/tmp/endo-devws-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir = tmpl;
    link = dir + "/tty";
    pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const std::string log = dir + "/twin.log";
      if (!std::freopen(log.c_str(), "w", stderr)) _exit(126);
      execl(kTwin.c_str(), kTwin.c_str(), firmwareElf().c_str(), "--pty-link", link.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    for (int i = 0; i < 200 && !exists(link); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_TRUE(exists(link)) << "endo-twin did not create " << link;
  }

  void TearDown() override {
    stopTwin();
    // ENDO_KEEP_TEST_DIR=1 keeps the folder (recordings, logs) for a look after a failure.
    const char* keep = std::getenv("ENDO_KEEP_TEST_DIR");
    if (keep && *keep) {
      std::fprintf(stderr, "kept %s\n", dir.c_str());
      return;
    }
    if (!dir.empty()) shell("rm -rf '" + dir + "'");
  }

  /// Stops the twin now (a device that goes away).
  void stopTwin() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      waitpid(pid, nullptr, 0);
      pid = -1;
    }
  }

  std::string dir, link;
  pid_t pid = -1;
};

}  // namespace endo::twin::test
