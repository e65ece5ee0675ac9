// `endo path --device` against `endo-twin` running the real SerialControl firmware: the path's
// poses streamed at the rate, none refused, every servo target read back equal (within a
// PCA9685 tick) to what the host predicts for the pose sent, and the timing logged per pose.
// The 1,000-point run at 50 Hz (issue 13's figure) is DISABLED_ here and run by the CTest
// `twin_path_1000_points` (label slow).
#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "twin_device.hpp"

namespace {

using endo::twin::test::column;
using endo::twin::test::fileText;
using endo::twin::test::kEndo;
using endo::twin::test::readCsv;
using endo::twin::test::shell;

class PathDevice : public endo::twin::test::TwinDeviceTest {
 protected:
  int path(const std::string& args) {
    return shell(kEndo + " path " + args + " --out " + dir + "/path --device " + link + " > " +
                 dir + "/out.txt 2> " + dir + "/err.txt");
  }
  /// The number printed after `what` in the report ("late   3 (...").
  long figure(const std::string& what) {
    const std::string out = fileText(dir + "/out.txt");
    std::smatch m;
    if (!std::regex_search(out, m, std::regex(what + " +([0-9]+)"))) {
      ADD_FAILURE() << "no '" << what << "' in\n" << out;
      return -1;
    }
    return std::stol(m[1]);
  }

  /// Streams the circle of `points` points at 50 Hz and checks the device log.
  void streamCircle(long points, double max_late_fraction) {
    const double duration_s = static_cast<double>(points - 1) / 50.0;
    ASSERT_EQ(path("--circle 0 0 125 25 --duration " + std::to_string(duration_s) + " --rate 50"),
              0)
        << fileText(dir + "/err.txt") << fileText(dir + "/out.txt");
    const auto log = readCsv(dir + "/path/device.csv");
    ASSERT_EQ(static_cast<long>(log.size()), points + 1);
    const auto& header = log[0];
    long late = 0;
    long read_back = 0;
    for (size_t r = 1; r < log.size(); ++r) {
      EXPECT_EQ(log[r][column(header, "status")], "ok") << "pose " << r - 1;
      late += log[r][column(header, "late")] == "1";
      read_back += !log[r][column(header, "readback_channel")].empty();
    }
    // Read-backs go where the time before the next slot allows: 72 of 101 at a load of 8,
    // 38 at 10; a tenth is the floor below which the check would say little.
    EXPECT_GE(read_back, points / 10);
    EXPECT_EQ(figure("streamed"), points);
    EXPECT_EQ(figure("dropped"), 0);
    EXPECT_EQ(figure("late"), late);
    EXPECT_LE(late, static_cast<long>(max_late_fraction * static_cast<double>(points)))
        << fileText(dir + "/out.txt");
    // Every pose's read-back target is the host's prediction (the command exits 1 otherwise).
    EXPECT_NE(fileText(dir + "/out.txt")
                  .find("read-back targets     " + std::to_string(read_back) + " checked"),
              std::string::npos)
        << fileText(dir + "/out.txt");
    EXPECT_NE(fileText(dir + "/out.txt").find(" poses), 0 off the host's prediction"),
              std::string::npos);
    EXPECT_NE(fileText(dir + "/out.txt").find("final servos          12 read back, 0 off"),
              std::string::npos);
    std::printf("%s", fileText(dir + "/out.txt").c_str());
  }
};

}  // namespace

TEST_F(PathDevice, ShortCircleIsStreamedAndReadBackAsPredicted) {
  // 101 points (2 s). On a shared machine the twin (a simulated MCU, CPU-bound) and the host
  // are descheduled for whole slots (a load of 10 on 2 cores gave 10-30 of 101 late):
  // lateness is counted and logged here, not bounded; zero is the slow run's figure.
  streamCircle(101, 1.0);
}

TEST_F(PathDevice, DISABLED_ThousandPointsAt50HzWithoutALateOrDroppedPose) {
  streamCircle(1000, 0.0);
}

TEST_F(PathDevice, TendonCommandsCannotBeStreamed) {
  EXPECT_EQ(path("--line 20 0 130 -20 10 120 --duration 1 --model cosserat --command tendons"), 64);
  EXPECT_NE(fileText(dir + "/err.txt").find("no command for tendon displacements"),
            std::string::npos)
      << fileText(dir + "/err.txt");
}

TEST_F(PathDevice, AMissingPortExitsFive) {
  EXPECT_EQ(shell(kEndo + " path --line 20 0 130 -20 10 120 --duration 1 --out " + dir +
                  "/path --device " + dir + "/no-such-port > /dev/null 2>&1"),
            5);
}
