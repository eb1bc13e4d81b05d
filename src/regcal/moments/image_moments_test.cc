// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/moments/image_moments.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace regcal {
namespace {

Camera TestCamera(bool distorted) {
  if (distorted) return Camera::Pinhole(640, 480, 500, 510, 321, 243, {-0.12, 0.16, 0.0007, 0.0014});
  return Camera::Pinhole(640, 480, 500, 510, 321, 243);
}

TEST(ImageMoments, PixelRectanglesAreIntegratedExactly) {
  const Camera camera = TestCamera(false);
  cv::Mat1b mask = cv::Mat1b::zeros(camera.height, camera.width);
  // Columns 100..299, rows 50..149: the union of their unit squares.
  mask(cv::Rect(100, 50, 200, 100)).setTo(255);
  const NormalisedMask nm = NormaliseMask(mask, camera);
  EXPECT_EQ(nm.source_pixels, 200 * 100);
  const Similarity2 n2{Eigen::Vector2d(0.1, -0.05), 1.7};
  const Moments16 m = MaskMoments(nm, n2);
  auto nx = [&](double u) { return n2.scale * ((u - 321) / 500.0 - n2.centre.x()); };
  auto ny = [&](double v) { return n2.scale * ((v - 243) / 510.0 - n2.centre.y()); };
  const Moments16 expected = RectangleMoments(nx(99.5), nx(299.5), ny(49.5), ny(149.5));
  for (int k = 0; k < 16; ++k) EXPECT_NEAR(m[k], expected[k], 1e-12 * (1 + std::abs(expected[k])));
}

TEST(ImageMoments, DistortedMaskIsUndistortedBeforeIntegration) {
  // A rectangle in undistorted normalised coordinates, drawn in the distorted
  // image by testing each pixel centre's undistorted ray: after
  // NormaliseMask its moments match the rectangle's to the boundary error.
  const Camera camera = TestCamera(true);
  const double x0 = -0.35, x1 = 0.25, y0 = -0.3, y1 = 0.2;
  cv::Mat1b mask = cv::Mat1b::zeros(camera.height, camera.width);
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(camera.Unproject(Eigen::Vector2d(u, v), &ray));
      if (ray.x() >= x0 && ray.x() <= x1 && ray.y() >= y0 && ray.y() <= y1) mask(v, u) = 255;
    }
  const NormalisedMask nm = NormaliseMask(mask, camera, 3);
  const Similarity2 n2{Eigen::Vector2d(-0.05, -0.05), 1.0 / 0.6};
  const Moments16 m = MaskMoments(nm, n2);
  const Moments16 truth = RectangleMoments(n2.scale * (x0 + 0.05), n2.scale * (x1 + 0.05),
                                           n2.scale * (y0 + 0.05), n2.scale * (y1 + 0.05));
  // Area: the pixelated outline is off by well under a pixel on average.
  const double pixel_area = n2.scale * n2.scale / (500.0 * 510.0);
  const double perimeter_px = 2 * (0.6 * 500 + 0.5 * 510);
  EXPECT_NEAR(m[0], truth[0], 0.15 * perimeter_px * pixel_area);
  // Without undistortion the area would be off by far more (barrel distortion).
  cv::Mat1b same = mask.clone();
  const NormalisedMask plain = NormaliseMask(same, TestCamera(false));
  const Moments16 wrong = MaskMoments(plain, n2);
  EXPECT_GT(std::abs(wrong[0] - truth[0]), 5 * std::abs(m[0] - truth[0]));
  for (int k = 1; k < 16; ++k) EXPECT_NEAR(m[k], truth[k], 2e-3) << "moment " << k;
}

TEST(ImageMoments, EmptyMaskHasNoRuns) {
  const Camera camera = TestCamera(true);
  const NormalisedMask nm = NormaliseMask(cv::Mat1b::zeros(camera.height, camera.width), camera);
  EXPECT_EQ(nm.source_pixels, 0);
  EXPECT_TRUE(nm.runs.empty());
}

TEST(ImageMoments, MaskOfAnotherSizeIsRefused) {
  const Camera camera = TestCamera(false);
  EXPECT_THROW(NormaliseMask(cv::Mat1b::zeros(100, 100), camera), std::exception);
}

}  // namespace
}  // namespace regcal
