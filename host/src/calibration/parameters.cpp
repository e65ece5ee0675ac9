// The calibration parameter registry (parameters.hpp).
#include "endo/host/calibration/parameters.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "endo/host/mechanics/corrections.hpp"

namespace endo::host::calibration {

namespace {

TendonCorrection& tendon(RobotDescription& r, int s, int k) {
  ensureCorrections(r);
  return r.corrections[static_cast<size_t>(s)].tendons[static_cast<size_t>(k)];
}
const TendonCorrection& tendon(const RobotDescription& r, int s, int k) {
  return mechanics::tendonCorrection(r, s, k);
}
SegmentCorrection& segment(RobotDescription& r, int s) {
  ensureCorrections(r);
  return r.corrections[static_cast<size_t>(s)];
}
const SegmentCorrection& segment(const RobotDescription& r, int s) {
  return mechanics::segmentCorrection(r, s);
}

bool cosseratOnly(const std::string& group) {
  return group == "torsion" || group == "friction" || group == "gravity";
}

}  // namespace

std::vector<std::string> parameterGroups() {
  return {"zeros",   "angles",   "radii", "compliance", "stiffness",
          "torsion", "friction", "base",  "marker",     "gravity"};
}

std::string motionThatDetermines(const std::string& group) {
  if (group == "zeros")
    return "pull each tendon alone to a few levels, and pairs of opposite tendons";
  if (group == "angles")
    return "bend every segment in at least three directions (single-tendon pulls)";
  if (group == "radii") return "bend every segment by different amounts with each tendon";
  if (group == "compliance")
    return "pull with different loads on the same tendon (large and small bends)";
  if (group == "stiffness")
    return "large bends of each segment alone, and antagonistic pulls that compress the spine";
  if (group == "torsion")
    return "bend distal segments while proximal ones are bent in another direction";
  if (group == "friction") return "reach the same command from both sides (up and down sweeps)";
  if (group == "base") return "move the tip over a wide, three-dimensional part of the workspace";
  if (group == "marker")
    return "bend the tip in several directions so that it rotates about the marker";
  if (group == "gravity")
    return "bend the robot sideways in several directions (gravity acts across the spine)";
  return "";
}

void ensureCorrections(RobotDescription& robot) {
  robot.corrections.resize(static_cast<size_t>(robot.segmentCount()));
  for (int s = 0; s < robot.segmentCount(); ++s) {
    robot.corrections[static_cast<size_t>(s)].tendons.resize(robot.core.segments[s].tendon_count);
  }
}

std::vector<std::string> parseGroups(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item.erase(
        std::remove_if(item.begin(), item.end(), [](unsigned char c) { return std::isspace(c); }),
        item.end());
    if (item.empty()) continue;
    if (std::find(out.begin(), out.end(), item) == out.end()) out.push_back(item);
  }
  return out;
}

