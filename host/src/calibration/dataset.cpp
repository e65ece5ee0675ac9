// Calibration datasets: the toolkit's CSV layout, other layouts through a mapping file, and
// OptiTrack Motive exports. Every layout is turned into one column map (which field of a row
// feeds which value, with scale, sign and offset), read by one row reader, so the checks and
// the error messages (FILE:LINE:COL) are the same for all of them.
#include "endo/host/calibration/dataset.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace endo::host::calibration {

namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DatasetError(path + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

// One line of the source with its number, fields and the column (1-based character) at
// which each field starts, for messages.
struct CsvRow {
  int line = 0;
  std::vector<std::string> fields;
  std::vector<int> columns;
};

std::vector<std::string> splitWithColumns(const std::string& line, char delimiter,
                                          std::vector<int>* columns) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  int start = 1;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == delimiter) {
      out.push_back(trim(field));
      if (columns) columns->push_back(start);
      field.clear();
      start = static_cast<int>(i) + 2;
    } else if (c != '\r') {
      field += c;
    }
  }
  out.push_back(trim(field));
  if (columns) columns->push_back(start);
  return out;
}

// Splits a text into rows, skipping blank lines and comment lines.
std::vector<CsvRow> csvRows(const std::string& text, char delimiter, const std::string& comment,
                            int skip_lines) {
  std::vector<CsvRow> rows;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number <= skip_lines) continue;
    if (number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line = line.substr(3);  // UTF-8 BOM
    const std::string t = trim(line);
    if (t.empty()) continue;
    if (!comment.empty() && t.rfind(comment, 0) == 0) continue;
    CsvRow row;
    row.line = number;
    row.fields = splitWithColumns(line, delimiter, &row.columns);
    rows.push_back(std::move(row));
  }
  return rows;
}

[[noreturn]] void failAt(const std::string& path, int line, int column, const std::string& what) {
  std::ostringstream out;
  out << path;
  if (line > 0) out << ":" << line;
  if (line > 0 && column > 0) out << ":" << column;
  out << ": " << what;
  throw DatasetError(out.str());
}

// Parses a whole field as a finite number.
double parseNumber(const std::string& path, const CsvRow& row, size_t index,
                   const std::string& column_name) {
  const std::string& s = row.fields[index];
  const int col = row.columns[index];
  if (s.empty()) failAt(path, row.line, col, "column '" + column_name + "': empty value");
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0') {
    failAt(path, row.line, col, "column '" + column_name + "': '" + s + "' is not a number");
  }
  if (!std::isfinite(v) || errno == ERANGE) {
    failAt(path, row.line, col, "column '" + column_name + "': '" + s + "' is not a finite number");
  }
  return v;
}

// A value read from one field: value = sign * scale * field + offset.
struct ColumnSource {
  int index = -1;  // field index in the row
  std::string name;
  double scale = 1;
  double offset = 0;
};

// Which fields of a row feed which values of a Sample.
struct ColumnMap {
  CommandKind kind = CommandKind::kDisplacement;
  std::vector<int> tendon_counts;
  std::optional<ColumnSource> time;
  std::vector<ColumnSource> command;   // in Sample::command order
  std::vector<ColumnSource> readback;  // empty or one per tendon
  std::optional<ColumnSource> tip[3];
  std::optional<ColumnSource> direction[3];
  std::optional<ColumnSource> split;
  std::optional<ColumnSource> label;
  size_t field_count = 0;  // fields every data row must have
};

Split parseSplit(const std::string& path, const CsvRow& row, size_t index) {
  const std::string v = lower(row.fields[index]);
  if (v == "train" || v == "training") return Split::kTrain;
  if (v == "val" || v == "validation") return Split::kValidation;
  if (v == "test") return Split::kTest;
  failAt(path, row.line, row.columns[index],
         "column 'split': '" + row.fields[index] + "' is not train, val or test");
}

