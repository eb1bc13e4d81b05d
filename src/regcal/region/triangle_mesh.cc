// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/region/triangle_mesh.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Geometry>

namespace regcal {

// Sum over faces of |(b - a) x (c - a)| / 2.
double TriangleMesh::Area() const {
  double area = 0.0;
  for (const Eigen::Vector3i& f : faces) {
    const Eigen::Vector3d& a = vertices[f[0]];
    const Eigen::Vector3d& b = vertices[f[1]];
    const Eigen::Vector3d& c = vertices[f[2]];
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

// An undirected edge {i, j} is a boundary edge when exactly one face uses it;
// it is returned as (from, to) in that face's vertex order. Order of the
// result: by face, then by edge within the face (deterministic).
std::vector<std::pair<int, int>> TriangleMesh::BoundaryEdges() const {
  std::map<std::pair<int, int>, int> uses;
  for (const Eigen::Vector3i& f : faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  }
  std::vector<std::pair<int, int>> edges;
  for (const Eigen::Vector3i& f : faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      if (uses[{std::min(a, b), std::max(a, b)}] == 1) edges.emplace_back(a, b);
    }
  }
  return edges;
}

// u = the coordinate axis most orthogonal to n, made orthogonal to n and
// normalised; v = n x u, so that u x v = u x (n x u) = n (u . u) - u (u . n) = n.
PlaneFrame::PlaneFrame(const Plane& plane) {
  const Eigen::Vector3d n = plane.normal.normalized();
  origin = plane.offset * n;
  int k = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(n[i]) < std::abs(n[k])) k = i;
  }
  const Eigen::Vector3d axis = Eigen::Vector3d::Unit(k);
  u = (axis - axis.dot(n) * n).normalized();
  v = n.cross(u);
}

}  // namespace regcal