std::vector<Parameter> parameterRegistry(const RobotDescription& robot, ShapeModel model,
                                         const std::vector<std::string>& groups) {
  const std::vector<std::string> known = parameterGroups();
  for (const std::string& g : groups) {
    if (std::find(known.begin(), known.end(), g) == known.end()) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw std::invalid_argument("unknown parameter group '" + g + "' (groups: " + list + ")");
    }
    if (model != ShapeModel::kCosserat && cosseratOnly(g)) {
      throw std::invalid_argument("parameter group '" + g +
                                  "' acts in the Cosserat model only: add --model cosserat");
    }
  }
  auto wanted = [&](const char* g) {
    return std::find(groups.begin(), groups.end(), g) != groups.end();
  };
  std::vector<Parameter> out;
  const int n = robot.segmentCount();
  auto seg_name = [](int s) { return "segment[" + std::to_string(s + 1) + "]"; };
  // Per-tendon arrays of [segment.model].
  struct TendonField {
    const char* group;
    const char* key;
    const char* field;
    const char* unit;
    double lo, hi, step;
    double TendonCorrection::*member;
  };
  const TendonField tendon_fields[] = {
      {"zeros", "tendon_zero_offset_mm", "zero_offset_mm", "mm", -15, 15, 1e-3,
       &TendonCorrection::zero_offset_mm},
      {"angles", "tendon_angle_offset_deg", "angle_offset_deg", "deg", -30, 30, 1e-3,
       &TendonCorrection::angle_offset_deg},
      {"radii", "tendon_radial_offset_mm", "radial_offset_mm", "mm", -3, 3, 1e-4,
       &TendonCorrection::radial_offset_mm},
      {"compliance", "tendon_compliance_mm_per_N", "compliance_mm_per_N", "mm/N", 0, 10, 1e-4,
       &TendonCorrection::compliance_mm_per_N},
  };
  for (const TendonField& f : tendon_fields) {
    if (!wanted(f.group)) continue;
    for (int s = 0; s < n; ++s) {
      const int count = robot.core.segments[s].tendon_count;
      for (int k = 0; k < count; ++k) {
        Parameter p;
        p.name = seg_name(s) + ".tendon[" + std::to_string(k + 1) + "]." + f.field;
        p.group = f.group;
        p.unit = f.unit;
        p.lower = f.lo;
        p.upper = f.hi;
        if (std::string(f.group) == "radii")
          p.lower = std::max(f.lo, 0.2 - robot.core.segments[s].tendons[k].offset_mm);
        p.step = f.step;
        const auto member = f.member;
        p.get = [s, k, member](const RobotDescription& r) { return tendon(r, s, k).*member; };
        p.set = [s, k, member](RobotDescription& r, double v) { tendon(r, s, k).*member = v; };
        p.table = "segment.model";
        p.segment = s;
        p.key = f.key;
        p.element = k;
        p.array_size = count;
        out.push_back(std::move(p));
      }
    }
  }
  // Per-segment scalars of [segment.model].
  struct SegmentField {
    const char* group;
    const char* key;
    double lo, hi, step;
    double SegmentCorrection::*member;
    bool cc_uses;
  };
  const SegmentField segment_fields[] = {
      {"stiffness", "bending_stiffness_scale", 0.05, 20, 1e-4,
       &SegmentCorrection::bending_stiffness_scale, false},
      {"stiffness", "axial_stiffness_scale", 0.05, 20, 1e-4,
       &SegmentCorrection::axial_stiffness_scale, true},
      {"torsion", "torsion_stiffness_scale", 0.05, 20, 1e-4,
       &SegmentCorrection::torsion_stiffness_scale, false},
      {"friction", "friction_coefficient", 0, 1, 1e-4, &SegmentCorrection::friction_coefficient,
       false},
  };
  for (const SegmentField& f : segment_fields) {
    if (!wanted(f.group)) continue;
    // Constant curvature from displacements sees only the ratio of bending to axial
    // stiffness (without compliance): it fits the axial scale alone.
    if (model != ShapeModel::kCosserat && !f.cc_uses) continue;
    for (int s = 0; s < n; ++s) {
      Parameter p;
      p.name = seg_name(s) + "." + f.key;
      p.group = f.group;
      p.lower = f.lo;
      p.upper = f.hi;
      p.step = f.step;
      const auto member = f.member;
      p.get = [s, member](const RobotDescription& r) { return segment(r, s).*member; };
      p.set = [s, member](RobotDescription& r, double v) { segment(r, s).*member = v; };
      p.table = "segment.model";
      p.segment = s;
      p.key = f.key;
      out.push_back(std::move(p));
    }
  }
  // Tracker placement.
  const char* axes = "xyz";
  auto vector_params = [&](const char* group, const char* key, double lo, double hi, double step,
                           const char* unit, double* (*field)(RobotDescription&),
                           const double* (*cfield)(const RobotDescription&)) {
    for (int i = 0; i < 3; ++i) {
      Parameter p;
      p.name = std::string("tracker.") + key + "." + axes[i];
      p.group = group;
      p.unit = unit;
      p.lower = lo;
      p.upper = hi;
      p.step = step;
      p.get = [i, cfield](const RobotDescription& r) { return cfield(r)[i]; };
      p.set = [i, field](RobotDescription& r, double v) { field(r)[i] = v; };
      p.table = "tracker";
      p.key = key;
      p.element = i;
      p.array_size = 3;
      out.push_back(std::move(p));
    }
  };
  if (wanted("base")) {
    vector_params(
        "base", "base_position_mm", -5000, 5000, 1e-3, "mm",
        [](RobotDescription& r) { return r.tracker.base_position_mm; },
        [](const RobotDescription& r) {
          return static_cast<const double*>(r.tracker.base_position_mm);
        });
    vector_params(
        "base", "base_rotation_deg", -360, 360, 1e-4, "deg",
        [](RobotDescription& r) { return r.tracker.base_rotation_deg; },
        [](const RobotDescription& r) {
          return static_cast<const double*>(r.tracker.base_rotation_deg);
        });
  }
  if (wanted("marker")) {
    vector_params(
        "marker", "marker_offset_mm", -200, 200, 1e-3, "mm",
        [](RobotDescription& r) { return r.tracker.marker_offset_mm; },
        [](const RobotDescription& r) {
          return static_cast<const double*>(r.tracker.marker_offset_mm);
        });
  }
  if (wanted("gravity")) {
    // Two free components; the third keeps the unit length and its sign.
    for (int i = 0; i < 2; ++i) {
      Parameter p;
      p.name = std::string("model.gravity_direction.") + axes[i];
      p.group = "gravity";
      p.lower = -0.999;
      p.upper = 0.999;
      p.step = 1e-4;
      p.get = [i](const RobotDescription& r) {
        const double norm = std::sqrt(r.gravity_direction[0] * r.gravity_direction[0] +
                                      r.gravity_direction[1] * r.gravity_direction[1] +
                                      r.gravity_direction[2] * r.gravity_direction[2]);
        return norm > 0 ? r.gravity_direction[i] / norm : 0.0;
      };
      p.set = [i](RobotDescription& r, double v) {
        const double norm = std::sqrt(r.gravity_direction[0] * r.gravity_direction[0] +
                                      r.gravity_direction[1] * r.gravity_direction[1] +
                                      r.gravity_direction[2] * r.gravity_direction[2]);
        double g[3] = {r.gravity_direction[0], r.gravity_direction[1], r.gravity_direction[2]};
        if (norm > 0)
          for (double& c : g) c /= norm;
        g[i] = v;
        const double rest = 1 - g[0] * g[0] - g[1] * g[1];
        g[2] = (g[2] > 0 ? 1 : -1) * std::sqrt(std::max(0.0, rest));
        if (rest < 0) {
          const double s = std::sqrt(g[0] * g[0] + g[1] * g[1]);
          g[0] /= s;
          g[1] /= s;
        }
        for (int c = 0; c < 3; ++c) r.gravity_direction[c] = g[c];
      };
      p.table = "model";
      p.key = "gravity_direction";
      p.element = i;
      p.array_size = 3;
      out.push_back(std::move(p));
    }
  }
  return out;
}

}  // namespace endo::host::calibration
