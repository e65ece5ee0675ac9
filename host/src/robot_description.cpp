// Robot description loader: TOML (toml++) -> validated RobotDescription.
//
// Every value is range-checked; every table rejects keys it does not know. Errors read
// "FILE:LINE:COL: FIELD: what is wrong", naming the dotted field path (segment[1].servo.zero_deg).
#include "endo/host/robot_description.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "endo/core/mapping.h"
#include "endo/core/pulley.h"

namespace endo::host {

namespace {

// A tendon's radial offset: above zero, and at most what the core's integer mappings hold.
constexpr double kMinOffset_mm = 0.01;
const double kMaxOffset_mm = static_cast<double>(kMaxTendonOffset_mm);

// Reads one TOML table, remembering which keys were used so that unknown ones are reported.
class TableReader {
 public:
  TableReader(std::string file, const toml::table* table, std::string path)
      : file_(std::move(file)), table_(table), path_(std::move(path)) {}

  bool has(const std::string& key) const { return table_ && table_->contains(key); }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }

  [[noreturn]] void fail(const std::string& key, const std::string& what,
                         const toml::node* node = nullptr) const {
    std::ostringstream out;
    out << file_;
    const toml::node* where = node;
    if (!where && table_ && !key.empty()) where = table_->get(key);
    if (!where) where = table_;
    if (where && where->source().begin.line > 0) {
      out << ":" << where->source().begin.line << ":" << where->source().begin.column;
    }
    out << ": " << field(key) << ": " << what;
    throw DescriptionError(out.str());
  }

  std::string field(const std::string& key) const {
    if (key.empty()) return path_.empty() ? "(top level)" : path_;
    return path_.empty() ? key : path_ + "." + key;
  }

  const toml::node* node(const std::string& key) {
    used_.insert(key);
    return table_ ? table_->get(key) : nullptr;
  }

  /// A number (integer or float) in [lo, hi]; `fallback` when absent, error when required.
  double number(const std::string& key, double lo, double hi, std::optional<double> fallback) {
    const toml::node* n = node(key);
    if (!n) {
      if (fallback) return *fallback;
      fail(key, "missing (required)");
    }
    return checkNumber(key, *n, lo, hi);
  }

  double checkNumber(const std::string& key, const toml::node& n, double lo, double hi) const {
    double value;
    if (auto i = n.as_integer()) {
      value = static_cast<double>(i->get());
    } else if (auto f = n.as_floating_point()) {
      value = f->get();
    } else {
      fail(key, std::string("must be a number, got ") + typeName(n), &n);
    }
    if (!std::isfinite(value) || value < lo || value > hi) {
      std::ostringstream what;
      what << "must be in [" << lo << ", " << hi << "], got " << value;
      fail(key, what.str(), &n);
    }
    return value;
  }

  long integer(const std::string& key, long lo, long hi, std::optional<long> fallback) {
    const toml::node* n = node(key);
    if (!n) {
      if (fallback) return *fallback;
      fail(key, "missing (required)");
    }
    return checkInteger(key, *n, lo, hi);
  }

  long checkInteger(const std::string& key, const toml::node& n, long lo, long hi) const {
    auto i = n.as_integer();
    if (!i) fail(key, std::string("must be an integer, got ") + typeName(n), &n);
    const long value = static_cast<long>(i->get());
    if (value < lo || value > hi) {
      std::ostringstream what;
      what << "must be an integer in [" << lo << ", " << hi << "], got " << value;
      fail(key, what.str(), &n);
    }
    return value;
  }

  std::string string(const std::string& key, std::optional<std::string> fallback,
                     const std::set<std::string>& allowed = {}) {
    const toml::node* n = node(key);
    if (!n) {
      if (fallback) return *fallback;
      fail(key, "missing (required)");
    }
    auto s = n->as_string();
    if (!s) fail(key, std::string("must be a string, got ") + typeName(*n), n);
    std::string value = s->get();
    if (!allowed.empty() && !allowed.count(value)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
      fail(key, "must be one of " + list + ", got \"" + value + "\"", n);
    }
    return value;
  }

  /// A sub-table; absent gives a reader over nothing (every key falls back to its default).
  TableReader table(const std::string& key, bool required = false) {
    const toml::node* n = node(key);
    if (!n) {
      if (required) fail(key, "missing (required table)");
      return TableReader(file_, nullptr, field(key));
    }
    auto t = n->as_table();
    if (!t) fail(key, std::string("must be a table, got ") + typeName(*n), n);
    return TableReader(file_, t, field(key));
  }

  const toml::array* array(const std::string& key) {
    const toml::node* n = node(key);
    if (!n) return nullptr;
    auto a = n->as_array();
    if (!a) fail(key, std::string("must be an array, got ") + typeName(*n), n);
    return a;
  }

