// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// A Gaussian prior on the pose (maximum a posteriori instead of maximum
// likelihood), for recordings whose regions leave some direction of the pose
// weakly determined (a road seen nearly edge-on fixes the camera's height and
// tilt but hardly its position along the road): the user's start, known to
// within sigma_R and sigma_c, holds those directions instead of the noise.
//
// Parameters as in the region costs: R = exp([omega]x) R0, t' the normalised
// translation; the camera centre in the normalised lidar frame is
// c' = -R^T t' (normalisation X' = s3 (X - c3), so c' - c'_p = s3 (c - c_p)).
// Residuals (6):
//   r_rot   = a_R (omega - omega_p),  omega_p = log(R_p R0^T)
//             (first order in the difference, exact enough within the few
//             degrees a start may be off)
//   r_centre = a_c (c' - c'_p)
// with a_R = u / sigma_R (radians) and a_c = u / (s3 sigma_c): u is the
// standard deviation of one region residual, so that the prior weighs as a
// measurement of the pose with those standard deviations.
#pragma once

#include <Eigen/Core>

#include "regcal/solver/rotation.h"

namespace regcal {

struct PosePriorCost {
  PosePriorCost(const Eigen::Matrix3d& r0, const Eigen::Vector3d& omega_prior,
                const Eigen::Vector3d& centre_prior_normalised, double rotation_weight,
                double centre_weight)
      : r0_(r0),
        omega_prior_(omega_prior),
        centre_prior_(centre_prior_normalised),
        rotation_weight_(rotation_weight),
        centre_weight_(centre_weight) {}

  template <typename T>
  bool operator()(const T* omega, const T* t, T* residual) const {
    for (int i = 0; i < 3; ++i) residual[i] = T(rotation_weight_) * (omega[i] - T(omega_prior_[i]));
    // R^T t' = R0^T (exp(omega)^T t'), row-major exp(omega).
    T r[9];
    RotationVectorToMatrix(omega, r);
    T u[3];
    for (int i = 0; i < 3; ++i) u[i] = r[i] * t[0] + r[3 + i] * t[1] + r[6 + i] * t[2];
    for (int i = 0; i < 3; ++i) {
      const T centre = -(T(r0_(0, i)) * u[0] + T(r0_(1, i)) * u[1] + T(r0_(2, i)) * u[2]);
      residual[3 + i] = T(centre_weight_) * (centre - T(centre_prior_[i]));
    }
    return true;
  }

 private:
  Eigen::Matrix3d r0_;
  Eigen::Vector3d omega_prior_, centre_prior_;
  double rotation_weight_, centre_weight_;
};

}  // namespace regcal
