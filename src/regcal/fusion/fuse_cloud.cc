// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/fusion/fuse_cloud.h"

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <sstream>

#include "regcal/core/error.h"

namespace regcal {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// One point's footprint in the image: centre (u, v), the inverse of the
// matrix [j_az j_el] (pixel offset -> footprint coordinates (a, b)), the
// pixel box it covers (inclusive) and its distance from the camera centre.
struct Splat {
  float u = 0.0f, v = 0.0f;
  float i00 = 0.0f, i01 = 0.0f, i10 = 0.0f, i11 = 0.0f;
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
  float range = kInf;
};

// Scales `j` down to at most `max_length`.
Eigen::Vector2d CapLength(const Eigen::Vector2d& j, double max_length) {
  const double n = j.norm();
  return n > max_length ? Eigen::Vector2d(j * (max_length / n)) : j;
}

}  // namespace

cv::Vec3b BilinearRgb(const cv::Mat3b& image_bgr, double u, double v) {
  const int w = image_bgr.cols, h = image_bgr.rows;
  const double fu = std::floor(u), fv = std::floor(v);
  const double au = u - fu, av = v - fv;
  const int x0 = std::clamp(static_cast<int>(fu), 0, w - 1);
  const int x1 = std::clamp(static_cast<int>(fu) + 1, 0, w - 1);
  const int y0 = std::clamp(static_cast<int>(fv), 0, h - 1);
  const int y1 = std::clamp(static_cast<int>(fv) + 1, 0, h - 1);
  const cv::Vec3b& c00 = image_bgr(y0, x0);
  const cv::Vec3b& c01 = image_bgr(y0, x1);
  const cv::Vec3b& c10 = image_bgr(y1, x0);
  const cv::Vec3b& c11 = image_bgr(y1, x1);
  cv::Vec3b rgb;
  for (int c = 0; c < 3; ++c) {
    const double top = (1.0 - au) * c00[c] + au * c01[c];
    const double bottom = (1.0 - au) * c10[c] + au * c11[c];
    const double value = (1.0 - av) * top + av * bottom;
    rgb[2 - c] = static_cast<uchar>(std::clamp(std::lround(value), 0L, 255L));
  }
  return rgb;
}

// Unit directions in a k-d tree (PCL / FLANN); for evenly spread sample
// points the chord to the nearest other direction, which equals the angle to
// first order.
double MedianNeighbourAngle(const std::vector<Eigen::Vector3d>& points, int samples) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr dirs(new pcl::PointCloud<pcl::PointXYZ>);
  for (const Eigen::Vector3d& p : points) {
    const double n = p.norm();
    if (!p.allFinite() || !(n > 0.0)) continue;
    const Eigen::Vector3d d = p / n;
    dirs->push_back(pcl::PointXYZ(static_cast<float>(d.x()), static_cast<float>(d.y()),
                                  static_cast<float>(d.z())));
  }
  if (dirs->size() < 2 || samples < 1) return 0.0;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(dirs);
  const size_t n = dirs->size();
  const size_t count = std::min(n, static_cast<size_t>(samples));
  constexpr int kNeighbours = 8;  // skips up to 7 repeated directions
  std::vector<int> index(kNeighbours);
  std::vector<float> sq_dist(kNeighbours);
  std::vector<double> angles;
  for (size_t s = 0; s < count; ++s) {
    const size_t i = s * n / count;
    const int found = tree.nearestKSearch((*dirs)[i], kNeighbours, index, sq_dist);
    for (int k = 0; k < found; ++k) {
      if (sq_dist[k] > 1e-14f) {
        angles.push_back(std::sqrt(static_cast<double>(sq_dist[k])));
        break;
      }
    }
  }
  if (angles.empty()) return 0.0;
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
  return angles[angles.size() / 2];
}

