/**
 * @file corrections.hpp
 * @brief The calibrated model corrections of a RobotDescription, read the same way by every
 *        model (constant curvature, PCC, Cosserat).
 *
 * RobotDescription::corrections may be empty (an uncalibrated robot) or hold segments whose
 * `tendons` vector is empty: both mean "no correction". These accessors hide that, so the
 * models never index a vector that is not there and the defaults exist once.
 */
#pragma once

#include <string>

#include "endo/host/robot_description.hpp"

namespace endo::host::mechanics {

/// Corrections of segment `segment` (the defaults when the description has none).
const SegmentCorrection& segmentCorrection(const RobotDescription& desc, int segment);

/// Corrections of tendon `tendon` of segment `segment` (the defaults when absent).
const TendonCorrection& tendonCorrection(const RobotDescription& desc, int segment, int tendon);

/// Angle of a tendon about the spine axis with its calibrated offset applied, rad.
double correctedTendonAngle_rad(const RobotDescription& desc, int segment, int tendon);

/// Radial distance of a tendon from the spine axis with its calibrated offset applied, mm.
double correctedTendonOffset_mm(const RobotDescription& desc, int segment, int tendon);

/**
 * Checks the corrections for values no model can use (sizes that disagree with the tendon
 * counts, non-finite numbers, a negative compliance, pretension or friction, a scale <= 0, a
 * radial offset that puts a hole on or through the axis, a zero gravity direction).
 * @return empty when usable, otherwise "FIELD: what is wrong".
 */
std::string validateCorrections(const RobotDescription& desc);

}  // namespace endo::host::mechanics