// Reads the data rows through a column map into a dataset (all or nothing).
Dataset readRows(const std::string& path, const std::vector<CsvRow>& rows, size_t first,
                 const ColumnMap& map, const RobotDescription& robot, bool require_tip) {
  Dataset data;
  data.source = path;
  data.kind = map.kind;
  data.segment_count = robot.segmentCount();
  data.tendon_counts = map.tendon_counts;
  data.has_time = map.time.has_value();
  data.has_split = map.split.has_value();
  data.has_readback = !map.readback.empty();
  data.has_tip = map.tip[0].has_value();
  if (require_tip && !data.has_tip)
    failAt(path, 0, 0, "no tip columns (tip_x_mm, tip_y_mm, tip_z_mm)");
  auto value = [&](const CsvRow& row, const ColumnSource& c) {
    return c.scale * parseNumber(path, row, static_cast<size_t>(c.index), c.name) + c.offset;
  };
  for (size_t r = first; r < rows.size(); ++r) {
    const CsvRow& row = rows[r];
    if (row.fields.size() != map.field_count) {
      std::ostringstream what;
      what << row.fields.size() << " fields where the header has " << map.field_count;
      const int col = row.fields.size() > map.field_count ? row.columns[map.field_count]
                                                          : static_cast<int>(row.columns.back());
      failAt(path, row.line, col, what.str());
    }
    Sample s;
    s.line = row.line;
    s.time_s = map.time ? value(row, *map.time) : static_cast<double>(data.rows.size());
    for (const ColumnSource& c : map.command) s.command.push_back(value(row, c));
    for (const ColumnSource& c : map.readback) s.readback_deg.push_back(value(row, c));
    if (data.has_tip) {
      for (int i = 0; i < 3; ++i) s.tip_mm[i] = value(row, *map.tip[i]);
    }
    if (map.direction[0]) {
      s.has_direction = true;
      for (int i = 0; i < 3; ++i) s.direction[i] = value(row, *map.direction[i]);
      const double n = s.direction.norm();
      if (n < 1e-9)
        failAt(path, row.line, row.columns[map.direction[0]->index],
               "tip direction of zero length");
      s.direction /= n;
    }
    if (map.split) s.split = parseSplit(path, row, static_cast<size_t>(map.split->index));
    if (map.label) s.label = row.fields[static_cast<size_t>(map.label->index)];
    if (!data.rows.empty() && data.has_time && s.time_s < data.rows.back().time_s) {
      failAt(path, row.line, row.columns[map.time->index], "time goes backwards");
    }
    data.rows.push_back(std::move(s));
  }
  if (data.rows.empty()) failAt(path, 0, 0, "no data rows");
  if (!data.has_split) assignBlockSplit(data);
  return data;
}

std::vector<int> robotTendonCounts(const RobotDescription& robot) {
  std::vector<int> counts;
  counts.reserve(static_cast<size_t>(robot.segmentCount()));
  for (int s = 0; s < robot.segmentCount(); ++s)
    counts.push_back(robot.core.segments[s].tendon_count);
  return counts;
}

// --- The toolkit's own layout ---------------------------------------------------------------

// Splits "pull_mm_2_3" into its stem, unit and (0-based) indices.
struct ColumnName {
  std::string stem, unit;
  std::vector<int> indices;
  bool indices_ok = true;
};

ColumnName parseColumnName(const std::string& name, int unit_position) {
  ColumnName out;
  std::vector<std::string> parts;
  std::stringstream ss(name);
  std::string part;
  while (std::getline(ss, part, '_')) parts.push_back(part);
  if (parts.empty()) return out;
  out.stem = parts[0];
  if (unit_position == 2 && parts.size() > 1) out.stem += "_" + parts[1];
  if (static_cast<int>(parts.size()) > unit_position)
    out.unit = parts[static_cast<size_t>(unit_position)];
  for (size_t i = static_cast<size_t>(unit_position) + 1; i < parts.size(); ++i) {
    char* end = nullptr;
    const long v = std::strtol(parts[i].c_str(), &end, 10);
    if (parts[i].empty() || *end != '\0' || v < 0 || v > 98) {
      out.indices_ok = false;
    } else {
      out.indices.push_back(static_cast<int>(v));
    }
  }
  return out;
}

