// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// The weak directions of a solved pose (docs/design.md, "File formats",
// calibration.json's "uncertainty"): the principal axes of the rotation and
// translation blocks of its covariance, and those whose 1-sigma exceeds a
// threshold, the directions the regions leave undetermined.
#pragma once

#include <Eigen/Core>

#include "regcal/core/calibration_report.h"

namespace regcal {

// covariance: rotation about the camera x y z axes (radians), then
// translation (metres). Each 3x3 block's eigen decomposition C = V diag(l) V^T
// gives the axes V (largest l first) and their 1-sigma sqrt(max(l, 0))
// (degrees for the rotation).
UncertaintyReport AnalyseUncertainty(const Eigen::Matrix<double, 6, 6>& covariance,
                                     double weak_rotation_deg = 0.2,
                                     double weak_translation_m = 0.05);

}  // namespace regcal