  /**
   * Rejects, before any value is read, a key that is not in `known`: a misspelt field is
   * reported as unknown rather than as the required field it was meant to be being missing.
   */
  void expectOnly(std::initializer_list<const char*> known) const {
    if (!table_) return;
    for (auto&& [key, value] : *table_) {
      const std::string k(key.str());
      bool found = false;
      std::string list;
      for (const char* name : known) {
        found |= k == name;
        list += (list.empty() ? "" : ", ") + std::string(name);
      }
      if (!found) fail(k, "unknown field (known here: " + list + ")", &value);
    }
  }

  /// Rejects every key not read: unknown fields are an error, not ignored.
  void finish() const {
    if (!table_) return;
    for (auto&& [key, value] : *table_) {
      const std::string k(key.str());
      if (!used_.count(k)) {
        std::string known;
        for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
        fail(k, "unknown field (known here: " + known + ")", &value);
      }
    }
  }

  static const char* typeName(const toml::node& n) {
    switch (n.type()) {
      case toml::node_type::table:
        return "a table";
      case toml::node_type::array:
        return "an array";
      case toml::node_type::string:
        return "a string";
      case toml::node_type::integer:
        return "an integer";
      case toml::node_type::floating_point:
        return "a float";
      case toml::node_type::boolean:
        return "a boolean";
      default:
        return "a date/time";
    }
  }

