// Robot description files: the default loads as the paper's robot; every kind of bad file is
// rejected with the file, the field and what is wrong.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

#include "endo/host/robot_description.hpp"
#include "endo_like_robot.hpp"

namespace endo::host {
namespace {

std::string defaultText() {
  std::ifstream in(defaultRobotPath());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Replaces the first occurrence of `from` in the default file's text.
std::string edited(const std::string& from, const std::string& to) {
  std::string text = defaultText();
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "test bug: '" << from << "' not in the default file";
  return text.replace(at, from.size(), to);
}

// Expects a DescriptionError whose message names the file and field and matches `what`.
void expectRejected(const std::string& text, const std::string& field, const std::string& what) {
  try {
    parseRobotDescription(text, "variant.toml");
    FAIL() << "accepted a file that should fail on " << field;
  } catch (const DescriptionError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("variant.toml:", 0), 0u) << message;
    EXPECT_NE(message.find(field), std::string::npos)
        << "field '" << field << "' not named in: " << message;
    EXPECT_TRUE(std::regex_search(message, std::regex(what)))
        << "'" << what << "' not in: " << message;
  }
}

// 1-based line of the first occurrence of `needle` in `text` (where a value is written).
int lineOf(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << "test bug: '" << needle << "' not in the text";
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

// As expectRejected, and the message points at the line holding `written`.
void expectRejectedAt(const std::string& text, const std::string& written, const std::string& field,
                      const std::string& what) {
  expectRejected(text, field, what);
  try {
    parseRobotDescription(text, "variant.toml");
  } catch (const DescriptionError& e) {
    const std::string prefix = "variant.toml:" + std::to_string(lineOf(text, written)) + ":";
    EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u)
        << "not at '" << written << "': " << e.what();
  }
}

TEST(Description, DefaultIsThePapersRobot) {
  const RobotDescription robot = loadRobotDescription(defaultRobotPath());
  EXPECT_EQ(robot.segmentCount(), 3);
  EXPECT_EQ(robot.default_mapping, "paper");
  EXPECT_EQ(robot.core.pca9685.i2c_address, 0x40);
  EXPECT_EQ(robot.core.gripper.channel, 12);
  for (int i = 0; i < 3; ++i) {
    const SegmentConfig& s = robot.core.segments[i];
    EXPECT_EQ(s.disc_count, 5);
    EXPECT_EQ(s.tendon_count, 4);
    EXPECT_FLOAT_EQ(s.disc_height_mm, 4.0f);
    EXPECT_DOUBLE_EQ(robot.physics[i].disc_diameter_mm, 15.0);
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(s.tendons[k].servo.channel, 4 * i + k);  // paper: channel = 4 * segment + cardinal
      EXPECT_NEAR(s.tendons[k].angle_rad, k * 3.14159265 / 2, 1e-6);
    }
    EXPECT_TRUE(robot.pulley_radius_derived[i]);
  }
  // The file gives the same robot as the core tests' hand-built one.
  const RobotConfig expected = test::endoLikeRobot();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(robot.core.segments[i].tendons[0].servo.pulley_radius_mm,
                expected.segments[i].tendons[0].servo.pulley_radius_mm, 1e-4);
  }
  EXPECT_DOUBLE_EQ(robot.spineLength_mm(), 150.0);
  double total = 0;
  for (const BomItem& item : robot.bom) total += item.cost;
  EXPECT_NEAR(total, 100.74, 1e-9);  // paper, Table I
}

TEST(Description, LigamentStiffnessHandComputed) {
  // 4 ligaments 2 x 1 mm at r = 5 mm, E = 26 MPa: A = 8 mm^2;
  // I = 4 (2*1/12 + 8*1/12)/2 + 2 * 25 * 4/2 = 4 * 0.41667 + 100 = 101.667 mm^4.
  const RobotDescription robot = loadRobotDescription(defaultRobotPath());
  const BackboneStiffness& b = robot.physics[0].backbone;
  EXPECT_NEAR(b.area_mm2, 8.0, 1e-12);
  EXPECT_NEAR(b.bending_inertia_mm4, 101.6666667, 1e-6);
  EXPECT_NEAR(b.bendingStiffness(), 26.0 * 101.6666667, 1e-4);
  EXPECT_NEAR(b.shear_modulus_mpa, 26.0 / 2.9, 1e-12);
}

