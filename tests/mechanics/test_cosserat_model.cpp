// The model corrections of the Cosserat solve (CosseratModel): each has the expected sign and
// size on a case checkable by hand, and the defaults change nothing.
#include <gtest/gtest.h>

#include <cmath>

#include "endo/host/mechanics/cosserat.hpp"
#include "endo/host/mechanics/cosserat_model.hpp"
#include "endo/host/workspace.hpp"
#include "test_robot.hpp"

namespace endo::host::mechanics {
namespace {

using testing::endoLike;
using Vec3 = Eigen::Vector3d;

CosseratOptions noGravity() {
  CosseratOptions o;
  o.gravity_mps2.setZero();
  return o;
}

// Corrections sized for the robot's tendon counts, all at their defaults.
RobotDescription withCorrections(RobotDescription d) {
  d.corrections.resize(d.core.segment_count);
  for (int j = 0; j < d.core.segment_count; ++j) {
    d.corrections[j].tendons.resize(d.core.segments[j].tendon_count);
  }
  return d;
}

double segmentBend(const CosseratResult& r, int segment) {
  return Eigen::AngleAxisd(r.frames.segment_ends[segment].linear()).angle();
}

TEST(CosseratModel, DefaultCorrectionsChangeNothing) {
  const RobotDescription plain = endoLike(3);
  const RobotDescription corrected = withCorrections(plain);
  TendonValues q;
  q(0, 0) = 2.0, q(1, 1) = 1.0, q(2, 3) = 3.0;
  const CosseratResult a = solveDisplacements(plain, q, CosseratOptions{});
  const CosseratResult b = solveDisplacements(corrected, q, CosseratOptions{});
  ASSERT_TRUE(a.ok() && b.ok()) << a.message << b.message;
  EXPECT_EQ(a.frames.tip.translation(), b.frames.tip.translation());
  EXPECT_EQ(a.tensions_N(2, 3), b.tensions_N(2, 3));
  EXPECT_TRUE(buildCosseratModel(plain).mounting.isIdentity(0.0));
}

TEST(CosseratModel, ZeroOffsetAddsToTheCommand) {
  RobotDescription d = withCorrections(endoLike(2));
  d.corrections[1].tendons[2].zero_offset_mm = 0.7;
  TendonValues q, shifted;
  q(0, 0) = 1.0, q(1, 2) = 1.3;
  shifted = q;
  shifted(1, 2) += 0.7;
  const CosseratResult a = solveDisplacements(d, q, CosseratOptions{});
  const CosseratResult b = solveDisplacements(endoLike(2), shifted, CosseratOptions{});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LT((a.frames.tip.translation() - b.frames.tip.translation()).norm(), 1e-9);
}

TEST(CosseratModel, StiffnessScalesDivideTheirStrain) {
  RobotDescription d = withCorrections(endoLike(1));
  TendonValues t;
  t(0, 0) = 0.5;
  const CosseratResult base = solveTensions(d, t, noGravity());
  d.corrections[0].bending_stiffness_scale = 2.0;
  const CosseratResult stiff = solveTensions(d, t, noGravity());
  ASSERT_TRUE(base.ok() && stiff.ok());
  // Every gap an arc of kappa = tau r / EI (docs/mechanics.md): twice the EI, half the bend.
  const double ei = d.physics[0].backbone.bendingStiffness();
  EXPECT_NEAR(segmentBend(base, 0), 5 * 6.0 * 0.5 * 5.5 / ei, 1e-9);
  EXPECT_NEAR(segmentBend(stiff, 0), 5 * 6.0 * 0.5 * 5.5 / (2 * ei), 1e-9);
  // Four equal tensions: pure compression 4 tau L_gaps / EA; three times the EA, a third.
  d.corrections[0].bending_stiffness_scale = 1.0;
  for (int k = 0; k < 4; ++k) t(0, k) = 0.5;
  const double ea = d.physics[0].backbone.axialStiffness();
  const CosseratResult soft = solveTensions(d, t, noGravity());
  d.corrections[0].axial_stiffness_scale = 3.0;
  const CosseratResult hard = solveTensions(d, t, noGravity());
  ASSERT_TRUE(soft.ok() && hard.ok());
  EXPECT_NEAR(50.0 - soft.frames.tip.translation().z(), 4 * 0.5 * 30.0 / ea, 1e-9);
  EXPECT_NEAR(50.0 - hard.frames.tip.translation().z(), 4 * 0.5 * 30.0 / (3 * ea), 1e-9);
  // Torsion: twist T L_gaps / (GJ s).
  d.corrections[0].axial_stiffness_scale = 1.0;
  d.corrections[0].torsion_stiffness_scale = 4.0;
  CosseratOptions o = noGravity();
  const double gj = d.physics[0].backbone.torsionStiffness();
  o.tip_moment_Nmm = Vec3(0, 0, 0.2 * gj / 30.0);
  const CosseratResult twist = solveTensions(d, TendonValues{}, o);
  ASSERT_TRUE(twist.ok());
  EXPECT_NEAR(Eigen::AngleAxisd(twist.frames.tip.linear()).angle(), 0.2 / 4.0, 1e-9);
}

TEST(CosseratModel, HoleOffsetsMoveTheBend) {
  RobotDescription d = withCorrections(endoLike(1));
  TendonValues t;
  t(0, 0) = 0.5;
  const CosseratResult base = solveTensions(d, t, noGravity());
  // The hole really at 90 deg: the same tension bends towards +Y instead of +X.
  d.corrections[0].tendons[0].angle_offset_deg = 90;
  const CosseratResult turned = solveTensions(d, t, noGravity());
  ASSERT_TRUE(base.ok() && turned.ok());
  const Vec3 p = base.frames.tip.translation(), q = turned.frames.tip.translation();
  EXPECT_GT(p.x(), 1.0);
  EXPECT_NEAR(q.x(), -p.y(), 1e-6);  // float tendon angles: ~1e-7 relative
  EXPECT_NEAR(q.y(), p.x(), 1e-6);
  // 1 mm further out: kappa = tau (r + 1) / EI.
  d.corrections[0].tendons[0].angle_offset_deg = 0;
  d.corrections[0].tendons[0].radial_offset_mm = 1.0;
  const CosseratResult out = solveTensions(d, t, noGravity());
  ASSERT_TRUE(out.ok());
  const double ei = d.physics[0].backbone.bendingStiffness();
  EXPECT_NEAR(segmentBend(out, 0), 5 * 6.0 * 0.5 * 6.5 / ei, 1e-9);
}

TEST(CosseratModel, TendonStretchTakesUpPartOfThePull) {
  RobotDescription d = withCorrections(endoLike(1));
  TendonValues q;
  q(0, 0) = 1.0;
  const CosseratResult rigid = solveDisplacements(d, q, noGravity());
  d.corrections[0].tendons[0].compliance_mm_per_N = 0.2;
  const CosseratResult stretchy = solveDisplacements(d, q, noGravity());
  ASSERT_TRUE(rigid.ok() && stretchy.ok());
  // The path shortens by the pull minus the stretch c tau, exactly (taut tendon).
  EXPECT_NEAR(stretchy.length_change_mm(0, 0), 1.0 - 0.2 * stretchy.tensions_N(0, 0), 1e-8);
  EXPECT_NEAR(rigid.length_change_mm(0, 0), 1.0, 1e-8);
  EXPECT_LT(stretchy.tensions_N(0, 0), rigid.tensions_N(0, 0));
  EXPECT_LT(segmentBend(stretchy, 0), segmentBend(rigid, 0));
}

TEST(CosseratModel, PretensionIsHeldAtTheZeroCommand) {
  RobotDescription d = withCorrections(endoLike(1));
  for (auto& t : d.corrections[0].tendons) t.pretension_N = 0.8, t.compliance_mm_per_N = 0.05;
  const CosseratResult r = solveDisplacements(d, TendonValues{}, noGravity());
  ASSERT_TRUE(r.ok()) << r.message;
  // Four equal tendons on the straight spine: straight, each at its pretension, the spine
  // compressed by 4 p L_gaps / EA.
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(r.tensions_N(0, k), 0.8, 1e-7);
  const double ea = d.physics[0].backbone.axialStiffness();
  EXPECT_NEAR(r.frames.tip.translation().z(), 50.0 - 4 * 0.8 * 30.0 / ea, 1e-7);
  EXPECT_NEAR(r.frames.tip.translation().head<2>().norm(), 0.0, 1e-6);  // float hole angles
}

TEST(CosseratModel, GravityDirectionMountsTheBase) {
  RobotDescription lying = endoLike(2);
  lying.gravity_direction[0] = 1, lying.gravity_direction[1] = 0, lying.gravity_direction[2] = 0;
  CosseratOptions sideways;
  sideways.gravity_mps2 = Vec3(9.81, 0, 0);
  const CosseratResult a = solveTensions(lying, TendonValues{}, CosseratOptions{});
  const CosseratResult b = solveTensions(endoLike(2), TendonValues{}, sideways);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_GT(a.frames.tip.translation().x(), 1.0);  // sags along +X of the base
  EXPECT_LT((a.frames.tip.translation() - b.frames.tip.translation()).norm(), 1e-9);
}

// Capstan friction on one tendon of a 1-segment spine made inextensible and unshearable:
// the composite moment vanishes, so kappa(s) = tau(s) r / EI, and tau' = -sign mu kappa tau.
// Then 1/tau = 1/tau0 + sign mu r s / EI and the bend is theta = ln(1 + sign mu r tau0 S/EI) /
// (sign mu) over the gap length S: less than tau0 r S / EI when pulling in, more when letting
// out.
TEST(CosseratModel, FrictionFollowsTheCapstanLaw) {
  RobotDescription d = withCorrections(endoLike(1));
  d.corrections[0].friction_coefficient = 0.3;
  CosseratModel m = buildCosseratModel(d);
  m.segments[0].kse *= 1e6;
  CosseratOptions o = noGravity();
  o.steps_per_gap = 8;
  TendonValues t;
  t(0, 0) = 0.5;
  const double ei = m.segments[0].kbt.x(), r = 5.5, S = 30.0, mu = 0.3;
  const double free_bend = 0.5 * r * S / ei;
  for (double sign : {1.0, -1.0}) {
    o.tendon_motion_sign(0, 0) = sign;
    const CosseratResult res = solveTensions(m, t, o);
    ASSERT_TRUE(res.ok()) << res.message;
    const double expected = std::log(1.0 + sign * mu * r * 0.5 * S / ei) / (sign * mu);
    // The wrap rate is |u_perp| smoothed by 1e-6 /mm (cosserat_shooting.cpp): it under-counts
    // the wrap by 1e-6 S, i.e. the bend by about mu 1e-6 S = 1e-5 relative.
    EXPECT_NEAR(segmentBend(res, 0), expected, 2e-5 * expected) << sign;
    EXPECT_GT(std::abs(segmentBend(res, 0) - free_bend), 50 * 2e-5 * expected);
    EXPECT_TRUE(sign > 0 ? segmentBend(res, 0) < free_bend : segmentBend(res, 0) > free_bend);
  }
}

// Hysteresis: the same displacement reached by pulling in and by letting out gives two shapes,
// the frictionless one between them.
TEST(CosseratModel, FrictionGivesTwoShapesForOneCommand) {
  RobotDescription d = withCorrections(endoLike(2));
  for (auto& c : d.corrections) c.friction_coefficient = 0.2;
  TendonValues q;
  q(1, 0) = 3.0;
  CosseratOptions o;
  const CosseratResult none = solveDisplacements(d, q, o);
  o.tendon_motion_sign(1, 0) = 1;
  const CosseratResult in = solveDisplacements(d, q, o);
  o.tendon_motion_sign(1, 0) = -1;
  const CosseratResult out = solveDisplacements(d, q, o);
  ASSERT_TRUE(none.ok() && in.ok() && out.ok()) << in.message << out.message;
  const double x0 = none.frames.tip.translation().x(), xi = in.frames.tip.translation().x(),
               xo = out.frames.tip.translation().x();
  EXPECT_GT(std::abs(xi - xo), 0.1);  // millimetres apart
  EXPECT_LT(std::min(xi, xo), x0);
  EXPECT_GT(std::max(xi, xo), x0);
  // Pulling in needs more tension at the servo for the same tip (friction holds it back).
  EXPECT_GT(in.tensions_N(1, 0), out.tensions_N(1, 0));
}

TEST(CosseratModel, PerturbedModelsAreValidated) {
  CosseratModel m = buildCosseratModel(endoLike(1));
  EXPECT_TRUE(validateCosseratModel(m).empty());
  m.segments[0].kbt.x() = 0;
  const CosseratResult r = solveTensions(m, TendonValues{}, CosseratOptions{});
  EXPECT_EQ(r.status, SolveStatus::kInvalidInput);
  EXPECT_NE(r.message.find("segments[0].kse, kbt"), std::string::npos) << r.message;
}

// The paper mapping's compounded pulls along the workspace sequence, warm-started as
// `endo workspace` runs them: before the continuation in the load, motion 40 and 203 others of
// the 1728 ended in "no convergence in 60 iterations"; the first 120 motions must all solve.
TEST(CosseratModel, PaperMappingWorkspaceMotionsAllConverge) {
  const RobotDescription d = loadRobotDescription(defaultRobotPath());
  ExplorationOptions options;
  options.model = ShapeModel::kCosserat;
  options.mapping = Mapping::kPaper;
  CosseratWarmStart warm;
  int solved = 0, skipped = 0;
  for (long i = 0; i < 120; ++i) {
    const WorkspaceSample s = evaluatePose(d, explorationPose(d.core, options, i), options, &warm);
    if (s.below_base) {
      ++skipped;
      continue;
    }
    EXPECT_TRUE(s.solved) << "motion " << i << ": " << s.solve_message;
    solved += s.solved;
  }
  EXPECT_GT(solved, 100);
  EXPECT_LT(skipped, 20);
}

}  // namespace
}  // namespace endo::host::mechanics
