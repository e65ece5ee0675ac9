/**
 * @file dataset.hpp
 * @brief Calibration datasets: commands sent to a robot and the tip positions measured for
 *        them, one record type behind every supported layout (docs/calibration.md).
 *
 * Layouts:
 * - the toolkit's own CSV (header row, one row per sample, units mm / deg / s);
 * - any other CSV described by a small TOML mapping file (which column is which tendon of
 *   which segment, scale, sign, the tip columns, time, delimiter, header rows to skip);
 * - OptiTrack Motive CSV exports (multi-row header, Frame / Time columns, rigid-body or marker
 *   positions), read as a tracker trajectory (readMotiveTrack) to be merged with a recording.
 *
 * Every error names the file, line and column (DatasetError): a missing column, a non-number,
 * NaN or infinity, a unit the format does not use, a row with too few or too many fields, a
 * dataset whose tendon count disagrees with the robot. A file with any bad row is rejected as
 * a whole: nothing downstream ever sees a partial dataset.
 */
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

#include "endo/host/robot_description.hpp"

namespace endo::host::calibration {

/// A dataset that cannot be read; what() reads "FILE:LINE:COL: what is wrong".
class DatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What the command columns of a dataset hold.
enum class CommandKind {
  kPose,          ///< per segment theta1, theta2 (deg); turned into pulls by the robot's mapping
  kServoAngle,    ///< per tendon servo angle (deg); turned into pulls by the servo's pulley
  kDisplacement,  ///< per tendon displacement (mm, positive = pulled in)
};

/// "pose", "servo", "displacement".
const char* commandKindName(CommandKind kind);

/// Which part of the data a row belongs to.
enum class Split { kTrain, kValidation, kTest };

/// "train", "val", "test".
const char* splitName(Split split);

/// Dataset column of a per-tendon quantity: `tendonColumnName("pull_mm_", 1, 3)` is
/// "pull_mm_1_3". Segments (0 = nearest the base) and tendons (in the robot file's order)
/// count from 0, as everywhere in the toolkit's text, JSON and CSV.
std::string tendonColumnName(const std::string& prefix, int segment, int tendon);

/// Dataset column of a per-segment quantity: `segmentColumnName("theta1_deg_", 0)` is
/// "theta1_deg_0" (0-based segment).
std::string segmentColumnName(const std::string& prefix, int segment);

/// One sample: what was commanded and where the tip was measured.
struct Sample {
  double time_s = 0;  ///< time stamp (row index when the dataset has no time column)
  /// Command values: kPose: theta1_1, theta2_1, theta1_2, ... (deg); otherwise one value per
  /// tendon, segment by segment (deg or mm).
  std::vector<double> command;
  std::vector<double> readback_deg;  ///< servo read-back per tendon (empty when absent)
  Eigen::Vector3d tip_mm = Eigen::Vector3d::Zero();  ///< measured tip (tracker frame)
  bool has_direction = false;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< measured tip axis (unit)
  Split split = Split::kTrain;
  std::string label;
  int line = 0;  ///< line of the source file the row came from (1-based)
};

/// A whole recording.
struct Dataset {
  std::string source;  ///< file it was read from
  CommandKind kind = CommandKind::kDisplacement;
  int segment_count = 0;
  std::vector<int> tendon_counts;  ///< per segment (kPose: the robot's, for reference)
  bool has_time = false;
  bool has_split = false;  ///< false: split assigned by assignBlockSplit()
  bool has_readback = false;
  bool has_tip = true;  ///< false for a recording still to be merged with a tracker export
  std::vector<Sample> rows;
  /// Number of rows in a split.
  int count(Split split) const;
};

/**
 * Reads a dataset in the toolkit's own CSV layout (docs/calibration.md) and checks it against
 * the robot (segment and tendon counts).
 * @param require_tip false to read a recording without tip columns (before a merge)
 * @throws DatasetError naming file, line and column
 */
Dataset readDataset(const std::string& path, const RobotDescription& robot,
                    bool require_tip = true);

/// Same, from text (path only used in messages).
Dataset parseDataset(const std::string& text, const std::string& path,
                     const RobotDescription& robot, bool require_tip = true);

/**
 * Reads a CSV of another layout through a TOML mapping file (docs/calibration.md, "Other
 * layouts"). Errors in the mapping name the mapping file; errors in the data name the data
 * file, line and column.
 */
Dataset readMappedDataset(const std::string& data_path, const std::string& mapping_path,
                          const RobotDescription& robot);

/// Same, from texts.
Dataset parseMappedDataset(const std::string& data_text, const std::string& data_path,
                           const std::string& mapping_text, const std::string& mapping_path,
                           const RobotDescription& robot);

/**
 * Writes a dataset in the toolkit's own layout (time, command, read-back, tip, split, label).
 */
void writeDataset(const Dataset& data, const std::string& path);

/// Text of writeDataset().
std::string formatDataset(const Dataset& data);

/**
 * The documented deterministic split for data without a split column: the rows are cut into
 * 10 contiguous blocks (in file order); blocks 4 and 9 (1-based) are the test set, the rest
 * train. Held-out rows thus come in runs, never interleaved with training rows one by one,
 * and span the start and the end of the recording (drift).
 */
void assignBlockSplit(Dataset& data);

/// A tracker trajectory: time stamps and positions, with frames where tracking was lost.
struct TrackerTrack {
  std::string source;
  std::string body;  ///< rigid body or marker name the positions belong to
  std::vector<int> frame;
  std::vector<double> time_s;
  std::vector<Eigen::Vector3d> position_mm;
  std::vector<bool> valid;  ///< false where the export's cells were empty (occlusion)
};

/**
 * Reads an OptiTrack Motive CSV export (format versions 1.2x: a metadata line with "Length
 * Units", then Type / Name / ID / (Rotation|Position) / Frame,Time header rows). Takes the
 * position of the rigid body (or marker) named `body`; empty: the first rigid body, else the
 * first marker. Metres are converted to mm.
 * @throws DatasetError naming file, line and column
 */
TrackerTrack readMotiveTrack(const std::string& path, const std::string& body = "");

/// Same, from text.
TrackerTrack parseMotiveTrack(const std::string& text, const std::string& path,
                              const std::string& body = "");

/// Splits one CSV line (quotes "..." honoured, "" inside quotes is a quote).
std::vector<std::string> splitCsvLine(const std::string& line, char delimiter = ',');

}  // namespace endo::host::calibration
