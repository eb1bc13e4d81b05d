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
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x) {
      Eigen::Vector3d ray;
      if (!camera.Unproject(Eigen::Vector2d(x, y), &ray)) continue;
      const double norm = ray.norm();
      if (!(norm > 0.0) || !std::isfinite(norm)) continue;
      const size_t i = static_cast<size_t>(y) * width_ + x;
      rays_[i] = (ray / norm).cast<float>();
      valid_[i] = 1;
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