ColumnMap nativeMap(const std::string& path, const CsvRow& header, const RobotDescription& robot,
                    bool require_tip) {
  ColumnMap map;
  map.field_count = header.fields.size();
  const int n_seg = robot.segmentCount();
  const std::vector<int> counts = robotTendonCounts(robot);
  std::map<std::string, int> index;
  // Stems, with where the unit sits in the name and the unit the format uses.
  struct Stem {
    const char* stem;
    int unit_position;
    const char* unit;
    int indices;  // 0, 1 (segment) or 2 (segment, tendon)
  };
  static const Stem kStems[] = {
      {"time", 1, "s", 0},    {"theta1", 1, "deg", 1}, {"theta2", 1, "deg", 1},
      {"servo", 1, "deg", 2}, {"pull", 1, "mm", 2},    {"readback", 1, "deg", 2},
      {"tip_x", 2, "mm", 0},  {"tip_y", 2, "mm", 0},   {"tip_z", 2, "mm", 0},
  };
  for (size_t c = 0; c < header.fields.size(); ++c) {
    const std::string& name = header.fields[c];
    const int col = header.columns[c];
    if (name.empty()) failAt(path, header.line, col, "empty column name in the header");
    if (index.count(name)) failAt(path, header.line, col, "column '" + name + "' appears twice");
    index[name] = static_cast<int>(c);
    for (const Stem& st : kStems) {
      const ColumnName cn = parseColumnName(name, st.unit_position);
      if (cn.stem != st.stem) continue;
      if (cn.unit != st.unit) {
        failAt(path, header.line, col,
               "column '" + name + "': unit '" + cn.unit + "' where the dataset format uses " +
                   st.unit + " (convert, or import the file with a mapping file: --mapping)");
      }
      if (!cn.indices_ok || static_cast<int>(cn.indices.size()) != st.indices) {
        failAt(path, header.line, col,
               "column '" + name + "': expected " + std::to_string(st.indices) +
                   " index(es) after the unit (0-based segment, tendon)");
      }
      if (st.indices >= 1 && cn.indices[0] >= n_seg) {
        failAt(path, header.line, col,
               "column '" + name + "': the robot has " + std::to_string(n_seg) +
                   " segments, numbered from 0");
      }
      if (st.indices == 2 && cn.indices[1] >= counts[static_cast<size_t>(cn.indices[0])]) {
        failAt(path, header.line, col,
               "column '" + name + "': segment " + std::to_string(cn.indices[0]) +
                   " of the robot has " +
                   std::to_string(counts[static_cast<size_t>(cn.indices[0])]) +
                   " tendons, numbered from 0");
      }
    }
  }
  auto source = [&](const std::string& name) -> std::optional<ColumnSource> {
    auto it = index.find(name);
    if (it == index.end()) return std::nullopt;
    ColumnSource s;
    s.index = it->second;
    s.name = name;
    return s;
  };
  auto require = [&](const std::string& name, const std::string& why) {
    auto s = source(name);
    if (!s) failAt(path, header.line, 0, "missing column '" + name + "' (" + why + ")");
    return *s;
  };
  auto per_tendon = [&](const std::string& prefix) {
    std::vector<ColumnSource> out;
    for (int s = 0; s < n_seg; ++s) {
      for (int k = 0; k < counts[static_cast<size_t>(s)]; ++k) {
        out.push_back(require(tendonColumnName(prefix, s, k), "one per tendon of every segment"));
      }
    }
    return out;
  };
  const bool has_pull = source(tendonColumnName("pull_mm_", 0, 0)).has_value();
  const bool has_servo = source(tendonColumnName("servo_deg_", 0, 0)).has_value();
  const bool has_pose = source(segmentColumnName("theta1_deg_", 0)).has_value() ||
                        source(segmentColumnName("theta2_deg_", 0)).has_value();
  if (has_pull + has_servo + has_pose > 1) {
    failAt(path, header.line, 0,
           "more than one kind of command (pull_mm_*, servo_deg_*, theta*_deg_*): keep one");
  }
  if (has_pull) {
    map.kind = CommandKind::kDisplacement;
    map.command = per_tendon("pull_mm_");
  } else if (has_servo) {
    map.kind = CommandKind::kServoAngle;
    map.command = per_tendon("servo_deg_");
  } else if (has_pose) {
    map.kind = CommandKind::kPose;
    for (int s = 0; s < n_seg; ++s) {
      map.command.push_back(require(segmentColumnName("theta1_deg_", s), "one per segment"));
      map.command.push_back(require(segmentColumnName("theta2_deg_", s), "one per segment"));
    }
  } else {
    failAt(path, header.line, 0,
           "no command columns: give pull_mm_S_K, servo_deg_S_K or theta1_deg_S/theta2_deg_S");
  }
  map.tendon_counts = counts;
  if (source(tendonColumnName("readback_deg_", 0, 0))) map.readback = per_tendon("readback_deg_");
  map.time = source("time_s");
  const char* tip[3] = {"tip_x_mm", "tip_y_mm", "tip_z_mm"};
  const char* dir[3] = {"dir_x", "dir_y", "dir_z"};
  const bool any_tip = source(tip[0]) || source(tip[1]) || source(tip[2]);
  if (require_tip || any_tip) {
    for (int i = 0; i < 3; ++i) map.tip[i] = require(tip[i], "the measured tip");
  }
  if (source(dir[0]) || source(dir[1]) || source(dir[2])) {
    for (int i = 0; i < 3; ++i) map.direction[i] = require(dir[i], "the measured tip direction");
  }
  map.split = source("split");
  map.label = source("label");
  return map;
}