 private:
  std::string file_;
  const toml::table* table_;
  std::string path_;
  std::set<std::string> used_;
};

// A servo field may be one value for all tendons of the segment or an array of one per tendon.
double servoValue(TableReader& segment_servo, const std::string& key, int tendon, int tendon_count,
                  double lo, double hi, double fallback) {
  const toml::node* n = segment_servo.node(key);
  if (!n) return fallback;
  if (auto a = n->as_array()) {
    if (static_cast<int>(a->size()) != tendon_count) {
      segment_servo.fail(key,
                         "needs one value per tendon (" + std::to_string(tendon_count) + "), got " +
                             std::to_string(a->size()),
                         n);
    }
    return segment_servo.checkNumber(key + "[" + std::to_string(tendon) + "]", *a->get(tendon), lo,
                                     hi);
  }
  return segment_servo.checkNumber(key, *n, lo, hi);
}

struct ServoDefaults {
  double min_pulse_us, max_pulse_us, range_deg, min_angle_deg, max_angle_deg, zero_deg, direction,
      speed_deg_per_s;
};

// The checks that relate a servo's fields, on whichever table wrote them (`written` says which
// keys a table holds, so the message points at the line of the value that breaks the rule).
void checkServoFields(const TableReader& table, double min_pulse_us, double max_pulse_us,
                      double range_deg, double min_angle_deg, double max_angle_deg, double zero_deg,
                      const std::string& tendon) {
  const auto written = [&table](const char* a, const char* b) { return table.has(a) ? a : b; };
  if (min_pulse_us >= max_pulse_us) {
    table.fail(written("min_pulse_us", "max_pulse_us"),
               "min_pulse_us must be below max_pulse_us" + tendon);
  }
  if (min_angle_deg >= max_angle_deg || max_angle_deg > range_deg) {
    table.fail(written("max_angle_deg", written("min_angle_deg", "range_deg")),
               "need 0 <= min_angle_deg < max_angle_deg <= range_deg" + tendon);
  }
  if (zero_deg < min_angle_deg || zero_deg > max_angle_deg) {
    table.fail(written("zero_deg", written("min_angle_deg", "max_angle_deg")),
               "zero_deg must lie within [min_angle_deg, max_angle_deg]" + tendon);
  }
}

// [servo]: the defaults every tendon's servo inherits, checked here so that a bad default is
// reported at its own line rather than at the first segment that inherits it.
ServoDefaults readServoDefaults(TableReader& servo, double& pull_range_deg) {
  servo.expectOnly({"model", "min_pulse_us", "max_pulse_us", "range_deg", "min_angle_deg",
                    "max_angle_deg", "zero_deg", "direction", "speed_deg_per_s", "pull_range_deg"});
  ServoDefaults d{};
  servo.string("model", std::string("generic"));
  d.min_pulse_us = servo.number("min_pulse_us", 100, 3000, 586);
  d.max_pulse_us = servo.number("max_pulse_us", 100, 3000, 2441);
  d.range_deg = servo.number("range_deg", 1, 360, 180);
  d.min_angle_deg = servo.number("min_angle_deg", 0, 360, 0);
  d.max_angle_deg = servo.number("max_angle_deg", 0, 360, d.range_deg);
  d.zero_deg = servo.number("zero_deg", 0, 360, 0);
  d.direction = static_cast<double>(servo.integer("direction", -1, 1, 1));
  if (d.direction == 0) servo.fail("direction", "must be 1 or -1, got 0");
  d.speed_deg_per_s = servo.number("speed_deg_per_s", 1, 10000, 352.9);
  pull_range_deg = servo.number("pull_range_deg", 1, 360, 180);
  checkServoFields(servo, d.min_pulse_us, d.max_pulse_us, d.range_deg, d.min_angle_deg,
                   d.max_angle_deg, d.zero_deg, "");
  servo.finish();
  return d;
}

struct DiscDefaults {
  double count, diameter_mm, height_mm, gap_mm, mass_g;
};

DiscDefaults readDisc(TableReader& disc, const DiscDefaults* base) {
  disc.expectOnly({"count", "diameter_mm", "height_mm", "gap_mm", "mass_g"});
  DiscDefaults d{};
  d.count = static_cast<double>(disc.integer(
      "count", 1, 50, base ? std::optional<long>(static_cast<long>(base->count)) : std::nullopt));
  d.diameter_mm = disc.number("diameter_mm", 1, 500,
                              base ? std::optional<double>(base->diameter_mm) : std::nullopt);
  d.height_mm = disc.number("height_mm", 0, 100,
                            base ? std::optional<double>(base->height_mm) : std::nullopt);
  d.gap_mm =
      disc.number("gap_mm", 0.1, 200, base ? std::optional<double>(base->gap_mm) : std::nullopt);
  d.mass_g = disc.number("mass_g", 0, 1000,
                         base ? std::optional<double>(base->mass_g) : std::optional<double>(0.0));
  disc.finish();
  return d;
}

// Backbone stiffness from the file: ligaments, a central rod, or the constants directly.
BackboneStiffness readBackbone(TableReader& t, const BackboneStiffness* base,
                               const std::string* base_source, std::string& source) {
  t.expectOnly({"model", "youngs_modulus_mpa", "shear_modulus_mpa", "area_mm2",
                "bending_inertia_mm4", "polar_inertia_mm4", "rod_diameter_mm", "poisson_ratio",
                "count", "width_mm", "thickness_mm", "ligament_angle_deg", "radius_mm"});
  const bool any = t.has("model");
  if (!any && base) {
    t.finish();  // a segment table without a model must be empty: nothing to override
    source = *base_source;
    return *base;
  }
  source = t.string("model", std::nullopt, {"ligaments", "rod", "direct"});
  BackboneStiffness s;
  if (source == "direct") {
    s.youngs_modulus_mpa = t.number("youngs_modulus_mpa", 1e-3, 1e6, std::nullopt);
    s.shear_modulus_mpa = t.number("shear_modulus_mpa", 1e-3, 1e6, std::nullopt);
    s.area_mm2 = t.number("area_mm2", 1e-6, 1e5, std::nullopt);
    s.bending_inertia_mm4 = t.number("bending_inertia_mm4", 1e-9, 1e8, std::nullopt);
    s.polar_inertia_mm4 = t.number("polar_inertia_mm4", 1e-9, 1e8, std::nullopt);
  } else if (source == "rod") {
    // A solid round rod of diameter d: A = pi d^2/4, I = pi d^4/64, J = 2 I.
    const double d = t.number("rod_diameter_mm", 0.01, 100, std::nullopt);
    s.youngs_modulus_mpa = t.number("youngs_modulus_mpa", 1e-3, 1e6, std::nullopt);
    const double nu = t.number("poisson_ratio", 0, 0.5, 0.3);
    s.shear_modulus_mpa = s.youngs_modulus_mpa / (2.0 * (1.0 + nu));
    s.area_mm2 = kPi * d * d / 4.0;
    s.bending_inertia_mm4 = kPi * d * d * d * d / 64.0;
    s.polar_inertia_mm4 = 2.0 * s.bending_inertia_mm4;
  } else {
    // n rectangular ligaments (width w radial... b x h) parallel to the axis, evenly spaced
    // on radius r starting at 45 deg. Bending inertia about a diameter by the parallel-axis
    // theorem: I = n (b h^3/12 + b^3 h/12)/2 + A r^2 n/2 (sum of sin^2 over evenly spaced
    // angles is n/2). Torsion: the discs are rigid, so twisting shears the ligaments as a
    // group about the axis: J = n (A r^2 + J_own), J_own of a b x h rectangle ~ b h^3/3
    // (b >= h, thin-strip approximation).
    const double n = static_cast<double>(t.integer("count", 1, 16, std::nullopt));
    const double b = t.number("width_mm", 0.01, 50, std::nullopt);
    const double h = t.number("thickness_mm", 0.01, 50, std::nullopt);
    t.number("ligament_angle_deg", 0, 90, 0.0);
    const double r = t.number("radius_mm", 0, 200, std::nullopt);
    s.youngs_modulus_mpa = t.number("youngs_modulus_mpa", 1e-3, 1e6, std::nullopt);
    const double nu = t.number("poisson_ratio", 0, 0.5, 0.45);
    s.shear_modulus_mpa = s.youngs_modulus_mpa / (2.0 * (1.0 + nu));
    const double area = b * h;
    const double own_i = (b * h * h * h / 12.0 + b * b * b * h / 12.0) / 2.0;
    s.area_mm2 = n * area;
    s.bending_inertia_mm4 = n * own_i + area * r * r * n / 2.0;
    const double wide = std::max(b, h), thin = std::min(b, h);
    s.polar_inertia_mm4 = n * (area * r * r + wide * thin * thin * thin / 3.0);
  }
  t.finish();
  return s;
}

std::vector<double> readAngles(TableReader& t, const std::string& key, const toml::array& a) {
  std::vector<double> angles;
  for (size_t k = 0; k < a.size(); ++k) {
    angles.push_back(t.checkNumber(key + "[" + std::to_string(k) + "]", *a.get(k), 0, 359.999));
  }
  if (angles.size() < kMinTendons || angles.size() > 8) {
    t.fail(key, "needs 3 to 8 tendons, got " + std::to_string(angles.size()), &a);
  }
  for (size_t k = 1; k < angles.size(); ++k) {
    if (angles[k] <= angles[k - 1]) {
      t.fail(key, "tendon angles must increase strictly (0 <= angle < 360)");
    }
  }
  return angles;
}

// What the top-level tables give every segment unless the segment says otherwise.
struct Inherited {
  ServoDefaults servo;
  DiscDefaults disc;
  BackboneStiffness backbone;
  std::string backbone_source;
  std::vector<double> tendon_angles_deg;
  double tendon_offset_mm = 0;
  TableReader tendons{"", nullptr, "tendons"};  ///< where offset_mm is written, for messages
  /// [model]: the per-segment model values every segment starts from (tendons: one value for
  /// every tendon, in tendons[0]).
  SegmentCorrection model;
};

// Bounds of the calibrated model values: wide enough for any real robot, narrow enough that a
// typo (a 10x slip, a wrong unit) is refused.
constexpr double kMaxZeroOffset_mm = 50, kMaxCompliance_mm_per_N = 10, kMaxPretension_N = 100;
constexpr double kMaxAngleOffset_deg = 180, kMaxRadialOffset_mm = 50, kMinScale = 1e-3,
                 kMaxScale = 1e3, kMaxFriction = 10;

// The segment-level model values of [model] or [segment.model]; `base` gives the defaults.
void readModelScalars(TableReader& t, const SegmentCorrection& base, SegmentCorrection& out) {
  out.bending_stiffness_scale =
      t.number("bending_stiffness_scale", kMinScale, kMaxScale, base.bending_stiffness_scale);
  out.axial_stiffness_scale =
      t.number("axial_stiffness_scale", kMinScale, kMaxScale, base.axial_stiffness_scale);
  out.torsion_stiffness_scale =
      t.number("torsion_stiffness_scale", kMinScale, kMaxScale, base.torsion_stiffness_scale);
  out.friction_coefficient =
      t.number("friction_coefficient", 0, kMaxFriction, base.friction_coefficient);
}

// The per-tendon model values of tendon k (of n): one value for all, or one per tendon.
TendonCorrection readTendonModel(TableReader& t, int k, int n, const TendonCorrection& base) {
  TendonCorrection c;
  c.zero_offset_mm = servoValue(t, "tendon_zero_offset_mm", k, n, -kMaxZeroOffset_mm,
                                kMaxZeroOffset_mm, base.zero_offset_mm);
  c.compliance_mm_per_N = servoValue(t, "tendon_compliance_mm_per_N", k, n, 0,
                                     kMaxCompliance_mm_per_N, base.compliance_mm_per_N);
  c.pretension_N =
      servoValue(t, "tendon_pretension_N", k, n, 0, kMaxPretension_N, base.pretension_N);
  c.angle_offset_deg = servoValue(t, "tendon_angle_offset_deg", k, n, -kMaxAngleOffset_deg,
                                  kMaxAngleOffset_deg, base.angle_offset_deg);
  c.radial_offset_mm = servoValue(t, "tendon_radial_offset_mm", k, n, -kMaxRadialOffset_mm,
                                  kMaxRadialOffset_mm, base.radial_offset_mm);
  return c;
}

// A 3-vector field (array of three numbers in [lo, hi]); false when absent.
bool readVector3(TableReader& t, const std::string& key, double lo, double hi, double out[3]) {
  const toml::array* a = t.array(key);
  if (!a) return false;
  if (a->size() != 3) {
    t.fail(key, "needs 3 numbers (x, y, z), got " + std::to_string(a->size()), t.node(key));
  }
  for (size_t k = 0; k < 3; ++k) {
    out[k] = t.checkNumber(key + "[" + std::to_string(k) + "]", *a->get(k), lo, hi);
  }
  return true;
}

// Top-level [model]: gravity direction in the base frame and the defaults of [segment.model].
void readModelDefaults(TableReader model, RobotDescription& d, SegmentCorrection& out) {
  if (readVector3(model, "gravity_direction", -1e3, 1e3, d.gravity_direction)) {
    const double* g = d.gravity_direction;
    if (!(g[0] * g[0] + g[1] * g[1] + g[2] * g[2] > 1e-12)) {
      model.fail("gravity_direction", "must not be the zero vector");
    }
  }
  readModelScalars(model, SegmentCorrection{}, out);
  // Top level: one value for every tendon of every segment (segments differ in tendon count).
  out.tendons.assign(1, readTendonModel(model, 0, 1, TendonCorrection{}));
  model.finish();
}

// [segment.model]: this segment's corrections, starting from [model]. `offsets_mm` are the
// nominal radial offsets: a correction may not move a hole onto or through the axis.
SegmentCorrection readSegmentModel(TableReader model, const SegmentCorrection& defaults,
                                   const std::vector<double>& offsets_mm) {
  SegmentCorrection c;
  readModelScalars(model, defaults, c);
  const int n = static_cast<int>(offsets_mm.size());
  for (int k = 0; k < n; ++k) {
    c.tendons.push_back(readTendonModel(model, k, n, defaults.tendons.at(0)));
    if (!(offsets_mm[k] + c.tendons.back().radial_offset_mm > 0.0)) {
      model.fail("tendon_radial_offset_mm",
                 "tendon " + std::to_string(k) + ": offset " + std::to_string(offsets_mm[k]) +
                     " mm plus this correction puts the hole on or through the axis");
    }
  }
  model.finish();
  return c;
}

// [tracker]: the robot base in the tracker frame and the marker offset in the tip frame.
void readTracker(TableReader tracker, TrackerPlacement& out) {
  readVector3(tracker, "base_position_mm", -1e5, 1e5, out.base_position_mm);
  readVector3(tracker, "base_rotation_deg", -360, 360, out.base_rotation_deg);
  readVector3(tracker, "marker_offset_mm", -1e4, 1e4, out.marker_offset_mm);
  tracker.finish();
}

// name, mapping, and no top-level key this format does not know.
void readTopLevel(TableReader& top, const toml::table& root, RobotDescription& d) {
  // Unknown top-level keys first: a misspelt table name would otherwise surface as a
  // confusing "missing table" error.
  static const std::set<std::string> kTopLevel = {"name",    "mapping",  "pca9685", "servo",
                                                  "disc",    "backbone", "tendons", "segment",
                                                  "gripper", "bom",      "model",   "tracker"};
  for (auto&& [key, value] : root) {
    if (!kTopLevel.count(std::string(key.str()))) {
      top.fail(std::string(key.str()),
               "unknown field (known here: name, mapping, pca9685, servo, disc, backbone, "
               "tendons, segment, gripper, bom, model, tracker)",
               &value);
    }
  }
  d.name = top.string("name", std::nullopt);
  d.default_mapping = top.string("mapping", std::string("paper"), {"paper", "cc"});
}

void readPca9685(TableReader pca, Pca9685Config& out) {
  pca.expectOnly({"i2c_address", "oscillator_hz", "frame_hz"});
  out.i2c_address = static_cast<uint8_t>(pca.integer("i2c_address", 0x08, 0x77, 0x40));
  out.oscillator_hz = static_cast<uint32_t>(pca.number("oscillator_hz", 20e6, 30e6, 25e6));
  out.frame_hz = static_cast<float>(pca.number("frame_hz", 24, 1526, 50));
  pca.finish();
}

// [tendons]: the angles and radial offset every segment inherits.
void readTendonDefaults(TableReader tendons, Inherited& inherited) {
  tendons.expectOnly({"angles_deg", "offset_mm"});
  const toml::array* angles = tendons.array("angles_deg");
  if (!angles) tendons.fail("angles_deg", "missing (required)");
  inherited.tendon_angles_deg = readAngles(tendons, "angles_deg", *angles);
  inherited.tendon_offset_mm =
      tendons.number("offset_mm", kMinOffset_mm, kMaxOffset_mm, std::nullopt);
  tendons.finish();
  inherited.tendons = tendons;
}

// The top-level defaults: [servo], [disc], [backbone], [tendons].
Inherited readInherited(TableReader& top, RobotDescription& d) {
  Inherited inherited;
  TableReader servo = top.table("servo");
  inherited.servo = readServoDefaults(servo, d.servo_psi_max_deg);
  TableReader disc = top.table("disc", true);
  inherited.disc = readDisc(disc, nullptr);
  TableReader backbone = top.table("backbone", true);
  inherited.backbone = readBackbone(backbone, nullptr, nullptr, inherited.backbone_source);
  readTendonDefaults(top.table("tendons", true), inherited);
  readModelDefaults(top.table("model"), d, inherited.model);
  return inherited;
}

// A segment's [segment.tendons]: its own angles and offsets (one for all or one per tendon).
void readSegmentTendons(TableReader& seg, const Inherited& inherited, double disc_diameter_mm,
                        std::vector<double>& angles_deg, std::vector<double>& offsets_mm) {
  angles_deg = inherited.tendon_angles_deg;
  TableReader t = seg.table("tendons");
  t.expectOnly({"angles_deg", "offset_mm"});
  if (const toml::array* a = t.array("angles_deg")) angles_deg = readAngles(t, "angles_deg", *a);
  offsets_mm.assign(angles_deg.size(), inherited.tendon_offset_mm);
  if (const toml::node* o = t.node("offset_mm")) {
    if (auto a = o->as_array()) {
      if (a->size() != angles_deg.size()) t.fail("offset_mm", "needs one value per tendon", o);
      for (size_t k = 0; k < a->size(); ++k) {
        offsets_mm[k] = t.checkNumber("offset_mm[" + std::to_string(k) + "]", *a->get(k),
                                      kMinOffset_mm, kMaxOffset_mm);
      }
    } else {
      offsets_mm.assign(angles_deg.size(),
                        t.checkNumber("offset_mm", *o, kMinOffset_mm, kMaxOffset_mm));
    }
  }
  t.finish();
  for (size_t k = 0; k < offsets_mm.size(); ++k) {
    if (offsets_mm[k] >= 0.5 * disc_diameter_mm) {
      // Named where the offset is written: this segment's table or the inherited [tendons].
      const TableReader& written = t.has("offset_mm") ? t : inherited.tendons;
      std::ostringstream what;
      what << "tendon " << k << " of " << seg.path() << " at " << offsets_mm[k]
           << " mm lies outside its disc (radius " << 0.5 * disc_diameter_mm << " mm)";
      written.fail("offset_mm", what.str());
    }
  }
}

// One tendon's servo: the segment's [segment.servo] values (one or one per tendon) over the
// top-level [servo] defaults, then the checks that relate the fields.
void readTendonServo(TableReader& seg_servo, const ServoDefaults& servo, int k, int n,
                     ServoConfig& s) {
  s.min_pulse_us = static_cast<uint16_t>(
      servoValue(seg_servo, "min_pulse_us", k, n, 100, 3000, servo.min_pulse_us));
  s.max_pulse_us = static_cast<uint16_t>(
      servoValue(seg_servo, "max_pulse_us", k, n, 100, 3000, servo.max_pulse_us));
  s.range_deg =
      static_cast<float>(servoValue(seg_servo, "range_deg", k, n, 1, 360, servo.range_deg));
  s.min_angle_deg =
      static_cast<float>(servoValue(seg_servo, "min_angle_deg", k, n, 0, 360, servo.min_angle_deg));
  s.max_angle_deg =
      static_cast<float>(servoValue(seg_servo, "max_angle_deg", k, n, 0, 360, servo.max_angle_deg));
  s.zero_deg = static_cast<float>(servoValue(seg_servo, "zero_deg", k, n, 0, 360, servo.zero_deg));
  const double dir = servoValue(seg_servo, "direction", k, n, -1, 1, servo.direction);
  if (dir != 1.0 && dir != -1.0) seg_servo.fail("direction", "must be 1 or -1");
  s.direction = static_cast<int8_t>(dir);
  s.speed_deg_per_s = static_cast<float>(
      servoValue(seg_servo, "speed_deg_per_s", k, n, 1, 10000, servo.speed_deg_per_s));
  // [servo] passed these checks, so a failure here comes from a value this segment writes.
  checkServoFields(seg_servo, s.min_pulse_us, s.max_pulse_us, s.range_deg, s.min_angle_deg,
                   s.max_angle_deg, s.zero_deg, " (tendon " + std::to_string(k) + ")");
}

// channels = [...] and [segment.servo]: one PCA9685 channel and one servo per tendon.
void readSegmentServos(TableReader& seg, const ServoDefaults& servo,
                       const std::vector<double>& angles_deg, const std::vector<double>& offsets_mm,
                       std::set<long>& channels_used, SegmentConfig& core) {
  const int n = static_cast<int>(angles_deg.size());
  core.tendon_count = static_cast<uint8_t>(n);
  const toml::array* channels = seg.array("channels");
  if (!channels) seg.fail("channels", "missing: one PCA9685 channel per tendon");
  if (static_cast<int>(channels->size()) != n) {
    seg.fail("channels", "needs one channel per tendon (" + std::to_string(n) + "), got " +
                             std::to_string(channels->size()));
  }
  TableReader seg_servo = seg.table("servo");
  seg_servo.expectOnly({"min_pulse_us", "max_pulse_us", "range_deg", "min_angle_deg",
                        "max_angle_deg", "zero_deg", "direction", "speed_deg_per_s"});
  for (int k = 0; k < n; ++k) {
    TendonConfig& tendon = core.tendons[k];
    tendon.angle_rad = static_cast<float>(angles_deg[k] * kRadPerDeg);
    tendon.offset_mm = static_cast<float>(offsets_mm[k]);
    const long ch =
        seg.checkInteger("channels[" + std::to_string(k) + "]", *channels->get(k), 0, 15);
    if (!channels_used.insert(ch).second) {
      seg.fail("channels", "channel " + std::to_string(ch) + " is used twice");
    }
    tendon.servo.channel = static_cast<uint8_t>(ch);
    readTendonServo(seg_servo, servo, k, n, tendon.servo);
  }
  seg_servo.finish();
}

// One [[segment]] table: discs, backbone, tendons, bend limit, pulley, channels and servos.
// Returns the pulley radius the file gives, if it gives one (else eq. (1) derives it later).
std::optional<double> readSegment(TableReader seg, const Inherited& inherited,
                                  std::set<long>& channels_used, SegmentConfig& core,
                                  SegmentPhysics& physics, SegmentCorrection& correction) {
  seg.expectOnly({"disc", "backbone", "tendons", "model", "max_bend_deg", "pulley_radius_mm",
                  "channels", "servo"});
  TableReader seg_disc = seg.table("disc");
  const DiscDefaults disc = readDisc(seg_disc, &inherited.disc);
  core.disc_count = static_cast<uint8_t>(disc.count);
  core.gap_mm = static_cast<float>(disc.gap_mm);
  core.disc_height_mm = static_cast<float>(disc.height_mm);
  physics.disc_diameter_mm = disc.diameter_mm;
  physics.disc_mass_g = disc.mass_g;

  TableReader seg_backbone = seg.table("backbone");
  physics.backbone = readBackbone(seg_backbone, &inherited.backbone, &inherited.backbone_source,
                                  physics.backbone_source);

  std::vector<double> angles_deg, offsets_mm;
  readSegmentTendons(seg, inherited, physics.disc_diameter_mm, angles_deg, offsets_mm);
  correction = readSegmentModel(seg.table("model"), inherited.model, offsets_mm);

  const double max_bend_deg = seg.number("max_bend_deg", 1, 360, std::nullopt);
  core.max_bend_rad = static_cast<float>(max_bend_deg * kRadPerDeg);
  if (core.max_bend_rad > kMaxBend_rad) {
    // The core's mappings (and so the board) take a bend up to a half turn; past it the
    // paper's boundary pull is undefined and eq. (1) would give a zero pulley radius.
    std::ostringstream what;
    what << "must be at most 180 deg (the mappings take bends up to a half turn), got "
         << max_bend_deg;
    seg.fail("max_bend_deg", what.str());
  }
  std::optional<double> pulley_radius_mm;
  if (seg.has("pulley_radius_mm")) {
    pulley_radius_mm = seg.number("pulley_radius_mm", 0.5, 200, std::nullopt);
  }
  readSegmentServos(seg, inherited.servo, angles_deg, offsets_mm, channels_used, core);
  seg.finish();
  return pulley_radius_mm;
}

// The [[segment]] array: 1 to 6 segments, base first, then every pulley radius.
void readSegments(TableReader& top, const Inherited& inherited, RobotDescription& d,
                  std::set<long>& channels_used) {
  const toml::array* segments = top.array("segment");
  if (!segments || segments->empty()) {
    top.fail("segment", "missing: give 1 to 6 [[segment]] tables");
  }
  if (segments->size() > 6) {
    top.fail("segment",
             "at most 6 segments are supported, got " + std::to_string(segments->size()));
  }
  d.core.segment_count = static_cast<uint8_t>(segments->size());
  std::vector<std::optional<double>> given_radius(segments->size());
  for (size_t i = 0; i < segments->size(); ++i) {
    const std::string where = "segment[" + std::to_string(i) + "]";
    auto table = segments->get(i)->as_table();
    if (!table) top.fail("segment", where + " must be a table");
    SegmentPhysics physics;
    SegmentCorrection correction;
    given_radius[i] = readSegment(TableReader(top.file(), table, where), inherited, channels_used,
                                  d.core.segments[i], physics, correction);
    d.physics.push_back(physics);
    d.corrections.push_back(correction);
  }

  // Pulley radii: given, or eq. (1) R_i psi_max = sum_{j<=i} S_j,max.
  const float psi_max_rad = static_cast<float>(d.servo_psi_max_deg * kRadPerDeg);
  for (int i = 0; i < d.core.segment_count; ++i) {
    const float radius = given_radius[i]
                             ? static_cast<float>(*given_radius[i])
                             : pulleyRadius_mm(d.core, static_cast<uint8_t>(i), psi_max_rad);
    d.pulley_radius_derived.push_back(!given_radius[i].has_value());
    for (int k = 0; k < d.core.segments[i].tendon_count; ++k) {
      d.core.segments[i].tendons[k].servo.pulley_radius_mm = radius;
    }
  }
}

// [gripper]: an optional 13th servo on a channel no tendon uses.
void readGripper(TableReader gripper, const ServoDefaults& servo,
                 const std::set<long>& channels_used, GripperConfig& g) {
  gripper.expectOnly(
      {"channel", "min_pulse_us", "max_pulse_us", "range_deg", "open_deg", "closed_deg"});
  if (gripper.has("channel")) {
    const long ch = gripper.integer("channel", 0, 15, std::nullopt);
    if (channels_used.count(ch)) {
      gripper.fail("channel", "channel " + std::to_string(ch) + " is already a tendon's");
    }
    g.channel = static_cast<uint8_t>(ch);
  } else {
    g.channel = kNoChannel;
  }
  g.min_pulse_us =
      static_cast<uint16_t>(gripper.number("min_pulse_us", 100, 3000, servo.min_pulse_us));
  g.max_pulse_us =
      static_cast<uint16_t>(gripper.number("max_pulse_us", 100, 3000, servo.max_pulse_us));
  g.range_deg = static_cast<float>(gripper.number("range_deg", 1, 360, servo.range_deg));
  g.open_deg = static_cast<float>(gripper.number("open_deg", 0, g.range_deg, 0.0));
  g.closed_deg = static_cast<float>(gripper.number("closed_deg", 0, g.range_deg, g.range_deg / 2));
  if (g.min_pulse_us >= g.max_pulse_us) {
    // [servo] passed this check: the gripper's own table wrote one of the two.
    gripper.fail(gripper.has("min_pulse_us") ? "min_pulse_us" : "max_pulse_us",
                 "min_pulse_us must be below max_pulse_us");
  }
  gripper.finish();
}

// [bom]: the currency and one {part, quantity, cost} table per item.
void readBom(TableReader bom, RobotDescription& d) {
  bom.expectOnly({"currency", "items"});
  d.currency = bom.string("currency", std::string("GBP"));
  if (const toml::array* items = bom.array("items")) {
    for (size_t k = 0; k < items->size(); ++k) {
      auto item = items->get(k)->as_table();
      if (!item) bom.fail("items", "entry " + std::to_string(k) + " must be a table");
      TableReader it(bom.file(), item, bom.field("items[" + std::to_string(k) + "]"));
      it.expectOnly({"part", "quantity", "cost"});
      BomItem b;
      b.part = it.string("part", std::nullopt);
      b.quantity = it.string("quantity", std::string("1"));
      b.cost = it.number("cost", 0, 1e7, std::nullopt);
      it.finish();
      d.bom.push_back(b);
    }
  }
  bom.finish();
}

// The robot the file describes must be one the core's mappings can drive: the paper mapping
// needs the same tendon layout in every segment; the integer geometry must hold it (the
// per-field ranges above already ensure that, so this is the last line of defence).
void checkMappingsServe(TableReader& top, const RobotDescription& d) {
  if (d.default_mapping == "paper") {
    for (int i = 1; i < d.core.segment_count; ++i) {
      if (d.core.segments[i].tendon_count != d.core.segments[0].tendon_count) {
        top.fail("mapping",
                 "the paper mapping needs the same tendons in every segment (segment[0] has " +
                     std::to_string(d.core.segments[0].tendon_count) + ", segment[" +
                     std::to_string(i) + "] " + std::to_string(d.core.segments[i].tendon_count) +
                     "): use mapping = \"cc\"");
      }
    }
  }
  RobotGeometry geometry;
  if (robotGeometry(d.core, geometry) != MappingStatus::kOk) {
    top.fail("",
             "the core's mappings cannot hold this robot (bends up to 180 deg, tendon "
             "offsets up to 65.535 mm)");
  }
}

toml::table parseToml(const std::string& text, const std::string& path) {
  try {
    return toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    std::ostringstream out;
    out << path << ":" << e.source().begin.line << ":" << e.source().begin.column
        << ": syntax error: " << e.description();
    throw DescriptionError(out.str());
  }
}

}  // namespace

