// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#pragma once

#include <utility>
#include <vector>

#include <Eigen/Core>

namespace regcal {

// A triangle mesh of one planar lidar region. Faces are oriented
// consistently (counter-clockwise seen from the side the plane normal points to).
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;

  double Area() const;
  // Edges that belong to exactly one face, oriented as in that face
  // (from, to). For a consistently oriented planar mesh they form the outline
  // loops (outer outline counter-clockwise, holes clockwise), so that by
  // Green's theorem the integral over the mesh equals a sum over these edges.
  std::vector<std::pair<int, int>> BoundaryEdges() const;
};

// A plane n . X = offset with |n| = 1.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  double SignedDistance(const Eigen::Vector3d& x) const { return normal.dot(x) - offset; }
};

}  // namespace regcal
