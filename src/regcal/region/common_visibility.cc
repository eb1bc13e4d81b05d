// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/region/common_visibility.h"

#include <algorithm>
#include <cmath>

namespace regcal {
namespace {


double Elevation(const Eigen::Vector3d& p) { return std::atan2(p.z(), std::hypot(p.x(), p.y())); }

}  // namespace

PixelRays::PixelRays(const Camera& camera) : width_(camera.width), height_(camera.height) {
  const size_t n = static_cast<size_t>(width_) * static_cast<size_t>(height_);
  rays_.assign(n, Eigen::Vector3f::Zero());
  valid_.assign(n, 0);
  // The model is unprojected on a grid of every kStep-th pixel (and the last
  // row and column); the pixels between take the bilinear blend of the four
  // grid rays around them, renormalised (the rays vary smoothly: the blend
  // is off by at most ~2e-5 rad, a few hundredths of a pixel, for strongly
  // distorted and fisheye lenses). A pixel is valid when its four grid rays
  // are.
  const int kStep = width_ >= 8 && height_ >= 8 ? 4 : 1;
  const int gw = (width_ - 1 + kStep - 1) / kStep + 1, gh = (height_ - 1 + kStep - 1) / kStep + 1;
  std::vector<Eigen::Vector3d> grid(static_cast<size_t>(gw) * gh, Eigen::Vector3d::Zero());
  std::vector<unsigned char> grid_valid(grid.size(), 0);
  for (int j = 0; j < gh; ++j)
    for (int i = 0; i < gw; ++i) {
      const double x = std::min(i * kStep, width_ - 1), y = std::min(j * kStep, height_ - 1);
      Eigen::Vector3d ray;
      if (!camera.Unproject(Eigen::Vector2d(x, y), &ray)) continue;
      const double norm = ray.norm();
      if (!(norm > 0.0) || !std::isfinite(norm)) continue;
      // For a perspective model the ray is (x, y, 1), linear in the pixel
      // away from the distortion: kept so, the blend is exact there.
      grid[static_cast<size_t>(j) * gw + i] =
          camera.IsPerspective() && ray.z() > 0 ? Eigen::Vector3d(ray / ray.z()) : ray / norm;
      grid_valid[static_cast<size_t>(j) * gw + i] = 1;
    }
  for (int y = 0; y < height_; ++y) {
    const int j = std::max(0, std::min(y / kStep, gh - 2));
    const double y0 = j * kStep, y1 = std::min((j + 1) * kStep, height_ - 1);
    const double fy = y1 > y0 ? (y - y0) / (y1 - y0) : 0.0;
    for (int x = 0; x < width_; ++x) {
      const int i = std::max(0, std::min(x / kStep, gw - 2));
      const double x0 = i * kStep, x1 = std::min((i + 1) * kStep, width_ - 1);
      const double fx = x1 > x0 ? (x - x0) / (x1 - x0) : 0.0;
      const size_t a = static_cast<size_t>(j) * gw + i, b = a + 1, c = a + gw, d = c + 1;
      if (!(grid_valid[a] && grid_valid[b] && grid_valid[c] && grid_valid[d])) continue;
      const Eigen::Vector3d ray = (1 - fy) * ((1 - fx) * grid[a] + fx * grid[b]) +
                                  fy * ((1 - fx) * grid[c] + fx * grid[d]);
      const size_t k = static_cast<size_t>(y) * width_ + x;
      rays_[k] = ray.normalized().cast<float>();
      valid_[k] = 1;
    }
  }
}

bool LidarCoverage::Contains(const Eigen::Vector3d& p) const {
  const double e = Elevation(p);
  return e >= min_elevation && e <= max_elevation && p.norm() <= max_range;
}

LidarCoverage CoverageOfRegion(const LidarRegion& region, double range_margin) {
  LidarCoverage c;
  // The vertices of the mesh's triangles (the gap filter has dropped the
  // isolated far returns), else the points.
  std::vector<Eigen::Vector3d> v;
  for (const auto& f : region.mesh.faces)
    for (int k = 0; k < 3; ++k) v.push_back(region.mesh.vertices[f[k]]);
  if (v.empty()) v = region.points;
  if (v.empty()) return c;
  double lo = 1e300, hi = -1e300, far = 0.0;
  for (const auto& p : v) {
    lo = std::min(lo, Elevation(p));
    hi = std::max(hi, Elevation(p));
    far = std::max(far, p.norm());
  }
  c.max_range = range_margin * far;
  const ScanPattern& scan = region.scan;
  const double tolerance = scan.valid() ? 0.5 * scan.elevation_step : 0.0;
  if (scan.valid() && scan.sensor_min_elevation > -5.0 &&
      lo <= scan.sensor_min_elevation + tolerance)
    c.min_elevation = scan.sensor_min_elevation;
  if (scan.valid() && scan.sensor_max_elevation < 5.0 &&
      hi >= scan.sensor_max_elevation - tolerance)
    c.max_elevation = scan.sensor_max_elevation;
  return c;
}

cv::Mat1b ClipMaskToCoverage(const cv::Mat1b& mask, const PixelRays& rays,
                             const Rigid3d& cam_from_lidar, const Plane& plane,
                             const LidarCoverage& coverage, long long* removed) {
  cv::Mat1b clipped = cv::Mat1b::zeros(mask.size());
  long long taken = 0;
  if (mask.cols != rays.width() || mask.rows != rays.height()) {
    if (removed) *removed = cv::countNonZero(mask);
    return clipped;
  }
  // Ray X = o + lambda d in the lidar frame, o the camera centre, d = R^T ray;
  // it meets n . X = offset at lambda = (offset - n . o) / (n . d).
  const Eigen::Matrix3d lidar_from_cam_rotation = cam_from_lidar.RotationMatrix().transpose();
  const Eigen::Vector3d o = cam_from_lidar.TargetOriginInSource();
  const Eigen::Vector3d n_in_cam = cam_from_lidar.RotationMatrix() * plane.normal;
  const double numerator = plane.offset - plane.normal.dot(o);
  for (int y = 0; y < mask.rows; ++y) {
    const unsigned char* in = mask.ptr<unsigned char>(y);
    unsigned char* out = clipped.ptr<unsigned char>(y);
    for (int x = 0; x < mask.cols; ++x) {
      if (in[x] == 0) continue;
      bool keep = false;
      if (rays.Valid(x, y)) {
        const Eigen::Vector3d d_cam = rays.Ray(x, y);
        const double denominator = n_in_cam.dot(d_cam);
        if (std::abs(denominator) > 1e-12) {
          const double lambda = numerator / denominator;
          if (lambda > 0.0 && std::isfinite(lambda))
            keep = coverage.Contains(o + lambda * (lidar_from_cam_rotation * d_cam));
        }
      }
      if (keep) {
        out[x] = 255;
      } else {
        ++taken;
      }
    }
  }
  if (removed) *removed = taken;
  return clipped;
}

std::vector<int> PointsSeenByCamera(const std::vector<Eigen::Vector3d>& points_in_lidar,
                                    const Camera& camera, const Rigid3d& cam_from_lidar,
                                    double border_px, const Eigen::Vector2d& offset_px) {
  std::vector<int> seen;
  const double lo = border_px - 0.5;
  const double hi_x = camera.width - 0.5 - border_px;
  const double hi_y = camera.height - 0.5 - border_px;
  const double max_angle_cos = std::cos(std::min(179.0, camera.MaxFieldAngleDeg()) * kPi / 180.0);
  for (size_t i = 0; i < points_in_lidar.size(); ++i) {
    const Eigen::Vector3d p = cam_from_lidar * points_in_lidar[i];
    const double norm = p.norm();
    if (!(norm > 1e-9)) continue;
    if (camera.IsPerspective() && !(p.z() > 1e-6)) continue;
    if (p.z() / norm < max_angle_cos) continue;
    Eigen::Vector2d uv;
    if (!camera.Project(p, &uv)) continue;
    uv += offset_px;
    if (uv.x() < lo || uv.y() < lo || uv.x() > hi_x || uv.y() > hi_y) continue;
    seen.push_back(static_cast<int>(i));
  }
  return seen;
}

}  // namespace regcal