// --- Mapping files --------------------------------------------------------------------------

class MappingReader {
 public:
  MappingReader(std::string path, const toml::table& root) : path_(std::move(path)), root_(root) {}

  [[noreturn]] void fail(const toml::node* node, const std::string& what) const {
    if (node && node->source().begin.line > 0) {
      failAt(path_, static_cast<int>(node->source().begin.line),
             static_cast<int>(node->source().begin.column), what);
    }
    failAt(path_, 0, 0, what);
  }
  const toml::table* table(const char* key) const {
    const toml::node* n = root_.get(key);
    if (!n) return nullptr;
    if (!n->is_table()) fail(n, std::string(key) + ": expected a table");
    return n->as_table();
  }
  double number(const toml::table* t, const char* key, double fallback) const {
    const toml::node* n = t ? t->get(key) : nullptr;
    if (!n) return fallback;
    if (auto v = n->value<double>()) {
      if (!std::isfinite(*v)) fail(n, std::string(key) + ": not a finite number");
      return *v;
    }
    fail(n, std::string(key) + ": expected a number");
  }
  std::optional<std::string> string(const toml::table* t, const char* key) const {
    const toml::node* n = t ? t->get(key) : nullptr;
    if (!n) return std::nullopt;
    if (auto v = n->value<std::string>()) return *v;
    fail(n, std::string(key) + ": expected a string");
  }
  // A column given by name (string) or 1-based position (integer), resolved against the header.
  ColumnSource column(const toml::table* t, const char* key, const std::vector<std::string>& header,
                      bool has_header, double scale, double offset) const {
    const toml::node* n = t ? t->get(key) : nullptr;
    if (!n) fail(t, std::string("missing '") + key + "'");
    ColumnSource s;
    s.scale = scale;
    s.offset = offset;
    if (auto i = n->value<int64_t>()) {
      if (*i < 1 || *i > static_cast<int64_t>(header.size())) {
        fail(n, std::string(key) + ": column " + std::to_string(*i) +
                    " does not exist (the file has " + std::to_string(header.size()) + ")");
      }
      s.index = static_cast<int>(*i - 1);
      s.name = has_header ? header[static_cast<size_t>(s.index)] : "#" + std::to_string(*i);
      return s;
    }
    if (auto name = n->value<std::string>()) {
      if (!has_header)
        fail(n, std::string(key) + ": the file has no header row: give the column's number");
      auto it = std::find(header.begin(), header.end(), *name);
      if (it == header.end())
        fail(n, std::string(key) + ": no column named '" + *name + "' in the data file");
      s.index = static_cast<int>(it - header.begin());
      s.name = *name;
      return s;
    }
    fail(n, std::string(key) + ": expected a column name or a 1-based column number");
  }
  void checkKeys(const toml::table* t, const std::string& where,
                 std::initializer_list<const char*> known) const {
    if (!t) return;
    for (const auto& [k, v] : *t) {
      bool ok = false;
      for (const char* name : known) ok |= k.str() == name;
      if (!ok) fail(&v, where + "." + std::string(k.str()) + ": unknown key");
    }
  }
  const std::string& path() const { return path_; }
  const toml::table& root() const { return root_; }

