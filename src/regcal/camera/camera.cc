// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/camera/camera.h"

#include <cmath>
#include <sstream>

#include "regcal/core/error.h"

namespace regcal {

bool PinholeModel::CamFromImg(const double* params, const double* uv, double* ray) {
  const double xd = (uv[0] - params[2]) / params[0];
  const double yd = (uv[1] - params[3]) / params[1];
  double x = xd, y = yd;
  // Newton on F(x, y) = distort(x, y) - (xd, yd), Jacobian by central
  // differences (the distortion is a smooth polynomial).
  for (int it = 0; it < 50; ++it) {
    double fx, fy;
    Distort(params, x, y, &fx, &fy);
    const double ex = fx - xd, ey = fy - yd;
    if (std::abs(ex) + std::abs(ey) < 1e-14) break;
    const double h = 1e-7;
    double ax, ay, bx, by, cx, cy, dx, dy;
    Distort(params, x + h, y, &ax, &ay);
    Distort(params, x - h, y, &bx, &by);
    Distort(params, x, y + h, &cx, &cy);
    Distort(params, x, y - h, &dx, &dy);
    const double j00 = (ax - bx) / (2 * h), j10 = (ay - by) / (2 * h);
    const double j01 = (cx - dx) / (2 * h), j11 = (cy - dy) / (2 * h);
    const double det = j00 * j11 - j01 * j10;
    if (std::abs(det) < 1e-12) return false;
    x -= (j11 * ex - j01 * ey) / det;
    y -= (-j10 * ex + j00 * ey) / det;
  }
  double fx, fy;
  Distort(params, x, y, &fx, &fy);
  if (!(std::abs(fx - xd) + std::abs(fy - yd) < 1e-9)) return false;
  if (x * x + y * y > params[9] * params[9]) return false;
  ray[0] = x;
  ray[1] = y;
  ray[2] = 1.0;
  return true;
}

double PinholeModel::MaxValidRadius(double k1, double k2, double k3) {
  // d/dr [r (1 + k1 r^2 + k2 r^4 + k3 r^6)] = 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6.
  const double cap = std::tan(85.0 * 3.14159265358979323846 / 180.0);
  const double step = 1e-3;
  for (double r = step; r < cap; r += step) {
    const double r2 = r * r;
    if (1.0 + r2 * (3 * k1 + r2 * (5 * k2 + r2 * 7 * k3)) <= 0.0) return r - step;
  }
  return cap;
}

Camera Camera::Pinhole(int width, int height, double fx, double fy, double cx,
                       double cy, const std::vector<double>& distortion) {
  if (!(distortion.empty() || distortion.size() == 4 || distortion.size() == 5)) {
    std::ostringstream s;
    s << "a pinhole camera takes 4 or 5 distortion coefficients (k1 k2 p1 p2 [k3]), got "
      << distortion.size();
    throw Error(s.str());
  }
  Camera c;
  c.model_id = CameraModelId::kPinhole;
  c.width = width;
  c.height = height;
  c.params.assign(PinholeModel::kNumParams, 0.0);
  c.params[0] = fx;
  c.params[1] = fy;
  c.params[2] = cx;
  c.params[3] = cy;
  for (size_t i = 0; i < distortion.size(); ++i) c.params[4 + i] = distortion[i];
  c.params[9] = PinholeModel::MaxValidRadius(c.params[4], c.params[5], c.params[8]);
  return c;
}

std::string Camera::ModelName() const {
  switch (model_id) {
    case CameraModelId::kPinhole: return "pinhole";
    case CameraModelId::kFisheye: return "fisheye";
    case CameraModelId::kOcam: return "ocam";
    case CameraModelId::kUnified: return "unified";
  }
  return "unknown";
}

bool Camera::HasDistortion() const {
  if (model_id != CameraModelId::kPinhole) return true;
  for (int i = 4; i <= 8; ++i)
    if (params[i] != 0.0) return true;
  return false;
}

Eigen::Matrix3d Camera::K() const {
  if (model_id != CameraModelId::kPinhole) {
    throw Error("the intrinsic matrix K exists only for the pinhole model, not for " +
                ModelName());
  }
  Eigen::Matrix3d k;
  k << params[0], 0, params[2], 0, params[1], params[3], 0, 0, 1;
  return k;
}

std::vector<double> Camera::OpenCvDistortion() const {
  if (model_id != CameraModelId::kPinhole) return {};
  return {params[4], params[5], params[6], params[7], params[8]};
}

bool Camera::Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const {
  switch (model_id) {
    case CameraModelId::kPinhole:
      return PinholeModel::CamFromImg(params.data(), pixel.data(), ray->data());
    default:
      return false;
  }
}

void Camera::Validate(const std::string& source) const {
  std::ostringstream s;
  if (width <= 0 || height <= 0 || width > 100000 || height > 100000) {
    s << source << ": image size " << width << "x" << height
      << " is not usable; give width and height in pixels (1..100000)";
    throw Error(s.str());
  }
  for (size_t i = 0; i < params.size(); ++i) {
    if (!std::isfinite(params[i])) {
      s << source << ": camera parameter " << i << " is not a finite number";
      throw Error(s.str());
    }
  }
  if (model_id == CameraModelId::kPinhole) {
    if (params.size() != PinholeModel::kNumParams || params[0] <= 0 || params[1] <= 0) {
      s << source << ": pinhole focal lengths fx, fy must be positive";
      throw Error(s.str());
    }
  }
}

}  // namespace regcal
