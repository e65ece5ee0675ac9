// Dataset layouts: the toolkit's CSV, mapped CSVs, Motive exports, and bad input of every kind.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "endo/host/calibration/dataset.hpp"
#include "endo/host/calibration/prediction.hpp"
#include "synthetic.hpp"

namespace endo::host::calibration {
namespace {

const RobotDescription& robot() {
  static const RobotDescription r = test::endoRobot();
  return r;
}

std::string pullHeader() {
  std::string h = "time_s";
  for (int s = 0; s < 3; ++s)
    for (int k = 0; k < 4; ++k) h += ",pull_mm_" + std::to_string(s) + "_" + std::to_string(k);
  return h + ",tip_x_mm,tip_y_mm,tip_z_mm";
}

std::string pullRow(double t, double tip_z) {
  char buf[64];
  std::string r;
  std::snprintf(buf, sizeof buf, "%g", t);
  r = buf;
  for (int i = 0; i < 12; ++i) r += i == 0 ? ",2.5" : ",0";
  std::snprintf(buf, sizeof buf, ",1,2,%g", tip_z);
  return r + buf;
}

// The message of the DatasetError the text raises.
std::string errorOf(const std::string& text, bool require_tip = true) {
  try {
    (void)parseDataset(text, "data.csv", robot(), require_tip);
  } catch (const DatasetError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Dataset, ReadsTheToolkitLayout) {
  const std::string text = pullHeader() + ",split,label\n" + pullRow(0, 150) +
                           ",train,a\n# a comment\n\n" + pullRow(0.5, 149) + ",test,b\n";
  const Dataset d = parseDataset(text, "data.csv", robot());
  ASSERT_EQ(d.rows.size(), 2u);
  EXPECT_EQ(d.kind, CommandKind::kDisplacement);
  EXPECT_TRUE(d.has_split);
  EXPECT_EQ(d.rows[1].split, Split::kTest);
  EXPECT_EQ(d.rows[1].label, "b");
  EXPECT_EQ(d.rows[1].line, 5);
  EXPECT_DOUBLE_EQ(d.rows[0].command[0], 2.5);
  EXPECT_DOUBLE_EQ(d.rows[1].tip_mm.z(), 149);
  EXPECT_DOUBLE_EQ(d.rows[1].time_s, 0.5);
}

TEST(Dataset, ReadsPoseAndServoCommandsAndReadBack) {
  const std::string pose =
      "theta1_deg_0,theta2_deg_0,theta1_deg_1,theta2_deg_1,theta1_deg_2,theta2_deg_2,tip_x_mm,tip_"
      "y_mm,tip_z_mm\n"
      "0,30,90,30,180,30,1,2,3\n";
  const Dataset p = parseDataset(pose, "pose.csv", robot());
  EXPECT_EQ(p.kind, CommandKind::kPose);
  EXPECT_FALSE(p.has_time);
  // Poses become the pulls the mapping and servos make.
  const mechanics::TendonValues d = commandDisplacements(robot(), p, p.rows[0]);
  EXPECT_GT(d(0, 0), 1.0);
  std::string servo;
  for (int s = 0; s < 3; ++s)
    for (int k = 0; k < 4; ++k)
      servo += "servo_deg_" + std::to_string(s) + "_" + std::to_string(k) + ",";
  for (int s = 0; s < 3; ++s)
    for (int k = 0; k < 4; ++k)
      servo += "readback_deg_" + std::to_string(s) + "_" + std::to_string(k) + ",";
  servo += "tip_x_mm,tip_y_mm,tip_z_mm\n";
  for (int i = 0; i < 12; ++i) servo += "10,";
  for (int i = 0; i < 12; ++i) servo += i == 0 ? "20," : "10,";
  servo += "0,0,150\n";
  const Dataset s = parseDataset(servo, "servo.csv", robot());
  EXPECT_EQ(s.kind, CommandKind::kServoAngle);
  EXPECT_TRUE(s.has_readback);
  const mechanics::TendonValues ds = commandDisplacements(robot(), s, s.rows[0]);
  // The read-back (20 deg) is what the servo did: it wins over the command (10 deg).
  EXPECT_NEAR(ds(0, 0), 2 * ds(0, 1), 1e-4);
}

TEST(Dataset, BlockSplitIsContiguousAndDeterministic) {
  std::string text = pullHeader() + "\n";
  for (int i = 0; i < 100; ++i) text += pullRow(i, 150) + "\n";
  const Dataset d = parseDataset(text, "data.csv", robot());
  EXPECT_FALSE(d.has_split);
  EXPECT_EQ(d.count(Split::kTest), 20);
  for (int i = 0; i < 100; ++i) {
    const bool test = (i >= 30 && i < 40) || (i >= 80 && i < 90);
    EXPECT_EQ(d.rows[static_cast<size_t>(i)].split, test ? Split::kTest : Split::kTrain) << i;
  }
}

TEST(Dataset, RoundTripsThroughItsOwnFormat) {
  const Dataset d = test::syntheticDataset(robot(), robot(), test::SyntheticSpec{});
  const std::string path = testing::TempDir() + "endo_synthetic.csv";
  writeDataset(d, path);
  const Dataset back = readDataset(path, robot());
  ASSERT_EQ(back.rows.size(), d.rows.size());
  EXPECT_TRUE(back.has_split);
  for (size_t i = 0; i < d.rows.size(); ++i) {
    EXPECT_LT((back.rows[i].tip_mm - d.rows[i].tip_mm).norm(), 1e-6);
    EXPECT_EQ(back.rows[i].split, d.rows[i].split);
    EXPECT_EQ(back.rows[i].label, d.rows[i].label);
  }
}

TEST(Dataset, BadInputNamesFileLineAndColumn) {
  const std::string h = pullHeader();
  // Missing column.
  std::string no_tendon = h;
  no_tendon.replace(no_tendon.find(",pull_mm_1_2"), 12, "");
  EXPECT_NE(errorOf(no_tendon + "\n").find("data.csv:1: missing column 'pull_mm_1_2'"),
            std::string::npos)
      << errorOf(no_tendon + "\n");
  // Non-number: line 3, the field's column.
  std::string bad = pullRow(1, 150);
  bad.replace(bad.rfind(",150"), 4, ",15x");
  const std::string e1 = errorOf(h + "\n" + pullRow(0, 150) + "\n" + bad + "\n");
  EXPECT_NE(e1.find("data.csv:3:"), std::string::npos) << e1;
  EXPECT_NE(e1.find("'15x' is not a number"), std::string::npos) << e1;
  EXPECT_NE(e1.find("tip_z_mm"), std::string::npos) << e1;
  // NaN and infinity.
  std::string nan = pullRow(1, 150);
  nan.replace(nan.rfind(",150"), 4, ",nan");
  EXPECT_NE(errorOf(h + "\n" + nan + "\n").find("not a finite number"), std::string::npos);
  std::string inf = pullRow(1, 150);
  inf.replace(inf.rfind(",150"), 4, ",inf");
  EXPECT_NE(errorOf(h + "\n" + inf + "\n").find("not a finite number"), std::string::npos);
  // Unit mismatch.
  std::string metres = h;
  metres.replace(metres.find("tip_z_mm"), 8, "tip_z_m");
  const std::string e2 = errorOf(metres + "\n");
  EXPECT_NE(e2.find("data.csv:1:"), std::string::npos) << e2;
  EXPECT_NE(e2.find("unit 'm' where the dataset format uses mm"), std::string::npos) << e2;
  std::string radians = "theta1_rad_1,theta2_deg_1\n";
  EXPECT_NE(errorOf(radians).find("unit 'rad'"), std::string::npos) << errorOf(radians);
  // Row count disagreement: too few and too many fields.
  const std::string short_row = pullRow(1, 150).substr(0, pullRow(1, 150).rfind(','));
  const std::string e3 = errorOf(h + "\n" + short_row + "\n");
  EXPECT_NE(e3.find("data.csv:2:"), std::string::npos) << e3;
  EXPECT_NE(e3.find("15 fields where the header has 16"), std::string::npos) << e3;
  EXPECT_NE(errorOf(h + "\n" + pullRow(1, 150) + ",7\n").find("17 fields where the header has 16"),
            std::string::npos);
  // A tendon the robot does not have, a segment too many.
  EXPECT_NE(errorOf(h + ",pull_mm_0_4\n").find("segment 0 of the robot has 4 tendons"),
            std::string::npos);
  EXPECT_NE(errorOf(h + ",pull_mm_3_0\n").find("the robot has 3 segments"), std::string::npos);
  // Two command kinds, no command, no tip, no rows, bad split, time going backwards.
  EXPECT_NE(errorOf(h + ",servo_deg_0_0\n").find("more than one kind of command"),
            std::string::npos);
  EXPECT_NE(errorOf("tip_x_mm,tip_y_mm,tip_z_mm\n1,2,3\n").find("no command columns"),
            std::string::npos);
  std::string no_tip = h.substr(0, h.find(",tip_x_mm"));
  EXPECT_NE(errorOf(no_tip + "\n").find("missing column 'tip_x_mm' (the measured tip)"),
            std::string::npos)
      << errorOf(no_tip + "\n");
  EXPECT_NE(errorOf(h + "\n").find("no data rows"), std::string::npos);
  EXPECT_NE(
      errorOf(h + ",split\n" + pullRow(0, 1) + ",training-set\n").find("not train, val or test"),
      std::string::npos);
  EXPECT_NE(errorOf(h + "\n" + pullRow(1, 150) + "\n" + pullRow(0.5, 150) + "\n")
                .find("time goes backwards"),
            std::string::npos);
  EXPECT_NE(errorOf(h + ",time_s\n").find("appears twice"), std::string::npos);
  // A file with one bad row among good ones gives nothing at all (no partial dataset).
  std::string many = h + "\n";
  for (int i = 0; i < 50; ++i) many += pullRow(i, 150) + "\n";
  many += bad + "\n";
  EXPECT_THROW(parseDataset(many, "data.csv", robot()), DatasetError);
}

TEST(Dataset, ImportsAnotherLayoutThroughAMappingFile) {
  // A lab's own export: semicolons, two lines of preamble, metres, time in ms, tendon lengths
  // measured as "released" (sign -1), segment 2's tendons in reverse order.
  std::string data = "recorded with rig 3\nunits: m, ms\nt_ms;";
  for (int i = 1; i <= 12; ++i) data += "L" + std::to_string(i) + ";";
  data += "px;py;pz;set\n";
  data += "0;";
  for (int i = 1; i <= 12; ++i) data += std::to_string(-0.1 * i) + ";";
  data += "0.001;0.002;0.15;train\n";
  data += "500;";
  for (int i = 1; i <= 12; ++i) data += "0;";
  data += "0.000;0.000;0.149;test\n";
  std::string mapping =
      "[csv]\ndelimiter = \";\"\nskip_lines = 2\n"
      "[time]\ncolumn = \"t_ms\"\nscale = 0.001\n"
      "[command]\nkind = \"displacement\"\n";
  for (int s = 1; s <= 3; ++s)
    for (int k = 1; k <= 4; ++k) {
      const int col = s == 2 ? 4 * (s - 1) + (5 - k) : 4 * (s - 1) + k;
      mapping += "[[command.tendon]]\nsegment = " + std::to_string(s - 1) +
                 "\ntendon = " + std::to_string(k - 1) + "\ncolumn = \"L" + std::to_string(col) +
                 "\"\nsign = -1\n";
    }
  mapping += "[tip]\nx = \"px\"\ny = \"py\"\nz = 16\nscale = 1000\n[split]\ncolumn = \"set\"\n";
  const Dataset d = parseMappedDataset(data, "lab.csv", mapping, "lab.toml", robot());
  ASSERT_EQ(d.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(d.rows[1].time_s, 0.5);
  EXPECT_NEAR(d.rows[0].command[0], 0.1, 1e-12);  // segment 0 tendon 0 = L1, sign -1
  EXPECT_NEAR(d.rows[0].command[4], 0.8, 1e-12);  // segment 1 tendon 0 = L8
  EXPECT_NEAR(d.rows[0].command[7], 0.5, 1e-12);  // segment 1 tendon 3 = L5
  EXPECT_NEAR(d.rows[0].tip_mm.z(), 150, 1e-9);
  EXPECT_EQ(d.rows[1].split, Split::kTest);
  // Mapping errors name the mapping file and the offending key.
  auto mappingError = [&](const std::string& m) {
    try {
      (void)parseMappedDataset(data, "lab.csv", m, "lab.toml", robot());
    } catch (const DatasetError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  std::string wrong_column = mapping;
  wrong_column.replace(wrong_column.find("x = \"px\""), 8, "x = \"qx\"");
  EXPECT_NE(mappingError(wrong_column).find("lab.toml:"), std::string::npos);
  EXPECT_NE(mappingError(wrong_column).find("no column named 'qx'"), std::string::npos)
      << mappingError(wrong_column);
  std::string missing_tendon = mapping;
  missing_tendon.replace(missing_tendon.find("[[command.tendon]]\nsegment = 2\ntendon = 3"), 18,
                         "[unused]");
  EXPECT_NE(mappingError(missing_tendon).find("lab.toml"), std::string::npos)
      << mappingError(missing_tendon);
  EXPECT_NE(mappingError(mapping + "colour = 1\n").find("unknown key"), std::string::npos)
      << mappingError(mapping + "colour = 1\n");
  EXPECT_NE(mappingError("[command]\nkind = \"force\"\n").find("command.kind"), std::string::npos);
  // Data errors name the data file.
  std::string bad_data = data;
  bad_data.replace(bad_data.find("0.149"), 5, "0.1.9");
  try {
    (void)parseMappedDataset(bad_data, "lab.csv", mapping, "lab.toml", robot());
    FAIL() << "no error";
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find("lab.csv:5:41:"), std::string::npos) << e.what();
  }
}

// A Motive 2.x export as the software writes it: metadata line, a blank line, the type, name,
// ID, quantity and axis rows, then frames; a marker occluded in one frame.
const char* kMotive =
    "Format Version,1.23,Take Name,Take 2026-12-18 09.12.44 AM,Take Notes,,Capture Frame "
    "Rate,120.000000,Export "
    "Frame Rate,120.000000,Capture Start Time,2026-12-18 09.12.44.123 AM,Capture Start "
    "Frame,0,Total Frames in "
    "Take,4,Total Exported Frames,4,Rotation Type,Quaternion,Length Units,Meters,Coordinate "
    "Space,Global\n"
    "\n"
    ",,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid "
    "Body,Marker,Marker,Marker\n"
    ",,endo_tip,endo_tip,endo_tip,endo_tip,endo_tip,endo_tip,endo_tip,endo_tip,base:Marker1,base:"
    "Marker1,base:Marker1\n"
    ",,1,1,1,1,1,1,1,1,8,8,8\n"
    ",,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker "
    "Error,Position,Position,Position\n"
    "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z\n"
    "0,0.000000,0.001,0.002,0.003,0.999,0.010000,0.020000,0.150000,0.000120,0.1,0.2,0.3\n"
    "1,0.008333,0.001,0.002,0.003,0.999,0.010500,0.020000,0.149000,0.000120,0.1,0.2,0.3\n"
    "2,0.016667,,,,,,,,,0.1,0.2,0.3\n"
    "3,0.025000,0.001,0.002,0.003,0.999,0.011000,0.021000,0.148000,0.000110,,,\n";

TEST(Dataset, ReadsAMotiveExport) {
  const TrackerTrack t = parseMotiveTrack(kMotive, "take.csv");
  EXPECT_EQ(t.body, "endo_tip");
  ASSERT_EQ(t.time_s.size(), 4u);
  EXPECT_NEAR(t.position_mm[1].x(), 10.5, 1e-9);  // metres -> mm
  EXPECT_NEAR(t.position_mm[0].z(), 150.0, 1e-9);
  EXPECT_FALSE(t.valid[2]);  // occluded frame
  EXPECT_TRUE(t.valid[3]);
  EXPECT_NEAR(t.time_s[3], 0.025, 1e-12);
  const TrackerTrack m = parseMotiveTrack(kMotive, "take.csv", "base:Marker1");
  EXPECT_NEAR(m.position_mm[0].y(), 200, 1e-9);
  EXPECT_FALSE(m.valid[3]);
  // Millimetre exports stay in mm.
  std::string mm = kMotive;
  mm.replace(mm.find("Length Units,Meters"), 19, "Length Units,Millimeters");
  EXPECT_NEAR(parseMotiveTrack(mm, "take.csv").position_mm[0].z(), 0.15, 1e-12);
  // Errors.
  EXPECT_THROW(parseMotiveTrack("a,b\n1,2\n", "x.csv"), DatasetError);
  try {
    (void)parseMotiveTrack(kMotive, "take.csv", "wand");
    FAIL();
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find("named 'wand'"), std::string::npos) << e.what();
  }
  std::string bad = kMotive;
  bad.replace(bad.find("0.149000"), 8, "0.14a000");
  try {
    (void)parseMotiveTrack(bad, "take.csv");
    FAIL();
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find("take.csv:9:"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace endo::host::calibration