 private:
  std::string path_;
  const toml::table& root_;
};

}  // namespace

const char* commandKindName(CommandKind kind) {
  switch (kind) {
    case CommandKind::kPose:
      return "pose";
    case CommandKind::kServoAngle:
      return "servo";
    case CommandKind::kDisplacement:
      return "displacement";
  }
  return "?";
}

std::string tendonColumnName(const std::string& prefix, int segment, int tendon) {
  return prefix + std::to_string(segment) + "_" + std::to_string(tendon);
}

std::string segmentColumnName(const std::string& prefix, int segment) {
  return prefix + std::to_string(segment);
}

const char* splitName(Split split) {
  switch (split) {
    case Split::kTrain:
      return "train";
    case Split::kValidation:
      return "val";
    case Split::kTest:
      return "test";
  }
  return "?";
}

int Dataset::count(Split split) const {
  return static_cast<int>(
      std::count_if(rows.begin(), rows.end(), [&](const Sample& s) { return s.split == split; }));
}

std::vector<std::string> splitCsvLine(const std::string& line, char delimiter) {
  return splitWithColumns(line, delimiter, nullptr);
}

void assignBlockSplit(Dataset& data) {
  const size_t n = data.rows.size();
  for (size_t i = 0; i < n; ++i) {
    const size_t block = i * 10 / n;  // 0..9, contiguous
    data.rows[i].split = (block == 3 || block == 8) ? Split::kTest : Split::kTrain;
  }
}

Dataset parseDataset(const std::string& text, const std::string& path,
                     const RobotDescription& robot, bool require_tip) {
  const std::vector<CsvRow> rows = csvRows(text, ',', "#", 0);
  if (rows.empty()) failAt(path, 0, 0, "empty file (expected a header row and data rows)");
  const ColumnMap map = nativeMap(path, rows[0], robot, require_tip);
  return readRows(path, rows, 1, map, robot, require_tip);
}

Dataset readDataset(const std::string& path, const RobotDescription& robot, bool require_tip) {
  return parseDataset(readFile(path), path, robot, require_tip);
}

