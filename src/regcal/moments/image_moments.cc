// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/moments/image_moments.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "regcal/core/error.h"

namespace regcal {
namespace {

// Appends the runs of nonzero pixels of `grid`, where grid pixel (i, j) is
// the rectangle [x_of(j) -+ dx/2] x [y_of(i) -+ dy/2] in normalised image
// coordinates with x_of(j) = x_first + j dx, y_of(i) = y_first + i dy.
void AppendRuns(const cv::Mat1b& grid, double x_first, double y_first, double dx, double dy,
                NormalisedMask* out) {
  for (int i = 0; i < grid.rows; ++i) {
    const uint8_t* row = grid.ptr<uint8_t>(i);
    const double y0 = y_first + (i - 0.5) * dy;
    const double y1 = y_first + (i + 0.5) * dy;
    int j = 0;
    while (j < grid.cols) {
      if (!row[j]) {
        ++j;
        continue;
      }
      const int start = j;
      while (j < grid.cols && row[j]) ++j;
      out->runs.push_back({y0, y1, x_first + (start - 0.5) * dx, x_first + (j - 0.5) * dx});
    }
  }
  bool first = true;
  for (const auto& r : out->runs) {
    if (first) {
      out->min_x = r.x0, out->max_x = r.x1, out->min_y = r.y0, out->max_y = r.y1;
      first = false;
    }
    out->min_x = std::min(out->min_x, r.x0);
    out->max_x = std::max(out->max_x, r.x1);
    out->min_y = std::min(out->min_y, r.y0);
    out->max_y = std::max(out->max_y, r.y1);
  }
}

}  // namespace

NormalisedMask NormaliseMask(const cv::Mat1b& mask, const Camera& camera, int supersample) {
  if (!camera.IsPerspective()) {
    throw Error("the perspective formulation needs a pinhole camera; use the sphere "
                "formulation for a " + camera.ModelName() + " camera");
  }
  if (mask.cols != camera.width || mask.rows != camera.height) {
    std::ostringstream s;
    s << "mask is " << mask.cols << "x" << mask.rows << " but the camera is " << camera.width
      << "x" << camera.height;
    throw Error(s.str());
  }
  NormalisedMask out;
  out.source_pixels = cv::countNonZero(mask);
  if (out.source_pixels == 0) return out;
  const double fx = camera.params[0], fy = camera.params[1];
  const double cx = camera.params[2], cy = camera.params[3];

  if (!camera.HasDistortion()) {
    AppendRuns(mask, -cx / fx, -cy / fy, 1.0 / fx, 1.0 / fy, &out);
    return out;
  }

  // Undistort onto a pinhole grid `supersample` times finer: its pixel
  // (i, j) has the centre x = x_first + j dx, dx = 1 / (s fx). The grid covers
  // the undistorted image of the mask's bounding box (a homeomorphism maps
  // the box's border around its interior).
  // A large mask needs no finer grid (its outline's pixels are a small part
  // of its area), and would make the map large: at most ~2 M samples.
  const cv::Rect box = cv::boundingRect(mask);
  supersample = std::max(1, supersample);
  while (supersample > 1 && static_cast<double>(box.area()) * supersample * supersample > 2.0e6)
    --supersample;
  double min_x = 1e300, max_x = -1e300, min_y = 1e300, max_y = -1e300;
  auto include = [&](double u, double v) {
    Eigen::Vector3d ray;
    if (!camera.Unproject(Eigen::Vector2d(u, v), &ray)) return;
    min_x = std::min(min_x, ray.x());
    max_x = std::max(max_x, ray.x());
    min_y = std::min(min_y, ray.y());
    max_y = std::max(max_y, ray.y());
  };
  const double u0 = box.x - 1.0, u1 = box.x + box.width, v0 = box.y - 1.0,
               v1 = box.y + box.height;
  for (double u = u0; u <= u1; u += 1.0) include(u, v0), include(u, v1);
  for (double v = v0; v <= v1; v += 1.0) include(u0, v), include(u1, v);
  if (!(min_x < max_x && min_y < max_y)) {
    throw Error("the mask lies where the lens distortion cannot be inverted");
  }
  const double dx = 1.0 / (supersample * fx), dy = 1.0 / (supersample * fy);
  const int cols = static_cast<int>(std::ceil((max_x - min_x) / dx)) + 2;
  const int rows = static_cast<int>(std::ceil((max_y - min_y) / dy)) + 2;
  const double x_first = min_x - dx, y_first = min_y - dy;
  // New camera: pixel j has x = (j - cx') / fx' = x_first + j dx.
  const cv::Matx33d new_k(1.0 / dx, 0, -x_first / dx, 0, 1.0 / dy, -y_first / dy, 0, 0, 1);
  const cv::Matx33d k(fx, 0, cx, 0, fy, cy, 0, 0, 1);
  const std::vector<double> dist = camera.OpenCvDistortion();
  cv::Mat map1, map2;
  cv::initUndistortRectifyMap(k, dist, cv::noArray(), new_k, cv::Size(cols, rows), CV_32FC1,
                              map1, map2);
  cv::Mat1b grid;
  cv::remap(mask, grid, map1, map2, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
  AppendRuns(grid, x_first, y_first, dx, dy, &out);
  return out;
}

Moments16 MaskMoments(const NormalisedMask& mask, const Similarity2& n2) {
  Moments16 sum{};
  const double s = n2.scale;
  for (const auto& r : mask.runs) {
    const Moments16 m = RectangleMoments(s * (r.x0 - n2.centre.x()), s * (r.x1 - n2.centre.x()),
                                         s * (r.y0 - n2.centre.y()), s * (r.y1 - n2.centre.y()));
    for (int k = 0; k < kNumPerspectiveMoments; ++k) sum[k] += m[k];
  }
  return sum;
}

}  // namespace regcal