TEST(Description, VariantsLoad) {
  // Two segments, six tendons, a central rod, per-tendon calibration, a given pulley radius.
  const std::string text = R"(
name = "variant"
[disc]
count = 8
diameter_mm = 20
height_mm = 3
gap_mm = 5
[backbone]
model = "rod"
rod_diameter_mm = 1.2
youngs_modulus_mpa = 200000
[tendons]
angles_deg = [0, 60, 120, 180, 240, 300]
offset_mm = 8
[[segment]]
max_bend_deg = 120
channels = [0, 1, 2, 3, 4, 5]
pulley_radius_mm = 12
[segment.servo]
zero_deg = [1, 2, 3, 4, 5, 6]
direction = -1
min_angle_deg = 0
[[segment]]
max_bend_deg = 60
channels = [6, 7, 8, 9, 10, 11]
[segment.disc]
count = 4
)";
  const RobotDescription robot = parseRobotDescription(text, "variant.toml");
  EXPECT_EQ(robot.segmentCount(), 2);
  EXPECT_EQ(robot.core.segments[0].tendon_count, 6);
  EXPECT_EQ(robot.core.segments[1].disc_count, 4);
  EXPECT_FLOAT_EQ(robot.core.segments[0].tendons[3].servo.zero_deg, 4.0f);
  EXPECT_EQ(robot.core.segments[0].tendons[3].servo.direction, -1);
  EXPECT_FLOAT_EQ(robot.core.segments[0].tendons[0].servo.pulley_radius_mm, 12.0f);
  EXPECT_FALSE(robot.pulley_radius_derived[0]);
  EXPECT_TRUE(robot.pulley_radius_derived[1]);
  EXPECT_EQ(robot.core.gripper.channel, kNoChannel);
  EXPECT_NEAR(robot.physics[0].backbone.bending_inertia_mm4,
              3.14159265358979 * std::pow(1.2, 4) / 64, 1e-12);
}

