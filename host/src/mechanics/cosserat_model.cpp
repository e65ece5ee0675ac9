// The Cosserat model's parameters from a robot description, corrections applied (see
// cosserat_model.hpp; docs/mechanics.md section 1).
#include "endo/host/mechanics/cosserat_model.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "endo/host/mechanics/corrections.hpp"

namespace endo::host::mechanics {

namespace {

using Vec3 = Eigen::Vector3d;

bool positiveFinite(double x) { return x > 0.0 && std::isfinite(x); }
bool nonNegativeFinite(double x) { return x >= 0.0 && std::isfinite(x); }

// Straight-spine shortening of tendon a per newton in tendon b (both crossing segments
// 0..min(ends)): axial compression 1/EA plus bending r_a . r_b / EI per unit gap length
// (from K_bt u = -sum tau r x e3 and |w_a| = v_z + (u x r_a)_z, docs/mechanics.md M5).
double straightCoupling_mm_per_N(const CosseratModel& m, const CosseratTendon& a,
                                 const CosseratTendon& b) {
  double c = 0;
  for (int j = 0; j <= std::min(a.segment, b.segment); ++j) {
    const CosseratSegment& seg = m.segments[j];
    const double gaps_mm = seg.discs * seg.gap_mm;
    c += gaps_mm * (1.0 / seg.kse.z() + a.r_mm.dot(b.r_mm) / seg.kbt.x());
  }
  return c;
}

}  // namespace

double restTendonLength_mm(const RobotDescription& desc, int segment) {
  double length = 0;
  for (int j = 0; j <= segment && j < desc.core.segment_count; ++j) {
    length += segmentLength_mm(desc.core.segments[j]);
  }
  return length;
}

std::string validateForCosserat(const RobotDescription& desc) {
  const int n = desc.core.segment_count;
  if (n < 1 || n > kMaxSegments)
    return "segments: count must be 1.." + std::to_string(kMaxSegments);
  if (static_cast<int>(desc.physics.size()) != n) return "physics: one entry per segment needed";
  for (int j = 0; j < n; ++j) {
    const std::string where = "segments[" + std::to_string(j) + "].";
    const SegmentConfig& sc = desc.core.segments[j];
    const SegmentPhysics& ph = desc.physics[j];
    if (sc.disc_count < 1) return where + "disc_count: must be >= 1";
    if (sc.tendon_count > kMaxTendons) return where + "tendons: too many";
    if (!(sc.gap_mm > 0.0f)) return where + "gap_mm: must be > 0";
    if (!(sc.disc_height_mm >= 0.0f)) return where + "disc_height_mm: must be >= 0";
    if (!nonNegativeFinite(ph.disc_mass_g)) return where + "disc_mass_g: must be >= 0";
    const BackboneStiffness& k = ph.backbone;
    if (!(k.youngs_modulus_mpa > 0.0) || !(k.shear_modulus_mpa > 0.0) || !(k.area_mm2 > 0.0) ||
        !(k.bending_inertia_mm4 > 0.0) || !(k.polar_inertia_mm4 > 0.0)) {
      return where + "backbone: E, G, A, I and J must all be > 0";
    }
    for (int t = 0; t < sc.tendon_count; ++t) {
      if (!(sc.tendons[t].offset_mm >= 0.0f) || !std::isfinite(sc.tendons[t].angle_rad)) {
        return where + "tendons[" + std::to_string(t) + "]: bad offset or angle";
      }
    }
  }
  return validateCorrections(desc);
}

std::string validateCosseratModel(const CosseratModel& m) {
  if (m.segment_count < 1 || m.segment_count > kMaxSegments) return "segment_count: 1..6";
  for (int j = 0; j < m.segment_count; ++j) {
    const CosseratSegment& s = m.segments[j];
    const std::string where = "segments[" + std::to_string(j) + "].";
    if (s.discs < 1) return where + "discs: must be >= 1";
    if (!positiveFinite(s.gap_mm)) return where + "gap_mm: must be > 0";
    if (!nonNegativeFinite(s.disc_mm)) return where + "disc_mm: must be >= 0";
    for (int a = 0; a < 3; ++a) {
      if (!positiveFinite(s.kse(a)) || !positiveFinite(s.kbt(a))) {
        return where + "kse, kbt: every stiffness must be finite and > 0";
      }
    }
    if (!nonNegativeFinite(s.disc_mass_g)) return where + "disc_mass_g: must be >= 0";
    if (!nonNegativeFinite(s.friction_coefficient)) {
      return where + "friction_coefficient: must be >= 0";
    }
  }
  for (int i = 0; i < m.tendon_count; ++i) {
    const CosseratTendon& t = m.tendons[i];
    const std::string where = "tendons[" + std::to_string(i) + "].";
    if (!t.r_mm.allFinite()) return where + "r_mm: not finite";
    if (!std::isfinite(t.zero_offset_mm) || !std::isfinite(t.pretension_pull_mm)) {
      return where + "zero_offset_mm, pretension_pull_mm: not finite";
    }
    if (!nonNegativeFinite(t.stretch_mm_per_N)) return where + "stretch_mm_per_N: must be >= 0";
    if (!positiveFinite(t.compliance_mm_per_N)) return where + "compliance_mm_per_N: must be > 0";
  }
  return "";
}

CosseratModel buildCosseratModel(const RobotDescription& desc) {
  CosseratModel m;
  m.segment_count = desc.core.segment_count;
  for (int j = 0; j < m.segment_count; ++j) {
    const SegmentConfig& sc = desc.core.segments[j];
    const SegmentPhysics& ph = desc.physics[j];
    const SegmentCorrection& corr = segmentCorrection(desc, j);
    CosseratSegment& seg = m.segments[j];
    seg.discs = sc.disc_count;
    seg.gap_mm = sc.gap_mm;
    seg.disc_mm = sc.disc_height_mm;
    const BackboneStiffness& k = ph.backbone;
    const double ga = k.shearStiffness() * corr.axial_stiffness_scale;
    seg.kse = Vec3(ga, ga, k.axialStiffness() * corr.axial_stiffness_scale);
    const double ei = k.bendingStiffness() * corr.bending_stiffness_scale;
    seg.kbt = Vec3(ei, ei, k.torsionStiffness() * corr.torsion_stiffness_scale);
    seg.disc_mass_g = ph.disc_mass_g;
    seg.rim_radius_mm = 0.5 * ph.disc_diameter_mm;
    seg.friction_coefficient = corr.friction_coefficient;
  }
  int n = 0;
  for (int j = 0; j < m.segment_count; ++j) {
    const SegmentConfig& sc = desc.core.segments[j];
    m.first_tendon[j] = n;
    for (int k = 0; k < sc.tendon_count; ++k) {
      CosseratTendon& t = m.tendons[n++];
      const TendonCorrection& tc = tendonCorrection(desc, j, k);
      t.segment = j;
      t.index = k;
      const double r = correctedTendonOffset_mm(desc, j, k);
      const double beta = correctedTendonAngle_rad(desc, j, k);
      t.r_mm = Vec3(r * std::cos(beta), r * std::sin(beta), 0.0);
      t.rest_length_mm = restTendonLength_mm(desc, j);
      t.zero_offset_mm = tc.zero_offset_mm;
      t.stretch_mm_per_N = tc.compliance_mm_per_N;
    }
  }
  m.first_tendon[m.segment_count] = n;
  m.tendon_count = n;
  // Compliances and the pretension pulls need every tendon's geometry: a second pass.
  for (int a = 0; a < n; ++a) {
    CosseratTendon& t = m.tendons[a];
    t.compliance_mm_per_N = straightCoupling_mm_per_N(m, t, t) + t.stretch_mm_per_N;
    // The pull that holds every tendon at its pretension on the straight spine (linear:
    // shortening = sum_b C_ab p_b, plus the tendon's own stretch).
    const double p = tendonCorrection(desc, t.segment, t.index).pretension_N;
    t.pretension_pull_mm = t.stretch_mm_per_N * p;
    for (int b = 0; b < n; ++b) {
      const CosseratTendon& o = m.tendons[b];
      t.pretension_pull_mm += straightCoupling_mm_per_N(m, t, o) *
                              tendonCorrection(desc, o.segment, o.index).pretension_N;
    }
  }
  const Vec3 g(desc.gravity_direction[0], desc.gravity_direction[1], desc.gravity_direction[2]);
  if (g.norm() > 0.0) {
    m.mounting = Eigen::Quaterniond::FromTwoVectors(-Vec3::UnitZ(), g).toRotationMatrix();
  }
  return m;
}

}  // namespace endo::host::mechanics
