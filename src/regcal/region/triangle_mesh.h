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

// Coordinates in a plane: X = origin + x * u + y * v, with origin = offset * n
// (the foot of the perpendicular from the frame's origin) and (u, v) an
// orthonormal basis with u x v = n, so that counter-clockwise in (x, y) is
// counter-clockwise seen from the side n points to. The basis is a fixed
// function of n (the same everywhere in regcal).
struct PlaneFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v = Eigen::Vector3d::UnitY();

  explicit PlaneFrame(const Plane& plane);
  // Orthogonal projection onto the plane, in plane coordinates.
  Eigen::Vector2d ToPlane(const Eigen::Vector3d& x) const {
    const Eigen::Vector3d d = x - origin;
    return Eigen::Vector2d(u.dot(d), v.dot(d));
  }
  Eigen::Vector3d FromPlane(const Eigen::Vector2d& xy) const {
    return origin + xy.x() * u + xy.y() * v;
  }
};

}  // namespace regcal
