// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/solver/uncertainty.h"

#include <gtest/gtest.h>

#include <cmath>

#include "regcal/core/rigid3.h"

namespace regcal {
namespace {

// A covariance of known principal axes: the rotation block 1-sigma 0.5, 0.1
// and 0.05 deg about axes turned 30 deg about the camera's z axis, the
// translation block 0.2, 0.01, 0.001 m about the camera axes.
TEST(Uncertainty, PrincipalAxesAndWeakDirectionsOfAKnownCovariance) {
  const Eigen::Matrix3d v = RotationFromVector(Eigen::Vector3d(0, 0, DegToRad(30.0)));
  const Eigen::Vector3d rot_sigma_deg(0.5, 0.1, 0.05);
  Eigen::Matrix<double, 6, 6> c = Eigen::Matrix<double, 6, 6>::Zero();
  c.topLeftCorner<3, 3>() =
      v * rot_sigma_deg.unaryExpr([](double s) { return std::pow(DegToRad(s), 2); }).asDiagonal() *
      v.transpose();
  c.bottomRightCorner<3, 3>() = Eigen::Vector3d(0.001 * 0.001, 0.2 * 0.2, 0.01 * 0.01).asDiagonal();
  const UncertaintyReport u = AnalyseUncertainty(c);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(u.rotation_principal[k].std_dev, rot_sigma_deg[k], 1e-9);
    // The axis up to sign, its largest component positive.
    EXPECT_NEAR(std::abs(u.rotation_principal[k].axis_in_camera.dot(v.col(k))), 1.0, 1e-9);
    const Eigen::Vector3d& a = u.rotation_principal[k].axis_in_camera;
    int largest = 0;
    a.cwiseAbs().maxCoeff(&largest);
    EXPECT_GT(a[largest], 0.0);
  }
  EXPECT_NEAR(u.translation_principal[0].std_dev, 0.2, 1e-12);
  EXPECT_NEAR(u.translation_principal[0].axis_in_camera.y(), 1.0, 1e-12);
  EXPECT_NEAR(u.translation_principal[2].std_dev, 0.001, 1e-12);
  // Weak: above 0.2 deg and 5 cm: the 0.5 deg rotation and the 0.2 m translation.
  ASSERT_EQ(u.weak_directions.size(), 2u);
  EXPECT_TRUE(u.weak_directions[0].rotation);
  EXPECT_NEAR(u.weak_directions[0].axis.std_dev, 0.5, 1e-9);
  EXPECT_FALSE(u.weak_directions[1].rotation);
  EXPECT_NEAR(u.weak_directions[1].axis.std_dev, 0.2, 1e-12);
  // Other thresholds, other weak directions.
  EXPECT_EQ(AnalyseUncertainty(c, 0.01, 0.0001).weak_directions.size(), 6u);
}

}  // namespace
}  // namespace regcal
