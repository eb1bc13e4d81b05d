// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/solver/uncertainty.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "regcal/core/rigid3.h"

namespace regcal {

UncertaintyReport AnalyseUncertainty(const Eigen::Matrix<double, 6, 6>& covariance,
                                     double weak_rotation_deg, double weak_translation_m) {
  UncertaintyReport out;
  out.weak_rotation_deg = weak_rotation_deg;
  out.weak_translation_m = weak_translation_m;
  for (int block = 0; block < 2; ++block) {
    const Eigen::Matrix3d c = covariance.block<3, 3>(3 * block, 3 * block);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c);
    std::array<PrincipalAxis, 3>& axes =
        block == 0 ? out.rotation_principal : out.translation_principal;
    for (int i = 2, k = 0; i >= 0; --i, ++k) {
      double sigma = std::sqrt(std::max(0.0, eig.eigenvalues()[i]));
      if (block == 0) sigma *= 180.0 / kPi;
      Eigen::Vector3d axis = eig.eigenvectors().col(i);
      int largest = 0;
      axis.cwiseAbs().maxCoeff(&largest);
      if (axis[largest] < 0) axis = -axis;
      axes[k].axis_in_camera = axis;
      axes[k].std_dev = std::isfinite(sigma) ? sigma : 0.0;
      if (sigma > (block == 0 ? weak_rotation_deg : weak_translation_m))
        out.weak_directions.push_back({block == 0, axes[k]});
    }
  }
  return out;
}

}  // namespace regcal
