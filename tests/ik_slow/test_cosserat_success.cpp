// Cosserat IK success on a sample of the Cosserat-reachable workspace of the default ENDO
// (gravity on), in both command spaces (CTest label slow: 0.3-6 s per cold solve). Every
// answer is checked independently by solving the rod again on its servo commands. The bars
// are today's measured rates (docs/ik.md), below issue 13's 99.5 %: a regression fails.
#include "../ik/cosserat_success.hpp"

namespace endo::host::ik {
namespace {

using testing::cosseratSuccess;
using testing::cosseratTargets;

const RobotDescription& endo() {
  static const RobotDescription robot = loadRobotDescription(defaultRobotPath());
  return robot;
}

TEST(CosseratIkSuccess, ConfigurationThroughThePaperMapping) {
  const auto targets = cosseratTargets(endo(), Mapping::kPaper, 8, 0, 5);
  const auto count = cosseratSuccess(endo(), CosseratCommand::kConfiguration, Mapping::kPaper,
                                     targets, "cosserat configuration, paper mapping");
  EXPECT_GE(count.solved, count.targets - 1);  // measured 7 of 8
}

TEST(CosseratIkSuccess, ConfigurationThroughTheCcMapping) {
  const auto targets = cosseratTargets(endo(), Mapping::kConstantCurvature, 8, 0, 6);
  const auto count =
      cosseratSuccess(endo(), CosseratCommand::kConfiguration, Mapping::kConstantCurvature, targets,
                      "cosserat configuration, cc mapping");
  EXPECT_GE(count.solved, count.targets - 1);  // measured 8 of 8
}

TEST(CosseratIkSuccess, TendonDisplacements) {
  const auto targets = cosseratTargets(endo(), Mapping::kConstantCurvature, 8, 0, 7);
  const auto count =
      cosseratSuccess(endo(), CosseratCommand::kDisplacements, Mapping::kConstantCurvature, targets,
                      "cosserat displacements");
  EXPECT_GE(count.solved, count.targets / 2);  // measured 4 of 8
}

}  // namespace
}  // namespace endo::host::ik
