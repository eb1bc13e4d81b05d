// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/solver/normalization.h"

#include <random>

#include <gtest/gtest.h>

namespace regcal {
namespace {

TEST(LidarNormalization, RoundTripIsExactAndProjectionIsScaleFree) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 5);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 100; ++i) points.emplace_back(g(rng) + 10, g(rng), g(rng));
  const LidarNormalization n = LidarNormalization::Fit(points);
  for (const auto& p : points) EXPECT_LE(n.Apply(p).cwiseAbs().maxCoeff(), 0.5 + 1e-12);

  const Rigid3d cam_from_lidar(RotationFromVector(Eigen::Vector3d(0.3, -1.2, 0.4)),
                               Eigen::Vector3d(0.2, -0.1, 0.5));
  const Rigid3d normalised = n.ToNormalised(cam_from_lidar);
  const Rigid3d back = n.FromNormalised(normalised);
  EXPECT_LT(RotationErrorDeg(back, cam_from_lidar), 1e-10);
  EXPECT_LT(TranslationError(back, cam_from_lidar), 1e-12);
  // pi(R X + t) == pi(R X' + t') for every point.
  for (const auto& p : points) {
    const Eigen::Vector3d a = cam_from_lidar * p;
    const Eigen::Vector3d b = normalised * n.Apply(p);
    EXPECT_NEAR(a.x() / a.z(), b.x() / b.z(), 1e-12);
    EXPECT_NEAR(a.y() / a.z(), b.y() / b.z(), 1e-12);
  }
}

}  // namespace
}  // namespace regcal
