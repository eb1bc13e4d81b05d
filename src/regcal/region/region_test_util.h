// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Helpers shared by the region/ tests (not part of the library): walls seen
// by a lidar at the camera's origin.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "regcal/core/rigid3.h"
#include "regcal/region/lidar_region.h"
#include "regcal/region/triangle_mesh.h"

namespace regcal {
namespace test {

// Lidar frame x forward, y left, z up; camera x right, y down, z forward,
// the camera at the lidar's origin.
inline Rigid3d CamFromLidarAtOrigin() {
  Eigen::Matrix3d r;
  r << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  return Rigid3d(r, Eigen::Vector3d::Zero());
}

// A wall x = distance (lidar frame) between azimuths +-half_width_deg and
// elevations [lo_deg, hi_deg], as a fine mesh of its angular box (vertices
// on the plane), so that its coverage is that box.
inline LidarRegion Wall(double distance, double half_width_deg, double lo_deg, double hi_deg) {
  TriangleMesh mesh;
  const int n = 20;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const double a = DegToRad(-half_width_deg + 2.0 * half_width_deg * i / n);
      const double e = DegToRad(lo_deg + (hi_deg - lo_deg) * j / n);
      // On the ray (cos e cos a, cos e sin a, sin e), at x = distance.
      const Eigen::Vector3d d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      mesh.vertices.push_back(d * (distance / d.x()));
    }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int v = i * (n + 1) + j;
      mesh.faces.push_back({v, v + n + 1, v + n + 2});
      mesh.faces.push_back({v, v + n + 2, v + 1});
    }
  return RegionFromMesh("wall", mesh);
}

}  // namespace test
}  // namespace regcal