Dataset parseMappedDataset(const std::string& data_text, const std::string& data_path,
                           const std::string& mapping_text, const std::string& mapping_path,
                           const RobotDescription& robot) {
  toml::table root;
  try {
    root = toml::parse(mapping_text, mapping_path);
  } catch (const toml::parse_error& e) {
    failAt(mapping_path, static_cast<int>(e.source().begin.line),
           static_cast<int>(e.source().begin.column), std::string(e.description()));
  }
  const MappingReader m(mapping_path, root);
  m.checkKeys(&root, "(top level)",
              {"csv", "time", "command", "tip", "direction", "split", "label"});
  const toml::table* csv = m.table("csv");
  m.checkKeys(csv, "csv", {"delimiter", "skip_lines", "header", "comment"});
  const std::string delim = m.string(csv, "delimiter").value_or(",");
  const std::string delimiter = delim == "\\t" || delim == "tab" ? "\t" : delim;
  if (delimiter.size() != 1)
    m.fail(csv ? csv->get("delimiter") : nullptr, "csv.delimiter: one character");
  const double skip = m.number(csv, "skip_lines", 0);
  if (skip < 0 || skip != std::floor(skip))
    m.fail(csv->get("skip_lines"), "csv.skip_lines: a whole number >= 0");
  bool has_header = true;
  if (csv && csv->get("header")) {
    auto b = csv->get("header")->value<bool>();
    if (!b) m.fail(csv->get("header"), "csv.header: expected true or false");
    has_header = *b;
  }
  const std::string comment = m.string(csv, "comment").value_or("#");
  const std::vector<CsvRow> rows =
      csvRows(data_text, delimiter[0], comment, static_cast<int>(skip));
  if (rows.empty()) failAt(data_path, 0, 0, "no rows after the skipped lines");
  std::vector<std::string> header = rows[0].fields;
  ColumnMap map;
  map.field_count = header.size();

  const toml::table* command = m.table("command");
  if (!command) m.fail(nullptr, "missing [command] table");
  m.checkKeys(command, "command", {"kind", "scale", "tendon", "segment"});
  const std::string kind = m.string(command, "kind").value_or("");
  const double command_scale = m.number(command, "scale", 1);
  const int n_seg = robot.segmentCount();
  const std::vector<int> counts = robotTendonCounts(robot);
  map.tendon_counts = counts;
  if (kind == "displacement" || kind == "servo") {
    map.kind = kind == "servo" ? CommandKind::kServoAngle : CommandKind::kDisplacement;
    const toml::node* tn = command->get("tendon");
    if (!tn || !tn->is_array_of_tables())
      m.fail(command, "command: give one [[command.tendon]] per tendon");
    std::map<std::pair<int, int>, ColumnSource> by_tendon;
    for (const toml::node& e : *tn->as_array()) {
      const toml::table* t = e.as_table();
      m.checkKeys(t, "command.tendon", {"segment", "tendon", "column", "scale", "sign", "offset"});
      const double seg = m.number(t, "segment", 0), ten = m.number(t, "tendon", 0);
      if (seg < 0 || seg >= n_seg || seg != std::floor(seg)) {
        m.fail(t, "command.tendon.segment: 0.." + std::to_string(n_seg - 1) +
                      " (the robot's segments, numbered from 0)");
      }
      const int s = static_cast<int>(seg);
      if (ten < 0 || ten >= counts[static_cast<size_t>(s)] || ten != std::floor(ten)) {
        m.fail(t, "command.tendon.tendon: 0.." +
                      std::to_string(counts[static_cast<size_t>(s)] - 1) + " (tendons of segment " +
                      std::to_string(s) + ", numbered from 0)");
      }
      const double sign = m.number(t, "sign", 1);
      if (sign != 1 && sign != -1) m.fail(t->get("sign"), "command.tendon.sign: 1 or -1");
      const double scale = m.number(t, "scale", command_scale) * sign;
      const auto key = std::make_pair(s, static_cast<int>(ten));
      if (by_tendon.count(key))
        m.fail(t, "command.tendon: segment " + std::to_string(s) + " tendon " +
                      std::to_string(key.second) + " given twice");
      by_tendon[key] = m.column(t, "column", header, has_header, scale, m.number(t, "offset", 0));
    }
    for (int s = 0; s < n_seg; ++s) {
      for (int k = 0; k < counts[static_cast<size_t>(s)]; ++k) {
        auto it = by_tendon.find({s, k});
        if (it == by_tendon.end()) {
          m.fail(command, "command: no [[command.tendon]] for segment " + std::to_string(s) +
                              " tendon " + std::to_string(k) + " (one per tendon of the robot)");
        }
        map.command.push_back(it->second);
      }
    }
  } else if (kind == "pose") {
    map.kind = CommandKind::kPose;
    const toml::node* sn = command->get("segment");
    if (!sn || !sn->is_array_of_tables())
      m.fail(command, "command: give one [[command.segment]] per segment");
    std::map<int, std::pair<ColumnSource, ColumnSource>> by_segment;
    for (const toml::node& e : *sn->as_array()) {
      const toml::table* t = e.as_table();
      m.checkKeys(t, "command.segment", {"segment", "theta1", "theta2", "scale"});
      const double seg = m.number(t, "segment", 0);
      if (seg < 0 || seg >= n_seg || seg != std::floor(seg))
        m.fail(t, "command.segment.segment: 0.." + std::to_string(n_seg - 1) +
                      " (the robot's segments, numbered from 0)");
      const double scale = m.number(t, "scale", command_scale);
      by_segment[static_cast<int>(seg)] = {m.column(t, "theta1", header, has_header, scale, 0),
                                           m.column(t, "theta2", header, has_header, scale, 0)};
    }
    for (int s = 0; s < n_seg; ++s) {
      auto it = by_segment.find(s);
      if (it == by_segment.end())
        m.fail(command, "command: no [[command.segment]] for segment " + std::to_string(s));
      map.command.push_back(it->second.first);
      map.command.push_back(it->second.second);
    }
  } else {
    m.fail(command->get("kind") ? command->get("kind") : command,
           "command.kind: \"displacement\", \"servo\" or \"pose\"");
  }
  if (const toml::table* t = m.table("time")) {
    m.checkKeys(t, "time", {"column", "scale"});
    map.time = m.column(t, "column", header, has_header, m.number(t, "scale", 1), 0);
  }
  auto xyz = [&](const char* name, std::optional<ColumnSource>* out) {
    const toml::table* t = m.table(name);
    if (!t) return false;
    m.checkKeys(t, name, {"x", "y", "z", "scale"});
    const double scale = m.number(t, "scale", 1);
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) out[i] = m.column(t, axes[i], header, has_header, scale, 0);
    return true;
  };
  if (!xyz("tip", map.tip)) m.fail(nullptr, "missing [tip] table (x, y, z columns)");
  xyz("direction", map.direction);
  if (const toml::table* t = m.table("split")) {
    m.checkKeys(t, "split", {"column"});
    map.split = m.column(t, "column", header, has_header, 1, 0);
  }
  if (const toml::table* t = m.table("label")) {
    m.checkKeys(t, "label", {"column"});
    map.label = m.column(t, "column", header, has_header, 1, 0);
  }
  return readRows(data_path, rows, has_header ? 1 : 0, map, robot, true);
}

