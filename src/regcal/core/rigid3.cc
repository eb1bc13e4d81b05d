// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/core/rigid3.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "regcal/core/error.h"

namespace regcal {

Eigen::Matrix4d Rigid3d::ToMatrix4() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = RotationMatrix();
  m.topRightCorner<3, 1>() = translation;
  return m;
}

Rigid3d Rigid3d::FromMatrix4(const Eigen::Matrix4d& m, double tolerance) {
  if (!m.allFinite()) {
    throw Error("the 4x4 pose holds a non-finite number (NaN or infinity)");
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double ortho = (r * r.transpose() - Eigen::Matrix3d::Identity()).norm();
  const double det = r.determinant();
  const Eigen::RowVector4d bottom = m.row(3);
  if (ortho > tolerance || std::abs(det - 1.0) > tolerance ||
      (bottom - Eigen::RowVector4d(0, 0, 0, 1)).norm() > tolerance) {
    std::ostringstream s;
    s << "the 4x4 pose is not a rigid transform (|R R^T - I| = " << ortho
      << ", det R = " << det
      << ", bottom row must be 0 0 0 1); give a rotation and a translation in "
         "metres, row-major, as target_from_source";
    throw Error(s.str());
  }
  // Re-orthonormalise the small residual so that downstream maths is exact.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d r_clean = svd.matrixU() * svd.matrixV().transpose();
  return Rigid3d(r_clean, m.topRightCorner<3, 1>());
}

Rigid3d Rigid3d::Inverse() const {
  const Eigen::Quaterniond inv = rotation.conjugate();
  return Rigid3d(inv, -(inv * translation));
}

Rigid3d Rigid3d::operator*(const Rigid3d& b_from_c) const {
  return Rigid3d(rotation * b_from_c.rotation,
                 rotation * b_from_c.translation + translation);
}

double RotationErrorDeg(const Rigid3d& estimate, const Rigid3d& truth) {
  const Eigen::Matrix3d d = estimate.RotationMatrix() * truth.RotationMatrix().transpose();
  const double c = std::clamp((d.trace() - 1.0) / 2.0, -1.0, 1.0);
  // acos is ill-conditioned near 0; use atan2 of the skew part's norm.
  const Eigen::Vector3d w(d(2, 1) - d(1, 2), d(0, 2) - d(2, 0), d(1, 0) - d(0, 1));
  return RadToDeg(std::atan2(0.5 * w.norm(), c));
}

double TranslationError(const Rigid3d& estimate, const Rigid3d& truth) {
  return (estimate.translation - truth.translation).norm();
}

double CentreError(const Rigid3d& estimate, const Rigid3d& truth) {
  return (estimate.TargetOriginInSource() - truth.TargetOriginInSource()).norm();
}

Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix();
}

}  // namespace regcal
