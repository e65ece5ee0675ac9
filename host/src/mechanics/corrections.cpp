// Accessors for RobotDescription::corrections: one place for "absent means default".
#include "endo/host/mechanics/corrections.hpp"

#include <cmath>

namespace endo::host::mechanics {

namespace {

const SegmentCorrection kNoSegmentCorrection{};
const TendonCorrection kNoTendonCorrection{};

constexpr double kDegToRad = M_PI / 180.0;

}  // namespace

const SegmentCorrection& segmentCorrection(const RobotDescription& desc, int segment) {
  if (segment < 0 || segment >= static_cast<int>(desc.corrections.size())) {
    return kNoSegmentCorrection;
  }
  return desc.corrections[segment];
}

const TendonCorrection& tendonCorrection(const RobotDescription& desc, int segment, int tendon) {
  const SegmentCorrection& sc = segmentCorrection(desc, segment);
  if (tendon < 0 || tendon >= static_cast<int>(sc.tendons.size())) return kNoTendonCorrection;
  return sc.tendons[tendon];
}

double correctedTendonAngle_rad(const RobotDescription& desc, int segment, int tendon) {
  return static_cast<double>(desc.core.segments[segment].tendons[tendon].angle_rad) +
         tendonCorrection(desc, segment, tendon).angle_offset_deg * kDegToRad;
}

double correctedTendonOffset_mm(const RobotDescription& desc, int segment, int tendon) {
  return static_cast<double>(desc.core.segments[segment].tendons[tendon].offset_mm) +
         tendonCorrection(desc, segment, tendon).radial_offset_mm;
}

std::string validateCorrections(const RobotDescription& desc) {
  const int n = desc.core.segment_count;
  if (static_cast<int>(desc.corrections.size()) > n) {
    return "corrections: more entries than segments";
  }
  for (int j = 0; j < static_cast<int>(desc.corrections.size()); ++j) {
    const SegmentCorrection& sc = desc.corrections[j];
    const std::string where = "segments[" + std::to_string(j) + "].model.";
    const int tendons = desc.core.segments[j].tendon_count;
    if (!sc.tendons.empty() && static_cast<int>(sc.tendons.size()) != tendons) {
      return where + "tendons: " + std::to_string(sc.tendons.size()) + " corrections for " +
             std::to_string(tendons) + " tendons";
    }
    if (!(sc.bending_stiffness_scale > 0.0) || !std::isfinite(sc.bending_stiffness_scale)) {
      return where + "bending_stiffness_scale: must be finite and > 0";
    }
    if (!(sc.axial_stiffness_scale > 0.0) || !std::isfinite(sc.axial_stiffness_scale)) {
      return where + "axial_stiffness_scale: must be finite and > 0";
    }
    if (!(sc.torsion_stiffness_scale > 0.0) || !std::isfinite(sc.torsion_stiffness_scale)) {
      return where + "torsion_stiffness_scale: must be finite and > 0";
    }
    if (!(sc.friction_coefficient >= 0.0) || !std::isfinite(sc.friction_coefficient)) {
      return where + "friction_coefficient: must be finite and >= 0";
    }
    for (int k = 0; k < static_cast<int>(sc.tendons.size()); ++k) {
      const TendonCorrection& t = sc.tendons[k];
      const std::string at = "[" + std::to_string(k) + "]";
      if (!std::isfinite(t.zero_offset_mm))
        return where + "tendon_zero_offset_mm" + at + ": not finite";
      if (!(t.compliance_mm_per_N >= 0.0) || !std::isfinite(t.compliance_mm_per_N)) {
        return where + "tendon_compliance_mm_per_N" + at + ": must be finite and >= 0";
      }
      if (!(t.pretension_N >= 0.0) || !std::isfinite(t.pretension_N)) {
        return where + "tendon_pretension_N" + at + ": must be finite and >= 0";
      }
      if (!std::isfinite(t.angle_offset_deg))
        return where + "tendon_angle_offset_deg" + at + ": not finite";
      if (!std::isfinite(t.radial_offset_mm) || !(correctedTendonOffset_mm(desc, j, k) > 0.0)) {
        return where + "tendon_radial_offset_mm" + at +
               ": must be finite and leave the hole off the axis (offset + correction > 0)";
      }
    }
  }
  const double g2 = desc.gravity_direction[0] * desc.gravity_direction[0] +
                    desc.gravity_direction[1] * desc.gravity_direction[1] +
                    desc.gravity_direction[2] * desc.gravity_direction[2];
  if (!(g2 > 1e-12) || !std::isfinite(g2))
    return "model.gravity_direction: must be a non-zero vector";
  return "";
}

}  // namespace endo::host::mechanics