TEST(Description, SyntaxErrorNamesLineAndColumn) {
  expectRejected(edited("frame_hz = 50", "frame_hz = = 50"), "syntax error",
                 "variant.toml:[0-9]+:[0-9]+");
}
TEST(Description, UnknownTopLevelFieldIsRejected) {
  expectRejected(edited("mapping = \"paper\"", "mapping = \"paper\"\ncolour = \"blue\""), "colour",
                 "unknown field");
}
TEST(Description, UnknownNestedFieldIsRejected) {
  expectRejected(edited("gap_mm = 6.0", "gap_mm = 6.0\ngap_inches = 0.2"), "disc.gap_inches",
                 "unknown field");
  expectRejected(edited("max_bend_deg = 90\nchannels = [4, 5, 6, 7]",
                        "max_bend_deg = 90\nmax_bend = 3\nchannels = [4, 5, 6, 7]"),
                 "segment[1].max_bend", "unknown field");
}
TEST(Description, MissingRequiredField) {
  expectRejected(edited("name = \"ENDO (3 segments, 4 tendons each)\"", ""), "name", "missing");
  expectRejected(edited("offset_mm = 5.5", ""), "tendons.offset_mm", "missing");
}
TEST(Description, WrongType) {
  expectRejected(edited("height_mm = 4.0", "height_mm = \"4\""), "disc.height_mm",
                 "must be a number");
  expectRejected(edited("count = 5", "count = 5.5"), "disc.count", "must be an integer");
}
TEST(Description, OutOfRange) {
  expectRejected(edited("frame_hz = 50", "frame_hz = 5000"), "pca9685.frame_hz", "must be in");
  expectRejected(edited("oscillator_hz = 25_000_000", "oscillator_hz = 2_000"),
                 "pca9685.oscillator_hz", "must be in");
  expectRejected(edited("direction = 1", "direction = 2"), "servo.direction", "integer in");
  expectRejected(edited("mapping = \"paper\"", "mapping = \"papr\""), "mapping", "must be one of");
}
TEST(Description, SegmentCountLimits) {
  std::string text = defaultText();
  const std::string seg = "[[segment]]\nmax_bend_deg = 90\nchannels = [13, 14, 15, 0]\n";
  std::string seven = text;
  for (int i = 0; i < 4; ++i) seven += seg;
  expectRejected(seven, "segment", "at most 6 segments");
  const size_t first = text.find("[[segment]]");
  const size_t gripper = text.find("[gripper]");
  expectRejected(text.substr(0, first) + text.substr(gripper), "segment", "missing");
}
TEST(Description, TendonCountLimits) {
  expectRejected(edited("angles_deg = [0, 90, 180, 270]", "angles_deg = [0, 180]"),
                 "tendons.angles_deg", "3 to 8 tendons");
  expectRejected(edited("angles_deg = [0, 90, 180, 270]",
                        "angles_deg = [0, 40, 80, 120, 160, 200, 240, 280, 320]"),
                 "tendons.angles_deg", "3 to 8 tendons");
  expectRejected(edited("angles_deg = [0, 90, 180, 270]", "angles_deg = [0, 180, 90, 270]"),
                 "tendons.angles_deg", "increase");
}
TEST(Description, ChannelErrors) {
  expectRejected(edited("channels = [4, 5, 6, 7]", "channels = [4, 5, 6, 3]"),
                 "segment[1].channels", "used twice");
  expectRejected(edited("channels = [4, 5, 6, 7]", "channels = [4, 5, 6]"), "segment[1].channels",
                 "one channel per tendon");
  expectRejected(edited("channels = [4, 5, 6, 7]", "channels = [4, 5, 6, 16]"),
                 "segment[1].channels[3]", "integer in");
  expectRejected(edited("channel = 12", "channel = 11"), "gripper.channel", "already a tendon");
}
TEST(Description, GeometryErrors) {
  // The offset is inherited from [tendons]: reported there, naming the segment.
  expectRejectedAt(edited("offset_mm = 5.5", "offset_mm = 8"), "offset_mm = 8", "tendons.offset_mm",
                   "tendon 0 of segment\\[0\\] at 8 mm lies outside its disc");
  expectRejectedAt(edited("channels = [8, 9, 10, 11]",
                          "channels = [8, 9, 10, 11]\n[segment.disc]\ndiameter_mm = 10"),
                   "offset_mm = 5.5", "tendons.offset_mm", "segment\\[2\\] .*radius 5 mm");
  // Past what the core's integer geometry holds (uint16 micrometres).
  expectRejected(edited("offset_mm = 5.5", "offset_mm = 70"), "tendons.offset_mm",
                 "must be in \\[0.01, 65.535\\]");
  expectRejected(edited("gap_mm = 6.0", "gap_mm = 0"), "disc.gap_mm", "must be in");
}
TEST(Description, ServoConsistency) {
  // Bad [servo] defaults are reported where they are written, not at a segment inheriting them.
  expectRejectedAt(edited("min_pulse_us = 586", "min_pulse_us = 2500"), "min_pulse_us = 2500",
                   "servo.min_pulse_us", "min_pulse_us must be below");
  expectRejectedAt(edited("zero_deg = 0 ", "zero_deg = 200 "), "zero_deg = 200", "servo.zero_deg",
                   "zero_deg must lie");
  expectRejectedAt(edited("direction = 1", "direction = 0"), "direction = 0", "servo.direction",
                   "must be 1 or -1");
  // A segment's own value that breaks a rule with an inherited one: at the segment's line.
  const std::string own = edited("channels = [4, 5, 6, 7]",
                                 "channels = [4, 5, 6, 7]\n[segment.servo]\nmin_pulse_us = 2500");
  expectRejectedAt(own, "min_pulse_us = 2500", "segment[1].servo.min_pulse_us",
                   "min_pulse_us must be below");
  expectRejectedAt(edited("channels = [4, 5, 6, 7]",
                          "channels = [4, 5, 6, 7]\n[segment.servo]\ndirection = [1, 1, 0, 1]"),
                   "direction = [1, 1, 0, 1]", "segment[1].servo.direction", "must be 1 or -1");
  expectRejectedAt(edited("gripper\nmin_pulse_us = 586", "gripper\nmin_pulse_us = 2500"),
                   "min_pulse_us = 2500", "gripper.min_pulse_us", "min_pulse_us must be below");
  expectRejected(edited("channels = [0, 1, 2, 3]",
                        "channels = [0, 1, 2, 3]\n[segment.servo]\nzero_deg = [1, 2]"),
                 "segment[0].servo.zero_deg", "one value per tendon");
}
TEST(Description, BendBeyondAHalfTurnIsRefused) {
  // Past 180 deg the mappings have no answer and eq. (1) would give a zero pulley radius.
  for (const char* bend : {"181", "270", "360"}) {
    const std::string text = edited("max_bend_deg = 90\nchannels = [4",
                                    std::string("max_bend_deg = ") + bend + "\nchannels = [4");
    expectRejectedAt(text, std::string("max_bend_deg = ") + bend, "segment[1].max_bend_deg",
                     "at most 180 deg");
  }
  const RobotDescription half_turn =
      parseRobotDescription(edited("max_bend_deg = 90", "max_bend_deg = 180"), "variant.toml");
  EXPECT_GT(half_turn.core.segments[0].tendons[0].servo.pulley_radius_mm, 0.5f);
}
TEST(Description, UnknownFieldComesBeforeMissing) {
  // A misspelt required field is reported as unknown, not as the required one missing.
  const std::string text =
      edited("max_bend_deg = 90\nchannels = [4", "max_bend = 90\nchannels = [4");
  expectRejectedAt(text, "max_bend = 90", "segment[1].max_bend", "unknown field");
  expectRejectedAt(edited("offset_mm = 5.5", "offset = 5.5"), "offset = 5.5", "tendons.offset",
                   "unknown field");
  expectRejectedAt(edited("youngs_modulus_mpa = 26.0", "youngs_modulus = 26.0"),
                   "youngs_modulus = 26.0", "backbone.youngs_modulus", "unknown field");
  expectRejectedAt(edited("cost = 19.80", "price = 19.80"), "price = 19.80", "bom.items[0].price",
                   "unknown field");
  expectRejectedAt(edited("name = \"ENDO", "nme = \"ENDO"), "nme = ", "nme", "unknown field");
}
TEST(Description, PaperMappingNeedsOneTendonLayout) {
  const std::string six =
      "channels = [8, 9, 10, 11, 13, 14]\n[segment.tendons]\nangles_deg = [0, 60, 120, 180, 240, "
      "300]";
  expectRejectedAt(edited("channels = [8, 9, 10, 11]", six), "mapping = \"paper\"", "mapping",
                   "same tendons in every segment .*segment\\[2\\] 6");
  // The constant-curvature mapping serves any layout.
  std::string text = edited("channels = [8, 9, 10, 11]", six);
  text.replace(text.find("mapping = \"paper\""), 17, "mapping = \"cc\"   ");
  text.replace(text.find("channel = 12"), 12, "channel = 15");
  EXPECT_EQ(parseRobotDescription(text, "variant.toml").core.segments[2].tendon_count, 6);
}
TEST(Description, DirectoryIsNamedAsSuch) {
  try {
    loadRobotDescription(ENDO_SOURCE_DIR "/robots");
    FAIL() << "a directory loaded";
  } catch (const DescriptionError& e) {
    EXPECT_NE(std::string(e.what()).find("/robots: is a directory"), std::string::npos) << e.what();
  }
}
TEST(Description, MissingFile) {
  EXPECT_THROW(loadRobotDescription("/nonexistent/robot.toml"), DescriptionError);
  try {
    loadRobotDescription("/nonexistent/robot.toml");
  } catch (const DescriptionError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.toml: cannot open"),
              std::string::npos);
  }
}

