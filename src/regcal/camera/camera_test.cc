// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/camera/camera.h"

#include <cmath>

#include <ceres/jet.h>
#include <gtest/gtest.h>

namespace regcal {
namespace {

Camera RealLikeCamera() {
  // The bundled real camera's intrinsics (CalibAnything sample).
  return Camera::Pinhole(1920, 1200, 2152.8, 2155.5, 971.3, 605.9,
                         {-0.1192, 0.162, 0.00073985, 0.0014});
}

TEST(PinholeCamera, UnprojectThenProjectReturnsThePixelOverTheWholeImage) {
  const Camera camera = RealLikeCamera();
  for (int v = 0; v < camera.height; v += 37)
    for (int u = 0; u < camera.width; u += 41) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(camera.Unproject(Eigen::Vector2d(u, v), &ray)) << u << "," << v;
      Eigen::Vector2d back;
      ASSERT_TRUE(camera.Project(3.7 * ray, &back));
      EXPECT_NEAR(back.x(), u, 1e-7);
      EXPECT_NEAR(back.y(), v, 1e-7);
    }
}

TEST(PinholeCamera, ProjectMatchesTheOpenCvEquations) {
  const Camera camera = RealLikeCamera();
  const Eigen::Vector3d p(0.4, -0.2, 2.0);
  const double x = 0.2, y = -0.1, r2 = x * x + y * y;
  const double k1 = -0.1192, k2 = 0.162, p1 = 0.00073985, p2 = 0.0014;
  const double radial = 1 + k1 * r2 + k2 * r2 * r2;
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  Eigen::Vector2d uv;
  ASSERT_TRUE(camera.Project(p, &uv));
  EXPECT_NEAR(uv.x(), 2152.8 * xd + 971.3, 1e-9);
  EXPECT_NEAR(uv.y(), 2155.5 * yd + 605.9, 1e-9);
}

TEST(PinholeCamera, PointsBehindOrBeyondTheValidFieldAreRejected) {
  const Camera camera = RealLikeCamera();
  Eigen::Vector2d uv;
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.1, 0.1, -1.0), &uv));
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.1, 0.1, 0.0), &uv));
  // k1 < 0, k2 > 0: r (1 + k1 r^2 + k2 r^4) stays monotonic; with a strong
  // negative k1 alone it folds back at r = 1 / sqrt(-3 k1).
  const Camera folding = Camera::Pinhole(640, 480, 500, 500, 320, 240, {-0.3, 0, 0, 0});
  const double r_fold = 1.0 / std::sqrt(0.9);
  EXPECT_NEAR(folding.params[9], r_fold, 2e-3);
  EXPECT_TRUE(folding.Project(Eigen::Vector3d(0.9 * r_fold, 0, 1), &uv));
  EXPECT_FALSE(folding.Project(Eigen::Vector3d(1.1 * r_fold, 0, 1), &uv));
}

TEST(PinholeCamera, JetDerivativesMatchFiniteDifferences) {
  const Camera camera = RealLikeCamera();
  using Jet = ceres::Jet<double, 3>;
  const Eigen::Vector3d p(0.3, -0.25, 1.7);
  Jet pj[3] = {Jet(p.x(), 0), Jet(p.y(), 1), Jet(p.z(), 2)};
  Jet uv[2];
  ASSERT_TRUE(camera.ImgFromCam(pj, uv));
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d a = p, b = p;
    a[i] += 1e-6;
    b[i] -= 1e-6;
    Eigen::Vector2d ua, ub;
    camera.Project(a, &ua);
    camera.Project(b, &ub);
    const Eigen::Vector2d fd = (ua - ub) / 2e-6;
    EXPECT_NEAR(uv[0].v[i], fd.x(), 1e-4 * (1 + std::abs(fd.x())));
    EXPECT_NEAR(uv[1].v[i], fd.y(), 1e-4 * (1 + std::abs(fd.y())));
  }
}

TEST(PinholeCamera, InvalidParametersAreRefused) {
  Camera c = RealLikeCamera();
  c.params[0] = -1;
  EXPECT_THROW(c.Validate("cam.json"), std::exception);
  c = RealLikeCamera();
  c.params[5] = std::nan("");
  EXPECT_THROW(c.Validate("cam.json"), std::exception);
  EXPECT_THROW(Camera::Pinhole(10, 10, 1, 1, 5, 5, {0.1, 0.2, 0.3}), std::exception);
}

}  // namespace
}  // namespace regcal