double RobotDescription::spineLength_mm() const {
  double length = 0;
  for (int i = 0; i < core.segment_count; ++i) length += segmentLength_mm(core.segments[i]);
  return length;
}

RobotDescription parseRobotDescription(const std::string& text, const std::string& path) {
  const toml::table root = parseToml(text, path);
  RobotDescription d;
  d.source_path = path;
  TableReader top(path, &root, "");
  readTopLevel(top, root, d);
  readPca9685(top.table("pca9685"), d.core.pca9685);
  const Inherited inherited = readInherited(top, d);
  std::set<long> channels_used;
  readSegments(top, inherited, d, channels_used);
  checkMappingsServe(top, d);
  readGripper(top.table("gripper"), inherited.servo, channels_used, d.core.gripper);
  readBom(top.table("bom"), d);
  readTracker(top.table("tracker"), d.tracker);
  top.finish();
  return d;
}

RobotDescription loadRobotDescription(const std::string& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    throw DescriptionError(path + ": is a directory, not a robot description file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DescriptionError(path + ": cannot open robot description file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw DescriptionError(path + ": cannot read robot description file");
  return parseRobotDescription(text.str(), path);
}

std::string defaultRobotPath() {
  // ENDO_ROBOT overrides; otherwise the file in the source tree this build came from.
  if (const char* env = std::getenv("ENDO_ROBOT")) return env;
  return std::string(ENDO_SOURCE_DIR) + "/robots/endo.toml";
}

}  // namespace endo::host