// [model], [segment.model], [tracker]: absent = the uncalibrated defaults; given values land
// in RobotDescription; bad ones are refused with file:line:col and the field.
TEST(Description, ModelCorrectionsDefaultToNone) {
  const RobotDescription d = parseRobotDescription(defaultText(), "endo.toml");
  ASSERT_EQ(d.corrections.size(), 3u);
  for (const SegmentCorrection& c : d.corrections) {
    EXPECT_EQ(c.bending_stiffness_scale, 1.0);
    EXPECT_EQ(c.friction_coefficient, 0.0);
    ASSERT_EQ(c.tendons.size(), 4u);
    for (const TendonCorrection& t : c.tendons) {
      EXPECT_EQ(t.zero_offset_mm, 0.0);
      EXPECT_EQ(t.angle_offset_deg, 0.0);
      EXPECT_EQ(t.radial_offset_mm, 0.0);
    }
  }
  EXPECT_EQ(d.gravity_direction[2], -1.0);
  EXPECT_EQ(d.tracker.marker_offset_mm[2], 0.0);
}
TEST(Description, ModelCorrectionsAreRead) {
  const std::string text =
      edited("max_bend_deg = 90\nchannels = [4, 5, 6, 7]",
             "max_bend_deg = 90\nchannels = [4, 5, 6, 7]\n[segment.model]\n"
             "tendon_zero_offset_mm = [0.1, -0.2, 0.3, 0]\ntendon_angle_offset_deg = 2.5\n"
             "axial_stiffness_scale = 3\n") +
      "\n[model]\ngravity_direction = [1, 0, 0]\nfriction_coefficient = 0.1\n"
      "tendon_compliance_mm_per_N = 0.01\n[tracker]\nbase_position_mm = [10, 20, 30]\n"
      "base_rotation_deg = [0, 0, 90]\nmarker_offset_mm = [0, 0, 12.5]\n";
  const RobotDescription d = parseRobotDescription(text, "variant.toml");
  EXPECT_EQ(d.corrections[1].tendons[1].zero_offset_mm, -0.2);
  EXPECT_EQ(d.corrections[1].tendons[3].angle_offset_deg, 2.5);
  EXPECT_EQ(d.corrections[1].axial_stiffness_scale, 3.0);
  EXPECT_EQ(d.corrections[0].axial_stiffness_scale, 1.0);
  // [model] is every segment's default, also under a segment's own table.
  EXPECT_EQ(d.corrections[1].friction_coefficient, 0.1);
  EXPECT_EQ(d.corrections[2].tendons[0].compliance_mm_per_N, 0.01);
  EXPECT_EQ(d.corrections[0].tendons[0].zero_offset_mm, 0.0);
  EXPECT_EQ(d.gravity_direction[0], 1.0);
  EXPECT_EQ(d.tracker.base_position_mm[1], 20.0);
  EXPECT_EQ(d.tracker.base_rotation_deg[2], 90.0);
  EXPECT_EQ(d.tracker.marker_offset_mm[2], 12.5);
}
TEST(Description, BadModelCorrectionsAreRefused) {
  const std::string seg = "max_bend_deg = 90\nchannels = [4, 5, 6, 7]";
  expectRejected(edited(seg, seg + "\n[segment.model]\ntendon_zero_offset_mm = [1, 2]"),
                 "segment[1].model.tendon_zero_offset_mm",
                 "variant.toml:[0-9]+:[0-9]+: .*one value per tendon");
  expectRejected(edited(seg, seg + "\n[segment.model]\nbending_stiffness_scale = 0"),
                 "segment[1].model.bending_stiffness_scale",
                 "variant.toml:[0-9]+:[0-9]+: .*must be in");
  expectRejected(edited(seg, seg + "\n[segment.model]\ntendon_radial_offset_mm = -6"),
                 "segment[1].model.tendon_radial_offset_mm", "through the axis");
  expectRejected(edited(seg, seg + "\n[segment.model]\nfriction = 0.1"),
                 "segment[1].model.friction", "unknown field");
  expectRejected(defaultText() + "\n[model]\ngravity_direction = [0, 0, 0]\n",
                 "model.gravity_direction", "variant.toml:[0-9]+:[0-9]+: .*zero vector");
  expectRejected(defaultText() + "\n[model]\ngravity_direction = [0, 1]\n",
                 "model.gravity_direction", "needs 3 numbers");
  expectRejected(defaultText() + "\n[model]\ntendon_pretension_N = -1\n",
                 "model.tendon_pretension_N", "must be in");
  expectRejected(defaultText() + "\n[tracker]\nmarker_offset_mm = [0, 0, \"a\"]\n",
                 "tracker.marker_offset_mm[2]", "must be a number");
}

}  // namespace
}  // namespace endo::host