FusedCloud FuseCloud(const Camera& camera, const Rigid3d& cam_from_lidar,
                     const std::vector<Eigen::Vector3d>& points, const std::vector<int>& rings,
                     const cv::Mat3b& image_bgr, const FuseOptions& options) {
  const int width = camera.width, height = camera.height;
  if (width <= 0 || height <= 0) throw Error("fusion: the camera has no image size");
  if (!image_bgr.empty() && (image_bgr.cols != width || image_bgr.rows != height)) {
    std::ostringstream s;
    s << "fusion: the image is " << image_bgr.cols << "x" << image_bgr.rows << " but the camera is "
      << width << "x" << height << "; use the image the camera was calibrated for";
    throw Error(s.str());
  }
  if (!rings.empty() && rings.size() != points.size()) {
    std::ostringstream s;
    s << "fusion: " << rings.size() << " ring values for " << points.size() << " points";
    throw Error(s.str());
  }
  if (!(options.splat_extent > 0.0) || !(options.min_splat_radius_px >= 0.0) ||
      !(options.max_splat_radius_px >= options.min_splat_radius_px) ||
      !(options.depth_tolerance_m >= 0.0) || !(options.depth_tolerance_relative >= 0.0)) {
    throw Error(
        "fusion: splat_extent must be > 0, 0 <= min_splat_radius_px <= "
        "max_splat_radius_px, and the depth tolerances >= 0");
  }
  const size_t n = points.size();
  FusedCloud out;
  out.rgb.assign(n, options.hidden_rgb);
  out.visible.assign(n, 0);
  out.pixel.assign(n, Eigen::Vector2f(kNaN, kNaN));
  out.range.assign(n, kNaN);
  out.depth = cv::Mat1f(height, width, kInf);
  if (n == 0) return out;

  // Sampling steps: the scan pattern, else isotropic.
  out.scan = options.scan;
  if (!out.scan.valid()) {
    std::vector<Eigen::Vector3d> finite;
    std::vector<int> finite_rings;
    finite.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      if (!points[i].allFinite()) continue;
      finite.push_back(points[i]);
      if (!rings.empty()) finite_rings.push_back(rings[i]);
    }
    out.scan = EstimateScanPattern(finite, finite_rings);
    if (!out.scan.valid()) out.isotropic_step = 1.5 * MedianNeighbourAngle(finite);
  }
  const bool isotropic = !out.scan.valid();
  const double h_az =
      options.splat_extent * (isotropic ? out.isotropic_step : out.scan.azimuth_step);
  const double h_el =
      options.splat_extent * (isotropic ? out.isotropic_step : out.scan.elevation_step);
  const double r_min = options.min_splat_radius_px;
  const double r_max = options.max_splat_radius_px;
  const Eigen::Matrix3d rotation = cam_from_lidar.RotationMatrix();
  const Eigen::Vector3d translation = cam_from_lidar.translation;

  // 1. Project every point and build its splat.
  std::vector<Splat> splats(n);
  cv::parallel_for_(cv::Range(0, static_cast<int>(n)), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      const Eigen::Vector3d& p = points[i];
      if (!p.allFinite()) continue;
      const Eigen::Vector3d p_cam = rotation * p + translation;
      Eigen::Vector2d c;
      if (!camera.Project(p_cam, &c) || !c.allFinite()) continue;
      if (!(c.x() >= -0.5 && c.x() < width - 0.5 && c.y() >= -0.5 && c.y() < height - 0.5)) {
        continue;
      }
      const double distance = p_cam.norm();
      // Tangents of the scan at p: along the ring and across rings.
      const double r = p.norm();
      const double rho = std::hypot(p.x(), p.y());
      Eigen::Vector3d e_az, e_el;
      if (rho > 1e-9 * r) {
        e_az = Eigen::Vector3d(-p.y() / rho, p.x() / rho, 0.0);
        const double sin_el = p.z() / r;
        e_el = Eigen::Vector3d(-sin_el * p.x() / rho, -sin_el * p.y() / rho, rho / r);
      } else {  // straight above or below the sensor
        e_az = Eigen::Vector3d::UnitY();
        e_el = Eigen::Vector3d::UnitX();
      }
      const double arc_az = (isotropic ? r : rho) * h_az;
      const double arc_el = r * h_el;
      Eigen::Vector2d pa, pe;
      Eigen::Vector2d ja(r_min, 0.0), je(0.0, r_min);
      if (camera.Project(p_cam + rotation * (arc_az * e_az), &pa) &&
          camera.Project(p_cam + rotation * (arc_el * e_el), &pe) && pa.allFinite() &&
          pe.allFinite()) {
        ja = CapLength(pa - c, r_max);
        je = CapLength(pe - c, r_max);
      }
      double det = ja.x() * je.y() - je.x() * ja.y();
      const double scale2 = std::max({ja.squaredNorm(), je.squaredNorm(), 1e-12});
      if (!(std::abs(det) > 1e-6 * scale2)) {
        // Seen edge-on: a thin footprint along the longer axis.
        const Eigen::Vector2d& longer = ja.squaredNorm() >= je.squaredNorm() ? ja : je;
        const double len = std::max(longer.norm(), 1e-6);
        ja = longer;
        je = Eigen::Vector2d(-longer.y(), longer.x()) * (0.5 * r_min / len);
        if (je.squaredNorm() == 0.0) je = Eigen::Vector2d(0.0, 0.5);
        det = ja.x() * je.y() - je.x() * ja.y();
      }
      Splat& s = splats[i];
      s.u = static_cast<float>(c.x());
      s.v = static_cast<float>(c.y());
      s.i00 = static_cast<float>(je.y() / det);
      s.i01 = static_cast<float>(-je.x() / det);
      s.i10 = static_cast<float>(-ja.y() / det);
      s.i11 = static_cast<float>(ja.x() / det);
      const double ex = std::max(std::abs(ja.x()) + std::abs(je.x()), r_min);
      const double ey = std::max(std::abs(ja.y()) + std::abs(je.y()), r_min);
      s.x0 = std::max(0, static_cast<int>(std::ceil(c.x() - ex)));
      s.x1 = std::min(width - 1, static_cast<int>(std::floor(c.x() + ex)));
      s.y0 = std::max(0, static_cast<int>(std::ceil(c.y() - ey)));
      s.y1 = std::min(height - 1, static_cast<int>(std::floor(c.y() + ey)));
      s.range = static_cast<float>(distance);
      out.pixel[i] = Eigen::Vector2f(s.u, s.v);
      out.range[i] = s.range;
    }
  });

  // 2. Depth buffer: each thread owns a band of rows and draws the part of
  // every splat that falls in it.
  const float r_min2 = static_cast<float>(r_min * r_min);
  const int bands = std::max(1, std::min(height, 4 * cv::getNumThreads()));
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& band_range) {
    for (int band = band_range.start; band < band_range.end; ++band) {
      const int row0 = band * height / bands, row1 = (band + 1) * height / bands;
      for (const Splat& s : splats) {
        if (s.y1 < row0 || s.y0 >= row1 || s.x1 < s.x0) continue;
        const int y_end = std::min(s.y1, row1 - 1);
        for (int y = std::max(s.y0, row0); y <= y_end; ++y) {
          float* row = out.depth.ptr<float>(y);
          const float dy = static_cast<float>(y) - s.v;
          for (int x = s.x0; x <= s.x1; ++x) {
            const float dx = static_cast<float>(x) - s.u;
            const float a = s.i00 * dx + s.i01 * dy;
            const float b = s.i10 * dx + s.i11 * dy;
            const bool inside =
                (std::abs(a) <= 1.0f && std::abs(b) <= 1.0f) || dx * dx + dy * dy <= r_min2;
            if (inside && s.range < row[x]) row[x] = s.range;
          }
        }
      }
    }
  });

  // 3. Visibility test and colour.
  const double tol_m = options.depth_tolerance_m, tol_rel = options.depth_tolerance_relative;
  for (size_t i = 0; i < n; ++i) {
    const Splat& s = splats[i];
    if (!std::isfinite(s.range)) continue;
    ++out.num_in_image;
    const int x = std::clamp(static_cast<int>(std::lround(s.u)), 0, width - 1);
    const int y = std::clamp(static_cast<int>(std::lround(s.v)), 0, height - 1);
    const double buffer = out.depth(y, x);
    if (!(s.range <= buffer + std::max(tol_m, tol_rel * buffer))) continue;
    out.visible[i] = 1;
    ++out.num_visible;
    if (!image_bgr.empty()) out.rgb[i] = BilinearRgb(image_bgr, s.u, s.v);
  }
  return out;
}

}  // namespace regcal
