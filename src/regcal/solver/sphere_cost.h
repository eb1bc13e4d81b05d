// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Residuals of one region in the sphere formulation (paper eqs. 10-12,
// SPEC §5.2), as a Ceres functor templated on the scalar.
#pragma once

#include <utility>

#include <Eigen/Core>

#include "regcal/moments/sphere_moments.h"
#include "regcal/solver/rotation.h"

namespace regcal {

// r_k(omega, t) = (R_k(R, t) - L_k) / scale, R = exp(omega) R0, where R_k is
// the lidar region's integral on the sphere (SphereRegionMoments over its
// outline cubature) and L_k the mask's (MaskSphereMoments).
struct SphereRegionCost {
  // `rotated` holds the cubature with its points multiplied by R0, and
  // `rotated_normal` = R0 n; the plane offset is unchanged by a rotation.
  SphereRegionCost(SphereCubature rotated, const Eigen::Vector3d& rotated_normal, double offset,
                   const Moments17& image_moments, double scale)
      : cubature_(std::move(rotated)),
        normal_(rotated_normal),
        offset_(offset),
        target_(image_moments),
        inv_scale_(1.0 / scale) {}

  template <typename T>
  bool operator()(const T* omega, const T* t, T* residuals) const {
    T r[9];
    RotationVectorToMatrix(omega, r);
    T m[kNumSphereMoments];
    SphereRegionMoments(cubature_, normal_, offset_, r, t, m);
    for (int k = 0; k < kNumSphereMoments; ++k) residuals[k] = (m[k] - target_[k]) * inv_scale_;
    return true;
  }

 private:
  SphereCubature cubature_;
  Eigen::Vector3d normal_;
  double offset_;
  Moments17 target_;
  double inv_scale_;
};

}  // namespace regcal
