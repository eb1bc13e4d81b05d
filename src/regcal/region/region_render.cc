// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/region/region_render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Geometry>
#include <opencv2/core/utility.hpp>

#include "regcal/core/error.h"

namespace regcal {

// The mesh's faces in plane coordinates, and a uniform grid over their
// bounding box whose cell (i, j) lists (compressed-row) the faces whose
// bounding box overlaps it.
struct PlanarMeshLocator::Impl {
  Plane plane;
  PlaneFrame frame;
  std::vector<std::array<Eigen::Vector2d, 3>> triangles;
  Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();
  int nx = 1, ny = 1;
  Eigen::Vector2d cell_size = Eigen::Vector2d::Ones();
  std::vector<int> cell_begin;  // size nx * ny + 1
  std::vector<int> cell_faces;
  double tolerance = 0.0;  // for the edge functions, in squared length units

  explicit Impl(const Plane& p) : plane(p), frame(p) {}

  int CellX(double x) const {
    return std::clamp(static_cast<int>((x - lo.x()) / cell_size.x()), 0, nx - 1);
  }
  int CellY(double y) const {
    return std::clamp(static_cast<int>((y - lo.y()) / cell_size.y()), 0, ny - 1);
  }
};

PlanarMeshLocator::PlanarMeshLocator(const TriangleMesh& mesh, const Plane& plane) {
  auto impl = std::make_shared<Impl>(Plane{plane.normal.normalized(), plane.offset});
  const int nv = static_cast<int>(mesh.vertices.size());
  std::vector<Eigen::Vector2d> xy(nv);
  for (int i = 0; i < nv; ++i) xy[i] = impl->frame.ToPlane(mesh.vertices[i]);
  bool first = true;
  for (const Eigen::Vector3i& f : mesh.faces) {
    if ((f.array() < 0).any() || (f.array() >= nv).any()) {
      throw Error("PlanarMeshLocator: a face refers to a vertex that does not exist");
    }
    impl->triangles.push_back({xy[f[0]], xy[f[1]], xy[f[2]]});
    for (int k = 0; k < 3; ++k) {
      impl->lo = first ? xy[f[k]] : impl->lo.cwiseMin(xy[f[k]]);
      impl->hi = first ? xy[f[k]] : impl->hi.cwiseMax(xy[f[k]]);
      first = false;
    }
  }
  const int nf = static_cast<int>(impl->triangles.size());
  const Eigen::Vector2d size = impl->hi - impl->lo;
  const double extent = std::max(size.maxCoeff(), 1e-300);
  impl->tolerance = 1e-12 * extent * extent;
  // About one cell per face, with the cells as square as the box allows.
  if (nf > 0 && size.minCoeff() > 0.0) {
    const double aspect = size.x() / size.y();
    impl->nx = std::clamp(static_cast<int>(std::ceil(std::sqrt(nf * aspect))), 1, 2048);
    impl->ny = std::clamp(static_cast<int>(std::ceil(nf / static_cast<double>(impl->nx))), 1, 2048);
  }
  impl->cell_size =
      Eigen::Vector2d(std::max(size.x(), 1e-300) / impl->nx, std::max(size.y(), 1e-300) / impl->ny);
  std::vector<int> count(impl->nx * impl->ny + 1, 0);
  auto for_cells = [&](const std::array<Eigen::Vector2d, 3>& t, auto&& visit) {
    const Eigen::Vector2d a = t[0].cwiseMin(t[1]).cwiseMin(t[2]);
    const Eigen::Vector2d b = t[0].cwiseMax(t[1]).cwiseMax(t[2]);
    for (int j = impl->CellY(a.y()); j <= impl->CellY(b.y()); ++j) {
      for (int i = impl->CellX(a.x()); i <= impl->CellX(b.x()); ++i) visit(j * impl->nx + i);
    }
  };
  for (const auto& t : impl->triangles) for_cells(t, [&](int c) { ++count[c + 1]; });
  for (size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
  impl->cell_begin = count;
  impl->cell_faces.resize(count.back());
  for (int f = 0; f < nf; ++f) {
    for_cells(impl->triangles[f], [&](int c) { impl->cell_faces[count[c]++] = f; });
  }
  impl_ = std::move(impl);
}

// Inside (or on the edge of) a face: the three edge functions
// w_k = (t_{k+1} - t_k) x (uv - t_k) share one sign (either orientation),
// up to a tolerance relative to the mesh size.
bool PlanarMeshLocator::ContainsPlanePoint(const Eigen::Vector2d& uv) const {
  const Impl& m = *impl_;
  if (m.triangles.empty()) return false;
  const Eigen::Vector2d margin = Eigen::Vector2d::Constant(1e-9 * (m.hi - m.lo).maxCoeff());
  if ((uv.array() < (m.lo - margin).array()).any() ||
      (uv.array() > (m.hi + margin).array()).any()) {
    return false;
  }
  const int cell = m.CellY(uv.y()) * m.nx + m.CellX(uv.x());
  for (int k = m.cell_begin[cell]; k < m.cell_begin[cell + 1]; ++k) {
    const std::array<Eigen::Vector2d, 3>& t = m.triangles[m.cell_faces[k]];
    double w[3];
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector2d edge = t[(e + 1) % 3] - t[e], to = uv - t[e];
      w[e] = edge.x() * to.y() - edge.y() * to.x();
    }
    const bool non_negative = w[0] >= -m.tolerance && w[1] >= -m.tolerance && w[2] >= -m.tolerance;
    const bool non_positive = w[0] <= m.tolerance && w[1] <= m.tolerance && w[2] <= m.tolerance;
    if (non_negative || non_positive) {
      // A zero-area face contains nothing.
      const double area2 =
          (t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x();
      if (std::abs(area2) > m.tolerance) return true;
    }
  }
  return false;
}

// Plane n . X = offset meets origin + lambda dir at
// lambda = (offset - n . origin) / (n . dir); a hit needs lambda > 0 and the
// point inside the mesh.
double PlanarMeshLocator::IntersectRay(const Eigen::Vector3d& origin,
                                       const Eigen::Vector3d& dir) const {
  const Impl& m = *impl_;
  const double denom = m.plane.normal.dot(dir);
  if (!(std::abs(denom) > 1e-15 * dir.norm())) return -1.0;
  const double lambda = (m.plane.offset - m.plane.normal.dot(origin)) / denom;
  if (!(lambda > 0.0) || !std::isfinite(lambda)) return -1.0;
  return ContainsPlanePoint(m.frame.ToPlane(origin + lambda * dir)) ? lambda : -1.0;
}

double PlanarMeshLocator::IntersectRayFromOrigin(const Eigen::Vector3d& dir) const {
  return IntersectRay(Eigen::Vector3d::Zero(), dir);
}

namespace {

// Pixel box (inclusive) that holds the projection of a mesh, or the whole
// image when some point does not project. The projected region is bounded by
// the projected outline; for a camera with distortion the image of a straight
// edge is a curve, so the outline is sampled every 0.25 degrees seen from the
// camera, and the box gets a 2 pixel margin. An empty box (x1 < x0) means the
// region is outside the image.
cv::Rect PixelBounds(const Camera& camera, const Rigid3d& cam_from_lidar,
                     const TriangleMesh& mesh) {
  const cv::Rect full(0, 0, camera.width, camera.height);
  constexpr double kStep = 0.25 * kPi / 180.0;
  constexpr int kMaxPieces = 256;
  double u0 = std::numeric_limits<double>::infinity(), v0 = u0, u1 = -u0, v1 = -u0;
  auto add = [&](const Eigen::Vector3d& p_in_cam) {
    Eigen::Vector2d px;
    if (!camera.Project(p_in_cam, &px) || !px.allFinite()) return false;
    u0 = std::min(u0, px.x());
    u1 = std::max(u1, px.x());
    v0 = std::min(v0, px.y());
    v1 = std::max(v1, px.y());
    return true;
  };
  std::vector<Eigen::Vector3d> in_cam(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    in_cam[i] = cam_from_lidar * mesh.vertices[i];
    if (!add(in_cam[i])) return full;
  }
  for (const auto& [a, b] : mesh.BoundaryEdges()) {
    const Eigen::Vector3d& pa = in_cam[a];
    const Eigen::Vector3d& pb = in_cam[b];
    const double angle = std::atan2(pa.cross(pb).norm(), pa.dot(pb));
    const int pieces = std::min(kMaxPieces, static_cast<int>(std::ceil(angle / kStep)));
    for (int k = 1; k < pieces; ++k) {
      if (!add(pa + (pb - pa) * (static_cast<double>(k) / pieces))) return full;
    }
  }
  const int x0 = std::max(0, static_cast<int>(std::floor(u0)) - 2);
  const int y0 = std::max(0, static_cast<int>(std::floor(v0)) - 2);
  const int x1 = std::min(camera.width - 1, static_cast<int>(std::ceil(u1)) + 2);
  const int y1 = std::min(camera.height - 1, static_cast<int>(std::ceil(v1)) + 2);
  if (x1 < x0 || y1 < y0) return cv::Rect();
  return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
}

}  // namespace

// For pixel (u, v) with camera ray r = Unproject(u, v), the ray in the lidar
// frame is c + lambda R^T r with c = -R^T t the camera centre; the point it
// meets is lambda r in the camera frame, so lambda orders the hits by depth
// along the one ray and the smallest positive lambda wins.
cv::Mat RenderRegionLabels(const Camera& camera, const Rigid3d& cam_from_lidar,
                           const std::vector<const TriangleMesh*>& meshes,
                           const std::vector<Plane>& planes) {
  if (meshes.size() != planes.size()) {
    std::ostringstream s;
    s << "RenderRegionLabels: " << meshes.size() << " meshes but " << planes.size() << " planes";
    throw Error(s.str());
  }
  if (camera.width <= 0 || camera.height <= 0) {
    throw Error("RenderRegionLabels: the camera has no image size");
  }
  cv::Mat labels(camera.height, camera.width, CV_32S, cv::Scalar(0));
  std::vector<PlanarMeshLocator> locators;
  std::vector<cv::Rect> boxes;
  cv::Rect all;
  for (size_t k = 0; k < meshes.size(); ++k) {
    if (meshes[k] == nullptr) throw Error("RenderRegionLabels: a mesh pointer is null");
    locators.emplace_back(*meshes[k], planes[k]);
    boxes.push_back(meshes[k]->faces.empty() ? cv::Rect()
                                             : PixelBounds(camera, cam_from_lidar, *meshes[k]));
    all = all.area() == 0 ? boxes.back() : (boxes.back().area() == 0 ? all : all | boxes.back());
  }
  if (all.area() == 0) return labels;

  const Eigen::Matrix3d lidar_from_cam_rotation = cam_from_lidar.RotationMatrix().transpose();
  const Eigen::Vector3d centre = cam_from_lidar.TargetOriginInSource();
  cv::parallel_for_(cv::Range(all.y, all.y + all.height), [&](const cv::Range& rows) {
    std::vector<int> active;
    for (int v = rows.start; v < rows.end; ++v) {
      active.clear();
      for (size_t k = 0; k < boxes.size(); ++k) {
        if (v >= boxes[k].y && v < boxes[k].y + boxes[k].height)
          active.push_back(static_cast<int>(k));
      }
      if (active.empty()) continue;
      int* row = labels.ptr<int>(v);
      for (int u = all.x; u < all.x + all.width; ++u) {
        bool any = false;
        for (int k : active) any = any || (u >= boxes[k].x && u < boxes[k].x + boxes[k].width);
        if (!any) continue;
        Eigen::Vector3d ray;
        if (!camera.Unproject(Eigen::Vector2d(u, v), &ray) || !ray.allFinite()) continue;
        const Eigen::Vector3d dir = lidar_from_cam_rotation * ray;
        double best = std::numeric_limits<double>::infinity();
        int label = 0;
        for (int k : active) {
          if (u < boxes[k].x || u >= boxes[k].x + boxes[k].width) continue;
          const double lambda = locators[k].IntersectRay(centre, dir);
          if (lambda > 0.0 && lambda < best) {
            best = lambda;
            label = k + 1;
          }
        }
        row[u] = label;
      }
    }
  });
  return labels;
}

cv::Mat1b RenderRegionMask(const Camera& camera, const Rigid3d& cam_from_lidar,
                           const TriangleMesh& mesh, const Plane& plane) {
  const cv::Mat labels = RenderRegionLabels(camera, cam_from_lidar, {&mesh}, {plane});
  cv::Mat1b mask = labels > 0;  // 255 where true
  return mask;
}

}  // namespace regcal