Dataset readMappedDataset(const std::string& data_path, const std::string& mapping_path,
                          const RobotDescription& robot) {
  return parseMappedDataset(readFile(data_path), data_path, readFile(mapping_path), mapping_path,
                            robot);
}

std::string formatDataset(const Dataset& data) {
  std::ostringstream out;
  out.precision(10);
  out << "time_s";
  const int n_seg = data.segment_count;
  auto per_tendon = [&](const char* prefix) {
    for (int s = 0; s < n_seg; ++s)
      for (int k = 0; k < data.tendon_counts[static_cast<size_t>(s)]; ++k)
        out << "," << tendonColumnName(prefix, s, k);
  };
  if (data.kind == CommandKind::kPose) {
    for (int s = 0; s < n_seg; ++s)
      out << "," << segmentColumnName("theta1_deg_", s) << ","
          << segmentColumnName("theta2_deg_", s);
  } else {
    per_tendon(data.kind == CommandKind::kServoAngle ? "servo_deg_" : "pull_mm_");
  }
  if (data.has_readback) per_tendon("readback_deg_");
  if (data.has_tip) out << ",tip_x_mm,tip_y_mm,tip_z_mm";
  const bool dir = !data.rows.empty() && data.rows[0].has_direction;
  if (dir) out << ",dir_x,dir_y,dir_z";
  out << ",split,label\n";
  for (const Sample& s : data.rows) {
    out << s.time_s;
    for (double v : s.command) out << "," << v;
    if (data.has_readback)
      for (double v : s.readback_deg) out << "," << v;
    if (data.has_tip) out << "," << s.tip_mm.x() << "," << s.tip_mm.y() << "," << s.tip_mm.z();
    if (dir) out << "," << s.direction.x() << "," << s.direction.y() << "," << s.direction.z();
    std::string label = s.label;
    if (label.find_first_of(",\"") != std::string::npos) {
      std::string q = "\"";
      for (char c : label) q += c == '"' ? std::string("\"\"") : std::string(1, c);
      label = q + "\"";
    }
    out << "," << splitName(s.split) << "," << label << "\n";
  }
  return out.str();
}

void writeDataset(const Dataset& data, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw DatasetError(path + ": cannot write");
  out << formatDataset(data);
  if (!out) throw DatasetError(path + ": write failed");
}

// --- OptiTrack Motive -----------------------------------------------------------------------

