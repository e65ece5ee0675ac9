// Writing fitted values into the user's robot file, text-level, so that comments and layout
// survive (robot_writer.hpp). TOML tables are located by their header lines; [segment.model]
// belongs to the [[segment]] element it follows.
#include "endo/host/calibration/robot_writer.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <stdexcept>

namespace endo::host::calibration {

namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

std::string number(double v) {
  if (std::abs(v) < 1e-12) v = 0;  // no "-0"
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.8g", v);
  std::string s = buf;
  // TOML floats need a dot or an exponent to stay floats.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string shortNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2g", v);
  return buf;
}

struct Section {
  size_t header = 0;  // line index of the header (npos for the top level)
  size_t end = 0;     // first line after the section
  std::string name;
  int segment = -1;  // [[segment]] element the section belongs to
};

std::vector<Section> sections(const std::vector<std::string>& lines) {
  std::vector<Section> out;
  Section top;
  top.header = std::string::npos;
  top.name = "";
  out.push_back(top);
  int segment = -1;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string t = trim(lines[i]);
    if (t.empty() || t[0] != '[') continue;
    const bool array = t.rfind("[[", 0) == 0;
    const size_t close = t.find(array ? "]]" : "]");
    if (close == std::string::npos) continue;
    Section s;
    s.header = i;
    s.name = trim(t.substr(array ? 2 : 1, close - (array ? 2 : 1)));
    if (array && s.name == "segment") ++segment;
    s.segment = s.name == "segment" || s.name.rfind("segment.", 0) == 0 ? segment : -1;
    out.back().end = i;
    out.push_back(s);
  }
  out.back().end = lines.size();
  return out;
}

// The line range [first, last] of key's assignment in a section, if any (arrays may span lines).
bool findKey(const std::vector<std::string>& lines, const Section& s, const std::string& key,
             size_t& first, size_t& last) {
  const size_t begin = s.header == std::string::npos ? 0 : s.header + 1;
  for (size_t i = begin; i < s.end; ++i) {
    const std::string t = trim(lines[i]);
    if (t.rfind(key, 0) != 0) continue;
    const std::string rest = trim(t.substr(key.size()));
    if (rest.empty() || rest[0] != '=') continue;
    first = i;
    int depth = 0;
    for (size_t j = i; j < s.end; ++j) {
      bool in_string = false;
      for (char c : lines[j]) {
        if (c == '"') in_string = !in_string;
        if (in_string) continue;
        if (c == '#') break;
        if (c == '[') ++depth;
        if (c == ']') --depth;
      }
      if (depth <= 0) {
        last = j;
        return true;
      }
    }
    throw std::runtime_error("robot file: the value of '" + key + "' is not closed");
  }
  return false;
}

// Line after the last content line of [from, to): where new keys of that section go.
size_t contentEnd(const std::vector<std::string>& lines, size_t from, size_t to) {
  size_t end = from;
  for (size_t i = from; i < to; ++i) {
    const std::string t = trim(lines[i]);
    if (!t.empty() && t[0] != '#') end = i + 1;
  }
  return end;
}

}  // namespace

std::vector<double> keyValues(const RobotDescription& robot, const std::string& table, int segment,
                              const std::string& key) {
  if (table == "tracker") {
    const double* v = key == "base_position_mm"    ? robot.tracker.base_position_mm
                      : key == "base_rotation_deg" ? robot.tracker.base_rotation_deg
                                                   : robot.tracker.marker_offset_mm;
    return {v[0], v[1], v[2]};
  }
  if (table == "model")
    return {robot.gravity_direction[0], robot.gravity_direction[1], robot.gravity_direction[2]};
  const SegmentCorrection& c = robot.corrections.at(static_cast<size_t>(segment));
  if (key == "bending_stiffness_scale") return {c.bending_stiffness_scale};
  if (key == "axial_stiffness_scale") return {c.axial_stiffness_scale};
  if (key == "torsion_stiffness_scale") return {c.torsion_stiffness_scale};
  if (key == "friction_coefficient") return {c.friction_coefficient};
  std::vector<double> out;
  for (const TendonCorrection& t : c.tendons) {
    if (key == "tendon_zero_offset_mm")
      out.push_back(t.zero_offset_mm);
    else if (key == "tendon_compliance_mm_per_N")
      out.push_back(t.compliance_mm_per_N);
    else if (key == "tendon_pretension_N")
      out.push_back(t.pretension_N);
    else if (key == "tendon_angle_offset_deg")
      out.push_back(t.angle_offset_deg);
    else if (key == "tendon_radial_offset_mm")
      out.push_back(t.radial_offset_mm);
    else
      throw std::invalid_argument("unknown robot-file key " + key);
  }
  return out;
}

