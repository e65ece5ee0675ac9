// Internal to the Cosserat solver (not installed): the prepared model a shooting integration
// reads, and the shooting map itself. cosserat_shooting.cpp implements them; cosserat.cpp (the
// Newton / complementarity solve) calls them.
#pragma once

#include <ceres/jet.h>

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

/// Derivative directions carried by one forward-mode pass of the shooting map: Jacobians
/// with more columns (3 moments + the taut tendons) take several passes.
constexpr int kJetWidth = 4;
/// The dual number of those passes (value and kJetWidth directional derivatives).
using Jet = ceres::Jet<double, kJetWidth>;

/// What one shooting integration yields, in the scalar type of the pass (double, or Jet for
/// exact derivatives).
template <typename T>
struct ShotOutputT {
  Eigen::Matrix<T, 3, 1> tip_moment_residual_Nmm = Eigen::Matrix<T, 3, 1>::Zero();
  std::array<T, kMaxTotalTendons> length_mm{};
  Eigen::Matrix<T, 3, 1> tip_position_mm = Eigen::Matrix<T, 3, 1>::Zero();
  Eigen::Matrix<T, 3, 3> tip_rotation = Eigen::Matrix<T, 3, 3>::Identity();
  double min_clearance_mm = 0;  ///< smallest axial gap between neighbouring disc rims
};

/// The double pass, with the tip as a frame.
struct ShotOutput : ShotOutputT<double> {
  Frame tip = Frame::Identity();
};

/**
 * One base-to-tip integration for a base moment and the tendons' tensions at the base plate
 * (the shooting map). False when the rod equations break down.
 */
bool shoot(const Model& model, const Vec3& base_moment_Nmm, const double* tau, ShotOutput& out,
           const Recorder* rec);

/**
 * The same integration on dual numbers (the same template code as shoot()): seeding the
 * derivative parts of the base moment and tensions gives the exact directional derivatives
 * of every output. The strains at each gap start, an implicit function of the resultants
 * (M5), are solved in double and then differentiated by one Newton step on the dual numbers
 * (implicit function theorem).
 */
bool shootJet(const Model& model, const Eigen::Matrix<Jet, 3, 1>& base_moment_Nmm, const Jet* tau,
              ShotOutputT<Jet>& out);

}  // namespace endo::host::mechanics::detail