TrackerTrack parseMotiveTrack(const std::string& text, const std::string& path,
                              const std::string& body) {
  const std::vector<CsvRow> rows = csvRows(text, ',', "", 0);
  TrackerTrack track;
  track.source = path;
  size_t frame_row = rows.size();
  for (size_t r = 0; r < rows.size() && r < 12; ++r) {
    if (!rows[r].fields.empty() && lower(rows[r].fields[0]) == "frame") {
      frame_row = r;
      break;
    }
  }
  if (frame_row == rows.size()) {
    failAt(path, 0, 0,
           "not a Motive export: no 'Frame,Time (Seconds),...' header row in the first lines");
  }
  // Metadata: "Length Units" decides mm or m (Motive's default export unit is metres).
  double scale = 1000;
  const CsvRow& meta = rows[0];
  for (size_t i = 0; i + 1 < meta.fields.size(); ++i) {
    if (lower(meta.fields[i]) == "length units") {
      const std::string u = lower(meta.fields[i + 1]);
      if (u == "millimeters" || u == "millimetres")
        scale = 1;
      else if (u == "centimeters" || u == "centimetres")
        scale = 10;
      else if (u == "meters" || u == "metres")
        scale = 1000;
      else
        failAt(path, meta.line, meta.columns[i + 1],
               "unknown Length Units '" + meta.fields[i + 1] + "'");
    }
  }
  // Header rows above Frame: the type row (Rigid Body / Marker ...), the name row, the
  // quantity row (Rotation / Position ...). Find them by content.
  const CsvRow* type_row = nullptr;
  const CsvRow* name_row = nullptr;
  const CsvRow* quantity_row = nullptr;
  for (size_t r = 0; r < frame_row; ++r) {
    for (const std::string& f : rows[r].fields) {
      const std::string l = lower(f);
      if (!type_row &&
          (l == "rigid body" || l == "marker" || l == "rigid body marker" || l == "bone")) {
        type_row = &rows[r];
        if (r + 1 < frame_row) name_row = &rows[r + 1];
      }
      if (l == "position") quantity_row = &rows[r];
    }
  }
  if (!type_row || !name_row || !quantity_row) {
    failAt(path, rows[frame_row].line, 0,
           "Motive header: missing the type, name or Position row above 'Frame'");
  }
  const CsvRow& axes = rows[frame_row];
  auto cell = [](const CsvRow* row, size_t i) {
    return i < row->fields.size() ? row->fields[i] : std::string();
  };
  int cols[3] = {-1, -1, -1};
  auto pick = [&](const std::string& wanted_type) {
    for (size_t i = 0; i < axes.fields.size(); ++i) {
      if (lower(cell(type_row, i)) != wanted_type || lower(cell(quantity_row, i)) != "position")
        continue;
      if (!body.empty() && cell(name_row, i) != body) continue;
      if (track.body.empty()) track.body = cell(name_row, i);
      if (cell(name_row, i) != track.body) continue;
      const std::string a = lower(axes.fields[i]);
      if (a == "x" || a == "y" || a == "z") cols[a[0] - 'x'] = static_cast<int>(i);
    }
  };
  pick("rigid body");
  if (cols[0] < 0) {
    track.body.clear();
    pick("marker");
  }
  if (cols[0] < 0) {
    track.body.clear();
    pick("rigid body marker");
  }
  if (cols[0] < 0 || cols[1] < 0 || cols[2] < 0) {
    failAt(path, name_row->line, 0,
           body.empty()
               ? std::string("no rigid body or marker with X, Y, Z position columns")
               : "no rigid body or marker named '" + body + "' with X, Y, Z position columns");
  }
  for (size_t r = frame_row + 1; r < rows.size(); ++r) {
    const CsvRow& row = rows[r];
    if (row.fields.size() < 2) failAt(path, row.line, 1, "expected Frame and Time");
    const double frame = parseNumber(path, row, 0, "Frame");
    const double time = parseNumber(path, row, 1, axes.fields[1]);
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    bool valid = true;
    for (int a = 0; a < 3; ++a) {
      const size_t c = static_cast<size_t>(cols[a]);
      if (c >= row.fields.size() || row.fields[c].empty()) {
        valid = false;  // occluded: Motive leaves the cells empty
        continue;
      }
      p[a] = scale * parseNumber(path, row, c, track.body + " " + axes.fields[c]);
    }
    if (!track.time_s.empty() && time < track.time_s.back())
      failAt(path, row.line, row.columns[1], "time goes backwards");
    track.frame.push_back(static_cast<int>(frame));
    track.time_s.push_back(time);
    track.position_mm.push_back(p);
    track.valid.push_back(valid);
  }
  if (track.time_s.empty()) failAt(path, 0, 0, "no frames");
  return track;
}

TrackerTrack readMotiveTrack(const std::string& path, const std::string& body) {
  return parseMotiveTrack(readFile(path), path, body);
}

}  // namespace endo::host::calibration
