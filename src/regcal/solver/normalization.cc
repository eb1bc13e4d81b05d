// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/solver/normalization.h"

#include <algorithm>

namespace regcal {

LidarNormalization LidarNormalization::Fit(const std::vector<Eigen::Vector3d>& points) {
  LidarNormalization n;
  if (points.empty()) return n;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& p : points) sum += p;
  n.centre = sum / static_cast<double>(points.size());
  double extent = 0;
  for (const auto& p : points) extent = std::max(extent, (p - n.centre).cwiseAbs().maxCoeff());
  n.scale = extent > 0 ? 0.5 / extent : 1.0;
  return n;
}

Rigid3d LidarNormalization::ToNormalised(const Rigid3d& cam_from_lidar) const {
  return Rigid3d(cam_from_lidar.rotation,
                 scale * (cam_from_lidar.rotation * centre + cam_from_lidar.translation));
}

Rigid3d LidarNormalization::FromNormalised(const Rigid3d& cam_from_normalised_lidar) const {
  const Eigen::Quaterniond& r = cam_from_normalised_lidar.rotation;
  return Rigid3d(r, cam_from_normalised_lidar.translation / scale - r * centre);
}

}  // namespace regcal