std::string writeCalibratedRobotText(const std::string& text, const RobotDescription& calibrated,
                                     const std::vector<ParameterEstimate>& estimates,
                                     const CalibrationStamp& stamp) {
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) lines.push_back(line);
  }
  // Group the estimates by (table, segment, key), keeping the registry's order.
  struct Key {
    std::string table;
    int segment;
    std::string key;
    std::string unit;
    std::map<int, const ParameterEstimate*> elements;
  };
  std::vector<Key> keys;
  for (const ParameterEstimate& e : estimates) {
    const Parameter& p = e.parameter;
    Key* k = nullptr;
    for (Key& existing : keys)
      if (existing.table == p.table && existing.segment == p.segment && existing.key == p.key)
        k = &existing;
    if (!k) {
      keys.push_back({p.table, p.segment, p.key, p.unit, {}});
      k = &keys.back();
    }
    k->elements[p.element] = &e;
  }
  char rmse[160];
  if (stamp.heldout_rmse_mm >= 0) {
    std::snprintf(rmse, sizeof rmse, "train RMSE %.2f mm, held-out %.2f mm", stamp.train_rmse_mm,
                  stamp.heldout_rmse_mm);
  } else {
    std::snprintf(rmse, sizeof rmse, "train RMSE %.2f mm, no held-out rows", stamp.train_rmse_mm);
  }
  for (const Key& k : keys) {
    const std::vector<double> values = keyValues(calibrated, k.table, k.segment, k.key);
    std::string value;
    std::string se;
    const bool array = k.elements.begin()->first >= 0;
    if (array) {
      value = "[";
      se = "[";
      for (size_t i = 0; i < values.size(); ++i) {
        value += (i ? ", " : "") + number(values[i]);
        auto it = k.elements.find(static_cast<int>(i));
        const std::string s = it == k.elements.end()    ? "-"
                              : !it->second->determined ? "undetermined"
                                                        : shortNumber(it->second->std_error);
        se += (i ? ", " : "") + s;
      }
      value += "]";
      se += "]";
    } else {
      value = number(values.at(0));
      const ParameterEstimate* e = k.elements.begin()->second;
      se = e->determined ? shortNumber(e->std_error) : "undetermined";
    }
    const std::string comment = "# calibrated " + stamp.date + " from " + stamp.dataset + " (" +
                                stamp.model + "): std error " + se +
                                (k.unit.empty() ? "" : " " + k.unit) + "; " + rmse;
    const std::string assignment = k.key + " = " + value + "  " + comment;
    const std::vector<Section> secs = sections(lines);
    const std::string table_name = k.table;
    const Section* target = nullptr;
    for (const Section& s : secs)
      if (s.name == table_name && (k.table != "segment.model" || s.segment == k.segment))
        target = &s;
    size_t first = 0, last = 0;
    if (target && findKey(lines, *target, k.key, first, last)) {
      std::vector<std::string> replacement;
      const std::string old = trim(lines[first]);
      if (old.find('#') != std::string::npos || last > first) {
        replacement.push_back("# before calibration: " + old + (last > first ? " ..." : ""));
      }
      replacement.push_back(assignment);
      lines.erase(lines.begin() + static_cast<long>(first),
                  lines.begin() + static_cast<long>(last) + 1);
      lines.insert(lines.begin() + static_cast<long>(first), replacement.begin(),
                   replacement.end());
      continue;
    }
    if (target) {
      const size_t at = contentEnd(lines, target->header + 1, target->end);
      lines.insert(lines.begin() + static_cast<long>(at), assignment);
      continue;
    }
    // No such table yet: [segment.model] goes at the end of its segment's tables, the others at
    // the end of the file.
    std::vector<std::string> block = {"", "[" + table_name + "]", assignment};
    size_t at = lines.size();
    if (k.table == "segment.model") {
      size_t region_end = std::string::npos, region_start = std::string::npos;
      for (const Section& s : secs) {
        if (s.segment == k.segment) {
          if (region_start == std::string::npos) region_start = s.header;
          region_end = s.end;
        }
      }
      if (region_start == std::string::npos) {
        throw std::runtime_error("robot file: no [[segment]] number " +
                                 std::to_string(k.segment + 1) + " to put [segment.model] in");
      }
      at = contentEnd(lines, region_start, region_end);
    }
    lines.insert(lines.begin() + static_cast<long>(at), block.begin(), block.end());
  }
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

}  // namespace endo::host::calibration
