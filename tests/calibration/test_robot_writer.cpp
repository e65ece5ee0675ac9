// The calibrated robot file: the user's text kept, fitted values written in with comments.
#include <gtest/gtest.h>

#include "endo/host/calibration/robot_writer.hpp"
#include "synthetic.hpp"

namespace endo::host::calibration {
namespace {

std::vector<ParameterEstimate> estimatesFor(const RobotDescription& robot, ShapeModel model,
                                            const std::vector<std::string>& groups) {
  std::vector<ParameterEstimate> out;
  for (const Parameter& p : parameterRegistry(robot, model, groups)) {
    ParameterEstimate e;
    e.parameter = p;
    e.std_error = 0.01;
    out.push_back(e);
  }
  return out;
}

int countOf(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(RobotWriter, WritesFittedValuesAndKeepsTheFile) {
  const std::string original = test::readText(std::string(ENDO_SOURCE_DIR) + "/robots/endo.toml");
  RobotDescription robot = parseRobotDescription(original, "endo.toml");
  ensureCorrections(robot);
  robot.corrections[1].tendons[2].zero_offset_mm = -1.25;
  robot.corrections[0].axial_stiffness_scale = 2.5;
  robot.tracker.base_position_mm[0] = 101.5;
  robot.tracker.base_rotation_deg[2] = -30;
  std::vector<ParameterEstimate> est =
      estimatesFor(robot, ShapeModel::kCosserat, {"zeros", "stiffness", "base", "gravity"});
  est[0].determined = false;
  CalibrationStamp stamp{"lab.csv", "2026-12-18", "cc", 1.5, 2.25};
  const std::string text = writeCalibratedRobotText(original, robot, est, stamp);
  // Every original comment line survives.
  std::istringstream in(original);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '#') {
      EXPECT_NE(text.find(line), std::string::npos) << line;
    }
  }
  // One [segment.model] per segment, in its segment, and one [tracker] and [model].
  EXPECT_EQ(countOf(text, "\n[segment.model]\n"), 3);
  EXPECT_EQ(countOf(text, "\n[tracker]"), 1);
  EXPECT_EQ(countOf(text, "\n[model]"), 1);
  const size_t seg2 = text.find("[[segment]]", text.find("[[segment]]") + 1);
  const size_t seg3 = text.find("[[segment]]", seg2 + 1);
  const size_t model2 = text.find("[segment.model]", seg2);
  EXPECT_LT(model2, seg3);
  EXPECT_NE(text.find("tendon_zero_offset_mm = [0.0, 0.0, -1.25, 0.0]", model2), std::string::npos);
  EXPECT_NE(text.find("axial_stiffness_scale = 2.5"), std::string::npos);
  EXPECT_NE(text.find("base_position_mm = [101.5, 0.0, 0.0]"), std::string::npos);
  EXPECT_NE(text.find("base_rotation_deg = [0.0, 0.0, -30.0]"), std::string::npos);
  EXPECT_NE(text.find("gravity_direction = [0.0, 0.0, -1.0]"), std::string::npos);
  EXPECT_NE(text.find("# calibrated 2026-12-18 from lab.csv (cc): std error [undetermined, 0.01, "
                      "0.01, 0.01] mm; "
                      "train RMSE 1.50 mm, held-out 2.25 mm"),
            std::string::npos)
      << text;
  // Writing again replaces the values in place instead of adding keys.
  robot.corrections[1].tendons[2].zero_offset_mm = 0.5;
  const std::string again = writeCalibratedRobotText(text, robot, est, stamp);
  EXPECT_EQ(countOf(again, "\ntendon_zero_offset_mm ="), 3);
  EXPECT_NE(again.find("tendon_zero_offset_mm = [0.0, 0.0, 0.5, 0.0]"), std::string::npos);
  EXPECT_EQ(countOf(again, "\n[segment.model]\n"), 3);
  EXPECT_NE(again.find("# before calibration: tendon_zero_offset_mm = [0.0, 0.0, -1.25, 0.0]"),
            std::string::npos);
}

}  // namespace
}  // namespace endo::host::calibration
