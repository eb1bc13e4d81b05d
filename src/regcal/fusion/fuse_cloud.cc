// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/fusion/fuse_cloud.h"

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <opencv2/core/utility.hpp>
#include <sstream>

#include "regcal/core/error.h"

namespace regcal {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// One point's footprint in the image: centre (u, v), the inverse of the
// matrix [j_az j_el] (pixel offset -> footprint coordinates (s, t)), the
// limits s in [-s_prev, s_next], t in [-t_prev, t_next], the pixel box it
// covers (inclusive) and its distance from the camera centre.
struct Splat {
  float u = 0.0f, v = 0.0f;
  float i00 = 0.0f, i01 = 0.0f, i10 = 0.0f, i11 = 0.0f;
  float s_prev = 0.0f, s_next = 0.0f, t_prev = 0.0f, t_next = 0.0f;
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
  float range = kInf;
};

// Neighbours of a point on the scan grid, -1 when none: along its ring
// (previous / next azimuth) and across rings (the ring below / above).
struct ScanNeighbours {
  int prev = -1, next = -1, down = -1, up = -1;
};

double WrapAngle(double a) {
  while (a > kPi) a -= 2.0 * kPi;
  while (a < -kPi) a += 2.0 * kPi;
  return a;
}

// The scan grid of the cloud (see the header): rings from `rings` (ordered
// by their mean elevation) or from elevation clusters split at gaps above
// half the ring step; along a ring the next azimuth within
// (0.25 a, 1.5 a] (a smaller gap is a second return of the same beam);
// across rings the nearest azimuth within a on the ring below / above, when
// the two rings are at most 2.5 b apart.
std::vector<ScanNeighbours> FindScanNeighbours(const std::vector<Eigen::Vector3d>& points,
                                               const std::vector<int>& rings,
                                               const ScanPattern& scan) {
  const int n = static_cast<int>(points.size());
  const double a = scan.azimuth_step, b = scan.elevation_step;
  std::vector<ScanNeighbours> neighbours(n);
  std::vector<double> azimuth(n, 0.0), elevation(n, 0.0);
  std::vector<char> usable(n, 0);
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      const Eigen::Vector3d& p = points[i];
      if (!p.allFinite() || !(p.squaredNorm() > 0.0)) continue;
      usable[i] = 1;
      azimuth[i] = std::atan2(p.y(), p.x());
      elevation[i] = std::atan2(p.z(), std::hypot(p.x(), p.y()));
    }
  });
  // Ring of every usable point, numbered by increasing elevation.
  std::vector<int> ring_of(n, -1);
  int num_rings = 0;
  if (!rings.empty()) {
    std::vector<std::pair<int, std::pair<double, int>>> sums;  // label -> (sum, count)
    std::vector<int> labels;
    for (int i = 0; i < n; ++i)
      if (usable[i]) labels.push_back(rings[i]);
    std::sort(labels.begin(), labels.end());
    labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
    std::vector<double> sum(labels.size(), 0.0);
    std::vector<int> count(labels.size(), 0);
    auto slot = [&](int label) {
      return static_cast<int>(std::lower_bound(labels.begin(), labels.end(), label) -
                              labels.begin());
    };
    for (int i = 0; i < n; ++i) {
      if (!usable[i]) continue;
      const int k = slot(rings[i]);
      sum[k] += elevation[i];
      ++count[k];
    }
    std::vector<int> order(labels.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](int x, int y) { return sum[x] / count[x] < sum[y] / count[y]; });
    std::vector<int> rank(labels.size());
    for (size_t r = 0; r < order.size(); ++r) rank[order[r]] = static_cast<int>(r);
    for (int i = 0; i < n; ++i)
      if (usable[i]) ring_of[i] = rank[slot(rings[i])];
    num_rings = static_cast<int>(labels.size());
  } else {
    std::vector<int> order;
    for (int i = 0; i < n; ++i)
      if (usable[i]) order.push_back(i);
    std::sort(order.begin(), order.end(),
              [&](int x, int y) { return elevation[x] < elevation[y]; });
    for (size_t k = 0; k < order.size(); ++k) {
      if (k == 0 || elevation[order[k]] - elevation[order[k - 1]] > 0.5 * b) ++num_rings;
      ring_of[order[k]] = num_rings - 1;
    }
  }
  // Per ring, (azimuth, point) sorted by azimuth, and the mean elevation.
  std::vector<std::vector<std::pair<double, int>>> by_ring(num_rings);
  std::vector<double> ring_elevation(num_rings, 0.0);
  for (int i = 0; i < n; ++i) {
    if (ring_of[i] < 0) continue;
    by_ring[ring_of[i]].emplace_back(azimuth[i], i);
    ring_elevation[ring_of[i]] += elevation[i];
  }
  for (int r = 0; r < num_rings; ++r) {
    if (!by_ring[r].empty()) ring_elevation[r] /= static_cast<double>(by_ring[r].size());
    std::sort(by_ring[r].begin(), by_ring[r].end());
  }
  cv::parallel_for_(cv::Range(0, num_rings), [&](const cv::Range& range) {
    for (int r = range.start; r < range.end; ++r) {
      const auto& ring = by_ring[r];
      const int m = static_cast<int>(ring.size());
      if (m < 2) continue;
      for (int k = 0; k < m; ++k) {
        const int k1 = (k + 1) % m;
        const double gap =
            k1 == 0 ? ring[0].first + 2.0 * kPi - ring[k].first : ring[k1].first - ring[k].first;
        if (gap > 0.25 * a && gap <= 1.5 * a) {
          neighbours[ring[k].second].next = ring[k1].second;
          neighbours[ring[k1].second].prev = ring[k].second;
        }
      }
    }
  });
  // Nearest azimuth of `az` on ring `r` within `a`, or -1.
  auto nearest = [&](int r, double az) {
    const auto& ring = by_ring[r];
    const int m = static_cast<int>(ring.size());
    if (m == 0) return -1;
    const int k = static_cast<int>(
        std::lower_bound(ring.begin(), ring.end(), std::make_pair(az, -1)) - ring.begin());
    int best = -1;
    double best_gap = a;
    for (int c : {k % m, (k + m - 1) % m}) {
      const double gap = std::abs(WrapAngle(ring[c].first - az));
      if (gap <= best_gap) {
        best_gap = gap;
        best = ring[c].second;
      }
    }
    return best;
  };
  cv::parallel_for_(cv::Range(0, num_rings), [&](const cv::Range& range) {
    for (int r = range.start; r < range.end; ++r) {
      for (const auto& [az, i] : by_ring[r]) {
        if (r + 1 < num_rings && ring_elevation[r + 1] - ring_elevation[r] <= 2.5 * b)
          neighbours[i].up = nearest(r + 1, az);
        if (r > 0 && ring_elevation[r] - ring_elevation[r - 1] <= 2.5 * b)
          neighbours[i].down = nearest(r - 1, az);
      }
    }
  });
  return neighbours;
}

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
  if (!(options.interior_extent > 0.0) || !(options.boundary_extent > 0.0) ||
      !(options.min_splat_radius_px >= 0.0) ||
      !(options.max_splat_radius_px >= options.min_splat_radius_px) ||
      !(options.depth_tolerance_m >= 0.0) || !(options.depth_tolerance_relative >= 0.0) ||
      !(options.surface_jump_m >= 0.0) || !(options.surface_jump_relative >= 0.0)) {
    throw Error(
        "fusion: the footprint extents must be > 0, 0 <= min_splat_radius_px <= "
        "max_splat_radius_px, and the depth tolerances and surface jumps >= 0");
  }
  const int n = static_cast<int>(points.size());
  FusedCloud out;
  out.rgb.assign(n, options.hidden_rgb);
  out.visible.assign(n, 0);
  out.pixel.assign(n, Eigen::Vector2f(kNaN, kNaN));
  out.range.assign(n, kNaN);
  out.depth = cv::Mat1f(height, width, kInf);
  if (n == 0) return out;

  // Sampling: the scan pattern and grid, else isotropic.
  out.scan = options.scan;
  if (!out.scan.valid()) {
    std::vector<Eigen::Vector3d> finite;
    std::vector<int> finite_rings;
    finite.reserve(n);
    for (int i = 0; i < n; ++i) {
      if (!points[i].allFinite()) continue;
      finite.push_back(points[i]);
      if (!rings.empty()) finite_rings.push_back(rings[i]);
    }
    out.scan = EstimateScanPattern(finite, finite_rings);
    if (!out.scan.valid()) out.isotropic_step = 1.5 * MedianNeighbourAngle(finite);
  }
  const bool grid = out.scan.valid();
  std::vector<ScanNeighbours> neighbours;
  if (grid) neighbours = FindScanNeighbours(points, rings, out.scan);
  const double step_az = grid ? out.scan.azimuth_step : out.isotropic_step;
  const double step_el = grid ? out.scan.elevation_step : out.isotropic_step;
  const double r_min = options.min_splat_radius_px;
  const double r_max = options.max_splat_radius_px;
  const Eigen::Matrix3d rotation = cam_from_lidar.RotationMatrix();
  const Eigen::Vector3d translation = cam_from_lidar.translation;

  // 1. Project every point (also those outside the image: they are
  // neighbours of points inside).
  std::vector<Eigen::Vector2d> uv(n);
  std::vector<char> projected(n, 0), inside(n, 0);
  std::vector<double> lidar_range(n, 0.0);
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      const Eigen::Vector3d& p = points[i];
      if (!p.allFinite()) continue;
      lidar_range[i] = p.norm();
      const Eigen::Vector3d p_cam = rotation * p + translation;
      Eigen::Vector2d& c = uv[i];
      if (!camera.Project(p_cam, &c) || !c.allFinite()) continue;
      projected[i] = 1;
      if (c.x() >= -0.5 && c.x() < width - 0.5 && c.y() >= -0.5 && c.y() < height - 0.5) {
        inside[i] = 1;
        out.pixel[i] = c.cast<float>();
        out.range[i] = static_cast<float>(p_cam.norm());
      }
    }
  });

  // 2. Footprints.
  enum Relation { kMissing, kSame, kNearer, kFarther };
  std::vector<Splat> splats(n);
  std::vector<char> boundary(n, 0);
  const double ext_in = options.interior_extent, ext_out = options.boundary_extent;
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      if (!inside[i]) continue;
      const Eigen::Vector3d& p = points[i];
      const Eigen::Vector2d& c = uv[i];
      const double r = lidar_range[i];
      const double jump = std::max(options.surface_jump_m, options.surface_jump_relative * r);
      auto relation = [&](int k) {
        if (k < 0) return kMissing;
        const double d = lidar_range[k] - r;
        return d > jump ? kFarther : (d < -jump ? kNearer : kSame);
      };
      // Scan tangents at p and the perpendicular footprint of one step.
      const double rho = std::hypot(p.x(), p.y());
      Eigen::Vector3d e_az = Eigen::Vector3d::UnitY(), e_el = Eigen::Vector3d::UnitX();
      if (rho > 1e-9 * r) {
        e_az = Eigen::Vector3d(-p.y() / rho, p.x() / rho, 0.0);
        const double sin_el = p.z() / r;
        e_el = Eigen::Vector3d(-sin_el * p.x() / rho, -sin_el * p.y() / rho, rho / r);
      }
      const Eigen::Vector3d p_cam = rotation * p + translation;
      auto perpendicular = [&](const Eigen::Vector3d& offset, const Eigen::Vector2d& fallback) {
        Eigen::Vector2d q;
        if (camera.Project(p_cam + rotation * offset, &q) && q.allFinite())
          return Eigen::Vector2d(q - c);
        return fallback;
      };
      // One axis: its unit vector j and its two limits.
      auto axis = [&](int prev, int next, const Eigen::Vector3d& offset,
                      const Eigen::Vector2d& fallback, Eigen::Vector2d* j, double* l_prev,
                      double* l_next) {
        if (!grid) {
          *j = perpendicular(offset, fallback);
          *l_prev = *l_next = ext_in;
          return;
        }
        Relation rp = relation(prev), rn = relation(next);
        // On a steep surface the range changes by more than the jump from
        // one return to the next; a neighbour still continues the surface
        // when it lies where the line from the other neighbour through the
        // point goes on (a depth edge leaves it far from that line).
        auto continues = [&](int k, int other) {
          return (points[k] - (2.0 * p - points[other])).norm() <= jump;
        };
        const bool prev_same = rp == kSame, next_same = rn == kSame;
        if (next_same && (rp == kNearer || rp == kFarther) && continues(prev, next)) rp = kSame;
        if (prev_same && (rn == kNearer || rn == kFarther) && continues(next, prev)) rn = kSame;
        const bool use_prev = rp == kSame && projected[prev];
        const bool use_next = rn == kSame && projected[next];
        if (use_prev && use_next) {
          *j = 0.5 * (uv[next] - uv[prev]);
        } else if (use_next) {
          *j = uv[next] - c;
        } else if (use_prev) {
          *j = c - uv[prev];
        } else {
          *j = perpendicular(offset, fallback);
        }
        *l_prev = (rp == kSame || rp == kNearer) ? ext_in : ext_out;
        *l_next = (rn == kSame || rn == kNearer) ? ext_in : ext_out;
      };
      const ScanNeighbours nb = grid ? neighbours[i] : ScanNeighbours();
      Eigen::Vector2d ja, je;
      double sa_prev, sa_next, te_prev, te_next;
      axis(nb.prev, nb.next, (grid ? rho : r) * step_az * e_az, Eigen::Vector2d(r_min, 0.0), &ja,
           &sa_prev, &sa_next);
      axis(nb.down, nb.up, r * step_el * e_el, Eigen::Vector2d(0.0, r_min), &je, &te_prev,
           &te_next);
      if (grid && std::max({sa_prev, sa_next, te_prev, te_next}) >= ext_out && ext_out > ext_in)
        boundary[i] = 1;
      // At most r_max from the point along each axis.
      const double la = std::max(sa_prev, sa_next), le = std::max(te_prev, te_next);
      ja = CapLength(ja, r_max / la);
      je = CapLength(je, r_max / le);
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
      s.s_prev = static_cast<float>(sa_prev);
      s.s_next = static_cast<float>(sa_next);
      s.t_prev = static_cast<float>(te_prev);
      s.t_next = static_cast<float>(te_next);
      double x_lo = c.x() - r_min, x_hi = c.x() + r_min, y_lo = c.y() - r_min, y_hi = c.y() + r_min;
      for (double sa : {-sa_prev, sa_next}) {
        for (double te : {-te_prev, te_next}) {
          const Eigen::Vector2d corner = c + sa * ja + te * je;
          x_lo = std::min(x_lo, corner.x());
          x_hi = std::max(x_hi, corner.x());
          y_lo = std::min(y_lo, corner.y());
          y_hi = std::max(y_hi, corner.y());
        }
      }
      s.x0 = std::max(0, static_cast<int>(std::ceil(x_lo)));
      s.x1 = std::min(width - 1, static_cast<int>(std::floor(x_hi)));
      s.y0 = std::max(0, static_cast<int>(std::ceil(y_lo)));
      s.y1 = std::min(height - 1, static_cast<int>(std::floor(y_hi)));
      s.range = out.range[i];
      static const char* dbg = std::getenv("FDBG");
      if (dbg) {
        double du, dv; std::sscanf(dbg, "%lf,%lf", &du, &dv);
        if (std::abs(c.x() - du) < 40 && std::abs(c.y() - dv) < 40)
          std::printf("DBG i %d uv %.1f %.1f r %.3f nb %d %d %d %d rel %d %d %d %d ja %.2f %.2f je %.2f %.2f lim %.2f %.2f %.2f %.2f\n",
            i, c.x(), c.y(), r, nb.prev, nb.next, nb.down, nb.up, relation(nb.prev), relation(nb.next), relation(nb.down), relation(nb.up),
            ja.x(), ja.y(), je.x(), je.y(), sa_prev, sa_next, te_prev, te_next);
      }
    }
  });
  for (int i = 0; i < n; ++i) out.boundary_points += boundary[i];

  // 3. Depth buffer: each thread owns a band of rows and draws the part of
  // every footprint that falls in it.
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
            const bool in = (a >= -s.s_prev && a <= s.s_next && b >= -s.t_prev && b <= s.t_next) ||
                            dx * dx + dy * dy <= r_min2;
            if (in && s.range < row[x]) row[x] = s.range;
          }
        }
      }
    }
  });

  // 4. Visibility test and colour.
  const double tol_m = options.depth_tolerance_m, tol_rel = options.depth_tolerance_relative;
  for (int i = 0; i < n; ++i) {
    if (!inside[i]) continue;
    const Splat& s = splats[i];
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
