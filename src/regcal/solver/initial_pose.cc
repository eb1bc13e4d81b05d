// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/solver/initial_pose.h"

#include <limits>
#include <optional>

#include <Eigen/SVD>

#include "regcal/core/error.h"
#include "regcal/moments/sphere_moments.h"

namespace regcal {
namespace {

Eigen::Vector3d AreaCentroid(const TriangleMesh& mesh) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double area = 0;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d& a = mesh.vertices[f[0]];
    const Eigen::Vector3d& b = mesh.vertices[f[1]];
    const Eigen::Vector3d& c = mesh.vertices[f[2]];
    const double w = 0.5 * (b - a).cross(c - a).norm();
    sum += w * (a + b + c) / 3.0;
    area += w;
  }
  return area > 0 ? Eigen::Vector3d(sum / area) : Eigen::Vector3d::Zero();
}

}  // namespace

Rigid3d CentroidAlignmentPose(const Camera& camera, const std::vector<Frame>& frames) {
  // Index of the monomials s1, s2, s3 among the 17.
  const auto& e = SphereMonomialExponents();
  int ix = -1, iy = -1, iz = -1;
  for (int k = 0; k < kNumSphereMoments; ++k) {
    if (e[k] == std::array<int, 3>{1, 0, 0}) ix = k;
    if (e[k] == std::array<int, 3>{0, 1, 0}) iy = k;
    if (e[k] == std::array<int, 3>{0, 0, 1}) iz = k;
  }
  std::vector<Eigen::Vector3d> image_dirs, lidar_dirs;
  std::vector<double> weights;
  for (const Frame& frame : frames)
    for (const RegionPair& pair : frame.regions) {
      // Every 4th pixel suffices for a mean direction.
      const Moments17 m = MaskSphereMoments(pair.mask, camera, 1);
      const Eigen::Vector3d s(m[ix], m[iy], m[iz]);
      const Eigen::Vector3d c = AreaCentroid(pair.lidar.mesh);
      if (s.norm() == 0 || c.norm() == 0) continue;
      image_dirs.push_back(s.normalized());
      lidar_dirs.push_back(c.normalized());
      weights.push_back(m[0]);
    }
  if (image_dirs.empty()) {
    throw Error("no region to estimate an initial pose from; give masks inside the camera's "
                "field of view and non-empty lidar regions");
  }
  Eigen::Matrix3d rotation;
  if (image_dirs.size() == 1) {
    rotation = Eigen::Quaterniond::FromTwoVectors(lidar_dirs[0], image_dirs[0]).toRotationMatrix();
  } else {
    // Kabsch: H = sum w d s^T = U S V^T, R = V diag(1, 1, det(V U^T)) U^T.
    Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
    for (size_t k = 0; k < image_dirs.size(); ++k)
      h += weights[k] * lidar_dirs[k] * image_dirs[k].transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
    d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    rotation = svd.matrixV() * d * svd.matrixU().transpose();
  }
  return Rigid3d(rotation, Eigen::Vector3d::Zero());
}

CalibrationReport CalibrateWithoutGuess(const Camera& camera, const std::vector<Frame>& frames,
                                        const SolveOptions& options) {
  const Rigid3d aligned = CentroidAlignmentPose(camera, frames);
  // Mean image direction: the axis of the extra starts.
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  for (const Frame& frame : frames)
    for (const RegionPair& pair : frame.regions) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (const auto& v : pair.lidar.mesh.vertices) c += v;
      if (c.norm() > 0) axis += aligned.rotation * c.normalized();
    }
  axis = axis.norm() > 0 ? Eigen::Vector3d(axis.normalized()) : Eigen::Vector3d::UnitZ();
  std::optional<CalibrationReport> best;
  std::string last_error;
  for (int quarter = 0; quarter < 4; ++quarter) {
    const Rigid3d start(RotationFromVector(axis * (kPi / 2 * quarter)) * aligned.RotationMatrix(),
                        Eigen::Vector3d::Zero());
    try {
      CalibrationReport r = Calibrate(camera, frames, start, options);
      if (!best || r.solver.final_cost < best->solver.final_cost) best = std::move(r);
    } catch (const Error& e) {
      last_error = e.what();
    }
  }
  if (!best) {
    throw SolveError("no start converged without an initial guess (" + last_error +
                     "); give an initial cam_from_lidar");
  }
  best->warnings.push_back(
      "no initial pose was given: started from the alignment of the regions' centroid "
      "directions (4 starts, the lowest cost kept)");
  return *best;
}

}  // namespace regcal
