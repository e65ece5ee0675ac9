// TipPredictor: the shape models behind one stateful call (see tip_predictor.hpp).
#include "endo/host/mechanics/tip_predictor.hpp"

#include <cmath>
#include <utility>

#include "endo/host/mechanics/corrections.hpp"
#include "endo/host/mechanics/pcc.hpp"

namespace endo::host::mechanics {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

// A change below this is no motion (float round-off of a repeated command), mm.
constexpr double kMotionThreshold_mm = 1e-9;

TipPrediction invalid(const std::string& message) {
  TipPrediction p;
  p.status = SolveStatus::kInvalidInput;
  p.message = message;
  return p;
}

}  // namespace

TipPredictor::TipPredictor(RobotDescription desc, ShapeModel model, TipPredictorOptions options)
    : desc_(std::move(desc)), model_(model), options_(std::move(options)) {
  cosserat_ = options_.cosserat;
  if (model_ == ShapeModel::kCosserat && validateForCosserat(desc_).empty()) {
    cosserat_model_ = buildCosseratModel(desc_);
  }
  cosserat_.record_samples = options_.record_shape;
}

void TipPredictor::reset() {
  warm_ = CosseratWarmStart{};
  last_command_mm_ = TendonValues{};
  motion_sign_ = TendonValues{};
  has_last_command_ = false;
}

TipPrediction TipPredictor::predictFromDisplacements(const TendonValues& displacements_mm) {
  for (int i = 0; i < desc_.core.segment_count; ++i) {
    for (int k = 0; k < desc_.core.segments[i].tendon_count; ++k) {
      if (!std::isfinite(displacements_mm(i, k))) {
        return invalid("displacements_mm[" + std::to_string(i) + "][" + std::to_string(k) +
                       "]: not finite");
      }
    }
  }
  const std::string bad = validateCorrections(desc_);
  if (!bad.empty()) return invalid(bad);
  // Friction history: the direction each tendon last moved in; a tendon that did not move
  // keeps its previous direction (it still rests on the same side of its friction band).
  for (int i = 0; i < desc_.core.segment_count; ++i) {
    for (int k = 0; k < desc_.core.segments[i].tendon_count; ++k) {
      const double change = has_last_command_ ? displacements_mm(i, k) - last_command_mm_(i, k)
                                              : displacements_mm(i, k);
      if (change > kMotionThreshold_mm) motion_sign_(i, k) = 1.0;
      if (change < -kMotionThreshold_mm) motion_sign_(i, k) = -1.0;
    }
  }
  last_command_mm_ = displacements_mm;
  has_last_command_ = true;
  return model_ == ShapeModel::kCosserat ? predictCosserat(displacements_mm)
                                         : predictCc(displacements_mm);
}

TipPrediction TipPredictor::predictFromPose(const Pose& pose, Mapping mapping) {
  TendonPulls pulls{};
  const MappingStatus status = tendonPulls(mapping, desc_.core, pose, pulls);
  if (status != MappingStatus::kOk) {
    return invalid(std::string("mapping ") + mappingName(mapping) +
                   " cannot serve this robot (status " + std::to_string(static_cast<int>(status)) +
                   ")");
  }
  return predictFromDisplacements(fromPulls(pulls));
}

TipPrediction TipPredictor::predictCc(const TendonValues& displacements_mm) const {
  const CcInverse inv = ccPoseFromDisplacements(desc_, displacements_mm);
  TipPrediction p;
  p.status = SolveStatus::kOk;
  p.pose = inv.pose;
  p.slack_mm = inv.slack_mm;
  p.residual = inv.residual_mm;
  const bool pcc = model_ == ShapeModel::kPiecewiseConstantCurvature;
  if (options_.record_shape) {
    p.shape =
        pcc ? pccForwardKinematics(desc_.core, inv.pose) : forwardKinematics(desc_.core, inv.pose);
    p.tip = p.shape.tip;
  } else {
    p.tip = pcc ? pccTipFrame(desc_.core, inv.pose) : tipFrame(desc_.core, inv.pose);
  }
  p.message = inv.residual_mm > 0.0
                  ? "pulls beyond constant curvature by " + std::to_string(inv.residual_mm) + " mm"
                  : "ok";
  return p;
}

TipPrediction TipPredictor::predictCosserat(const TendonValues& displacements_mm) {
  CosseratOptions options = cosserat_;
  options.tendon_motion_sign = motion_sign_;
  const std::string bad = validateForCosserat(desc_);
  if (!bad.empty()) return invalid(bad);
  const CosseratResult r = solveDisplacements(cosserat_model_, displacements_mm, options, &warm_);
  TipPrediction p;
  p.status = r.status;
  p.message = r.message;
  p.residual = r.residual;
  p.iterations = r.iterations;
  if (!r.ok()) return p;
  p.tip = r.frames.tip;
  p.tensions_N = r.tensions_N;
  p.slack_mm = r.slack_mm;
  if (options_.record_shape) p.shape = r.frames;
  return p;
}

Eigen::Matrix3d rotationFromVector_deg(const Eigen::Vector3d& rotation_deg) {
  const double angle = rotation_deg.norm() * kDegToRad;
  if (!(angle > 1e-15)) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rotation_deg.normalized()).toRotationMatrix();
}

Eigen::Matrix3d trackerBaseRotation(const TrackerPlacement& tracker) {
  return rotationFromVector_deg(Eigen::Vector3d(
      tracker.base_rotation_deg[0], tracker.base_rotation_deg[1], tracker.base_rotation_deg[2]));
}

Frame trackerFrame(const RobotDescription& desc, const Frame& tip) {
  const TrackerPlacement& t = desc.tracker;
  Frame base = Frame::Identity();
  base.linear() = trackerBaseRotation(t);
  base.translation() =
      Eigen::Vector3d(t.base_position_mm[0], t.base_position_mm[1], t.base_position_mm[2]);
  Frame marker = Frame::Identity();
  marker.translation() =
      Eigen::Vector3d(t.marker_offset_mm[0], t.marker_offset_mm[1], t.marker_offset_mm[2]);
  return base * tip * marker;
}

Eigen::Vector3d trackerPoint(const RobotDescription& desc, const Frame& tip) {
  return trackerFrame(desc, tip).translation();
}

}  // namespace endo::host::mechanics
