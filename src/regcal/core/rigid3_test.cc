// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/core/rigid3.h"

#include <cmath>

#include <gtest/gtest.h>

#include "regcal/core/error.h"

namespace regcal {
namespace {

TEST(Rigid3d, ComposeInvertAndMatrixRoundTrip) {
  const Rigid3d a_from_b(RotationFromVector(Eigen::Vector3d(0.1, 0.2, -0.3)),
                         Eigen::Vector3d(1, 2, 3));
  const Rigid3d b_from_c(RotationFromVector(Eigen::Vector3d(-0.5, 0.0, 0.7)),
                         Eigen::Vector3d(-1, 0.5, 0));
  const Eigen::Vector3d p(0.3, -0.7, 2.0);
  EXPECT_LT(((a_from_b * b_from_c) * p - a_from_b * (b_from_c * p)).norm(), 1e-12);
  EXPECT_LT((a_from_b.Inverse() * (a_from_b * p) - p).norm(), 1e-12);
  const Rigid3d back = Rigid3d::FromMatrix4(a_from_b.ToMatrix4());
  EXPECT_LT(RotationErrorDeg(back, a_from_b), 1e-9);
  EXPECT_LT(TranslationError(back, a_from_b), 1e-12);
  // The camera centre c = -R^T t maps to the target origin.
  EXPECT_LT((a_from_b * a_from_b.TargetOriginInSource()).norm(), 1e-12);
}

TEST(Rigid3d, ErrorsFollowTheSpecDefinitions) {
  const Rigid3d truth(RotationFromVector(Eigen::Vector3d(0.3, 0.1, 0.2)), Eigen::Vector3d(0, 0, 1));
  const Rigid3d est(RotationFromVector(Eigen::Vector3d(DegToRad(0.5), 0, 0)) *
                        truth.RotationMatrix(),
                    Eigen::Vector3d(0.03, -0.04, 1));
  EXPECT_NEAR(RotationErrorDeg(est, truth), 0.5, 1e-9);
  EXPECT_NEAR(TranslationError(est, truth), 0.05, 1e-12);
  EXPECT_NEAR(RotationErrorDeg(truth, truth), 0.0, 1e-12);
}

TEST(Rigid3d, NonRigidMatricesAreRefused) {
  Eigen::Matrix4d scaled = Eigen::Matrix4d::Identity();
  scaled(0, 0) = 2;
  EXPECT_THROW(Rigid3d::FromMatrix4(scaled), Error);
  Eigen::Matrix4d mirrored = Eigen::Matrix4d::Identity();
  mirrored(2, 2) = -1;
  EXPECT_THROW(Rigid3d::FromMatrix4(mirrored), Error);
  Eigen::Matrix4d nan = Eigen::Matrix4d::Identity();
  nan(1, 3) = std::nan("");
  EXPECT_THROW(Rigid3d::FromMatrix4(nan), Error);
  Eigen::Matrix4d bottom = Eigen::Matrix4d::Identity();
  bottom(3, 0) = 1;
  EXPECT_THROW(Rigid3d::FromMatrix4(bottom), Error);
}

}  // namespace
}  // namespace regcal
