// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/solver/edge_alignment.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

namespace regcal {
namespace {

// E of the points q_i (already in the camera's axes at the start, relative to
// the camera centre) rotated by exp(delta).
double Cost(const Camera& camera, const cv::Mat1f& distance, const std::vector<Eigen::Vector3d>& q,
            const Eigen::Vector3d& delta, double tau) {
  const Eigen::Matrix3d r = RotationFromVector(delta);
  double sum = 0.0;
  const int w = distance.cols, h = distance.rows;
  for (const Eigen::Vector3d& p : q) {
    Eigen::Vector2d uv;
    const Eigen::Vector3d y = r * p;
    if (!camera.Project(y, &uv)) {
      sum += tau;
      continue;
    }
    const int x = static_cast<int>(std::lround(uv.x())), yy = static_cast<int>(std::lround(uv.y()));
    if (x < 0 || yy < 0 || x >= w || yy >= h) {
      sum += tau;
      continue;
    }
    sum += std::min<double>(distance(yy, x), tau);
  }
  return q.empty() ? 0.0 : sum / q.size();
}

}  // namespace

double EdgePixelsPerDegree(const Camera& camera) {
  const double pixels = PixelsPerDegreeNearAxis(camera);
  return pixels > 0.0 ? std::max(1e-3, pixels) : 1.0;
}

cv::Mat1f MaskOutlineDistance(const std::vector<cv::Mat1b>& masks, cv::Size size) {
  // 0 on outline pixels, 255 elsewhere (distanceTransform measures to zeros).
  cv::Mat1b not_outline(size, 255);
  const cv::Rect image(0, 0, size.width, size.height);
  for (const cv::Mat1b& mask : masks) {
    if (mask.size() != size) continue;
    const cv::Rect box = cv::boundingRect(mask);
    if (box.area() == 0) continue;
    const cv::Rect padded = cv::Rect(box.x - 1, box.y - 1, box.width + 2, box.height + 2) & image;
    cv::Mat1b eroded;
    cv::erode(mask(padded), eroded, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
    // Outline: in the mask, not in its erosion (a 4-neighbour outside, the
    // image border replicated so that it is no outline).
    cv::Mat1b outline = mask(padded) & ~eroded;
    not_outline(padded).setTo(0, outline);
  }
  cv::Mat1f distance;
  cv::distanceTransform(not_outline, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  return distance;
}

double EdgeAlignmentCost(const Camera& camera, const cv::Mat1f& outline_distance,
                         const std::vector<Eigen::Vector3d>& edge_points_in_lidar,
                         const Rigid3d& cam_from_lidar, double tau_px) {
  std::vector<Eigen::Vector3d> q;
  q.reserve(edge_points_in_lidar.size());
  for (const auto& p : edge_points_in_lidar) q.push_back(cam_from_lidar * p);
  return Cost(camera, outline_distance, q, Eigen::Vector3d::Zero(), tau_px);
}

EdgeAlignment AlignEdgesToMasks(const Camera& camera, const cv::Mat1f& outline_distance,
                                const std::vector<Eigen::Vector3d>& edge_points_in_lidar,
                                const Rigid3d& start, const EdgeAlignmentOptions& options) {
  EdgeAlignment out;
  out.cam_from_lidar = start;
  // Evenly subsampled edge points, in the start camera's axes about its centre.
  // Only the points that the start shows in the image take part: the
  // others are edges the camera does not see.
  std::vector<Eigen::Vector3d> seen;
  for (const Eigen::Vector3d& p : edge_points_in_lidar) {
    const Eigen::Vector3d in_cam = start * p;
    Eigen::Vector2d uv;
    if (camera.Project(in_cam, &uv) && uv.x() >= 0 && uv.y() >= 0 && uv.x() <= camera.width - 1 &&
        uv.y() <= camera.height - 1)
      seen.push_back(in_cam);
  }
  std::vector<Eigen::Vector3d> q;
  const size_t n = seen.size();
  const size_t stride =
      std::max<size_t>(1, (n + options.max_points - 1) / std::max(1, options.max_points));
  for (size_t i = 0; i < n; i += stride) q.push_back(seen[i]);
  out.points = static_cast<int>(q.size());
  out.cost_start = Cost(camera, outline_distance, q, Eigen::Vector3d::Zero(), options.final_tau_px);
  out.cost = out.cost_start;
  if (q.size() < 50) return out;

  const double ppd = EdgePixelsPerDegree(camera);
  auto tau_for = [&](double step_deg) { return std::max(options.final_tau_px, step_deg * ppd); };
  // 1. Grid over rotations about the camera axes.
  const double g = DegToRad(options.grid_step_deg);
  const int k =
      std::max(0, static_cast<int>(std::floor(options.search_deg / options.grid_step_deg)));
  std::vector<Eigen::Vector3d> grid;
  for (int i = -k; i <= k; ++i)
    for (int j = -k; j <= k; ++j)
      for (int l = -k; l <= k; ++l) grid.emplace_back(i * g, j * g, l * g);
  std::vector<double> grid_cost(grid.size());
  const double tau_grid = tau_for(options.grid_step_deg);
  cv::parallel_for_(cv::Range(0, static_cast<int>(grid.size())), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i)
      grid_cost[i] = Cost(camera, outline_distance, q, grid[i], tau_grid);
  });
  out.evaluations += static_cast<int>(grid.size());
  Eigen::Vector3d best =
      grid[std::min_element(grid_cost.begin(), grid_cost.end()) - grid_cost.begin()];
  // 2. Compass search with shrinking steps; tau follows the step.
  for (double step_deg = 0.5 * options.grid_step_deg; step_deg >= options.final_step_deg;
       step_deg *= 0.5) {
    const double h = DegToRad(step_deg);
    const double tau = tau_for(step_deg);
    double best_cost = Cost(camera, outline_distance, q, best, tau);
    ++out.evaluations;
    for (bool moved = true; moved;) {
      moved = false;
      Eigen::Vector3d candidate_best = best;
      for (int axis = 0; axis < 3; ++axis)
        for (int sign : {-1, 1}) {
          Eigen::Vector3d candidate = best;
          candidate[axis] += sign * h;
          const double c = Cost(camera, outline_distance, q, candidate, tau);
          ++out.evaluations;
          if (c < best_cost - 1e-12) {
            best_cost = c;
            candidate_best = candidate;
            moved = true;
          }
        }
      best = candidate_best;
    }
  }
  // The answer: R = exp(delta) R0, camera centre held.
  const double final_cost = Cost(camera, outline_distance, q, best, options.final_tau_px);
  if (final_cost < out.cost_start) {
    const Eigen::Matrix3d rotation = RotationFromVector(best) * start.RotationMatrix();
    const Eigen::Vector3d centre = start.TargetOriginInSource();
    out.cam_from_lidar = Rigid3d(rotation, -rotation * centre);
    out.cost = final_cost;
  }
  return out;
}

}  // namespace regcal
