// Internal to the Cosserat solver (not installed): the prepared model a shooting integration
// reads, and the shooting map itself. cosserat_shooting.cpp implements them; cosserat.cpp (the
// Newton / complementarity solve) calls them.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "endo/host/kinematics.hpp"
#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/mechanics/cosserat_model.hpp"

namespace endo::host::mechanics::detail {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// A segment with its loads for one solve.
struct SegmentModel : CosseratSegment {
  Vec3 disc_weight_N = Vec3::Zero();  ///< m g in the base frame
};

/// Everything a shooting integration needs, prepared once per solve from a CosseratModel and
/// the options (loads into the base frame, disc weights, friction directions): the one
/// preparation step both drives share.
struct Model {
  int segment_count = 0;
  std::array<SegmentModel, kMaxSegments> segments{};
  int tendon_count = 0;
  std::array<CosseratTendon, kMaxTotalTendons> tendons{};
  std::array<int, kMaxSegments + 1> first_tendon{};
  Vec3 tip_force_N = Vec3::Zero();     ///< base frame
  Vec3 tip_moment_Nmm = Vec3::Zero();  ///< base frame
  Vec3 base_force_N = Vec3::Zero();    ///< composite N(0) = F_tip + sum of weights (M3)
  int steps_per_gap = 2;
  double total_length_mm = 0;
  double moment_scale_Nmm = 1;  ///< EI / L: a moment that bends the spine by ~1 rad
  /// Capstan friction (M11): sign of each tendon's last motion times nothing else; friction is
  /// on when some segment has a coefficient and some tendon a direction.
  std::array<double, kMaxTotalTendons> friction_sign{};
  bool friction = false;
};

/// Prepares a model for one solve (loads into the base frame, weights, friction directions).
Model prepareModel(const CosseratModel& params, const CosseratOptions& options);

/// Composite base moment of the straight spine under the external loads: the cold guess.
Vec3 straightBaseMoment(const Model& m);

/// Where a recording pass writes the shape (either may be null).
struct Recorder {
  std::vector<BackboneSample>* samples = nullptr;
  SpineFrames* frames = nullptr;
};

/// What one shooting integration yields.
struct ShotOutput {
  Vec3 tip_moment_residual_Nmm = Vec3::Zero();
  std::array<double, kMaxTotalTendons> length_mm{};
  Frame tip = Frame::Identity();
  double min_clearance_mm = 0;  ///< smallest axial gap between neighbouring disc rims
};

/**
 * One base-to-tip integration for a base moment and the tendons' tensions at the base plate
 * (the shooting map). False when the rod equations break down.
 */
bool shoot(const Model& model, const Vec3& base_moment_Nmm, const double* tau, ShotOutput& out,
           const Recorder* rec);

}  // namespace endo::host::mechanics::detail
