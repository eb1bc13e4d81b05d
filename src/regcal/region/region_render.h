// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Exact rendering of planar meshes on a camera's pixel grid, for any camera
// model: a pixel belongs to a region when the ray through its centre hits the
// region's mesh; nearer regions occlude farther ones.
#pragma once

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "regcal/camera/camera.h"
#include "regcal/core/rigid3.h"
#include "regcal/region/triangle_mesh.h"

namespace regcal {

// Point-in-mesh queries in the mesh's plane, accelerated by a uniform grid of
// triangles. Build once per mesh.
class PlanarMeshLocator {
 public:
  explicit PlanarMeshLocator(const TriangleMesh& mesh, const Plane& plane);
  // Ray from the origin along `dir` (same frame as the mesh). Returns the
  // ray parameter lambda > 0 at the hit (point = lambda * dir), or a negative
  // value when the ray misses the mesh.
  double IntersectRayFromOrigin(const Eigen::Vector3d& dir) const;
  // Ray origin + lambda * dir.
  double IntersectRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;
  bool ContainsPlanePoint(const Eigen::Vector2d& uv) const;  // plane coordinates

 private:
  // implementation detail
  struct Impl;
  std::shared_ptr<const Impl> impl_;
};

// Label image (CV_32S): 0 = no region, k + 1 = region k, occlusion resolved
// by the nearest hit. Meshes are in the lidar frame.
cv::Mat RenderRegionLabels(const Camera& camera, const Rigid3d& cam_from_lidar,
                           const std::vector<const TriangleMesh*>& meshes,
                           const std::vector<Plane>& planes);

// One region alone, as a 0/255 mask of the camera's size.
cv::Mat1b RenderRegionMask(const Camera& camera, const Rigid3d& cam_from_lidar,
                           const TriangleMesh& mesh, const Plane& plane);

}  // namespace regcal
