// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/camera/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "regcal/core/error.h"
#include "regcal/core/rigid3.h"

namespace regcal {
namespace {

// Largest `x` in [0, cap] such that f > 0 on [0, x], given f(0) > 0: a scan
// with `step`, then bisection on the first sign change.
template <typename F>
double FirstNonPositive(const F& f, double step, double cap) {
  for (double x = step; x <= cap + 0.5 * step; x += step) {
    const double at = std::min(x, cap);
    if (!(f(at) > 0.0)) {
      double lo = at - step, hi = at;
      for (int i = 0; i < 100 && hi - lo > 1e-15 * (1.0 + hi); ++i) {
        const double mid = 0.5 * (lo + hi);
        (f(mid) > 0.0 ? lo : hi) = mid;
      }
      return lo;
    }
  }
  return cap;
}

}  // namespace

namespace camera_internal {

bool RadTanUndistort(const double* k, double xd, double yd, double* x_out, double* y_out) {
  double x = xd, y = yd;
  // Newton on F(x, y) = distort(x, y) - (xd, yd), Jacobian by central
  // differences (the distortion is a smooth polynomial).
  for (int it = 0; it < 50; ++it) {
    double fx, fy;
    RadTanDistort(k, x, y, &fx, &fy);
    const double ex = fx - xd, ey = fy - yd;
    if (std::abs(ex) + std::abs(ey) < 1e-14) break;
    const double h = 1e-7;
    double ax, ay, bx, by, cx, cy, dx, dy;
    RadTanDistort(k, x + h, y, &ax, &ay);
    RadTanDistort(k, x - h, y, &bx, &by);
    RadTanDistort(k, x, y + h, &cx, &cy);
    RadTanDistort(k, x, y - h, &dx, &dy);
    const double j00 = (ax - bx) / (2 * h), j10 = (ay - by) / (2 * h);
    const double j01 = (cx - dx) / (2 * h), j11 = (cy - dy) / (2 * h);
    const double det = j00 * j11 - j01 * j10;
    if (std::abs(det) < 1e-12) return false;
    x -= (j11 * ex - j01 * ey) / det;
    y -= (-j10 * ex + j00 * ey) / det;
  }
  double fx, fy;
  RadTanDistort(k, x, y, &fx, &fy);
  if (!(std::abs(fx - xd) + std::abs(fy - yd) < 1e-9)) return false;
  *x_out = x;
  *y_out = y;
  return true;
}

}  // namespace camera_internal

// ------------------------------------------------------------- pinhole ----

bool PinholeModel::CamFromImg(const double* params, const double* uv, double* ray) {
  const double xd = (uv[0] - params[2]) / params[0];
  const double yd = (uv[1] - params[3]) / params[1];
  double x, y;
  if (!camera_internal::RadTanUndistort(params + 4, xd, yd, &x, &y)) return false;
  if (x * x + y * y > params[9] * params[9]) return false;
  ray[0] = x;
  ray[1] = y;
  ray[2] = 1.0;
  return true;
}

double PinholeModel::MaxValidRadius(double k1, double k2, double k3) {
  // d/dr [r (1 + k1 r^2 + k2 r^4 + k3 r^6)] = 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6.
  const double cap = std::tan(85.0 * kPi / 180.0);
  const double step = 1e-3;
  for (double r = step; r < cap; r += step) {
    const double r2 = r * r;
    if (1.0 + r2 * (3 * k1 + r2 * (5 * k2 + r2 * 7 * k3)) <= 0.0) return r - step;
  }
  return cap;
}

// ------------------------------------------------------------- fisheye ----

namespace {

// d theta_d / d theta = 1 + 3 k1 t^2 + 5 k2 t^4 + 7 k3 t^6 + 9 k4 t^8.
double FisheyeSlope(const double* k, double theta) {
  const double t2 = theta * theta;
  return 1.0 + t2 * (3 * k[0] + t2 * (5 * k[1] + t2 * (7 * k[2] + t2 * 9 * k[3])));
}

}  // namespace

double FisheyeModel::MaxValidTheta(double k1, double k2, double k3, double k4) {
  const double k[4] = {k1, k2, k3, k4};
  return FirstNonPositive([&](double t) { return FisheyeSlope(k, t); }, 1e-4, kPi);
}

bool FisheyeModel::CamFromImg(const double* params, const double* uv, double* ray) {
  const double mx = (uv[0] - params[2]) / params[0];
  const double my = (uv[1] - params[3]) / params[1];
  const double theta_d = std::sqrt(mx * mx + my * my);
  if (!std::isfinite(theta_d)) return false;
  if (theta_d == 0.0) {
    ray[0] = 0.0;
    ray[1] = 0.0;
    ray[2] = 1.0;
    return true;
  }
  const double theta_max = params[8];
  if (!(theta_d <= DistortTheta(params, theta_max))) return false;
  // theta_d(theta) increases on [0, theta_max]: safeguarded Newton.
  double lo = 0.0, hi = theta_max;
  double theta = std::min(theta_d, theta_max);
  for (int it = 0; it < 200; ++it) {
    const double f = DistortTheta(params, theta) - theta_d;
    if (f == 0.0) break;
    (f < 0.0 ? lo : hi) = theta;
    const double slope = FisheyeSlope(params + 4, theta);
    double next = theta - f / slope;
    if (!(slope > 0.0) || !(next >= lo && next <= hi)) next = 0.5 * (lo + hi);
    const double change = std::abs(next - theta);
    theta = next;
    if (change < 1e-15 * (1.0 + theta)) break;
  }
  if (!(std::abs(DistortTheta(params, theta) - theta_d) < 1e-12 * (1.0 + theta_d))) return false;
  const double sin_theta = std::sin(theta);
  ray[0] = sin_theta * mx / theta_d;
  ray[1] = sin_theta * my / theta_d;
  ray[2] = std::cos(theta);
  return true;
}

// ---------------------------------------------------------------- ocam ----

bool OcamModel::HasValidLayout(const std::vector<double>& params) {
  if (params.size() < static_cast<size_t>(kHeaderSize)) return false;
  const double n_pol = params[kNumPolIdx], n_inv = params[kNumInvPolIdx];
  if (!(n_pol >= 1 && n_pol <= kMaxCoefficients && n_pol == std::floor(n_pol))) return false;
  if (!(n_inv >= 1 && n_inv <= kMaxCoefficients && n_inv == std::floor(n_inv))) return false;
  return params.size() == static_cast<size_t>(kHeaderSize + n_pol + n_inv);
}

bool OcamModel::SolveRadiusScale(const double* pol, int n_pol, const double* invpol, int n_inv,
                                 double r_valid, double cos_phi, double sin_phi, double* s_out) {
  using camera_internal::Polynomial;
  using camera_internal::PolynomialDerivative;
  double lo = 0.0, hi = r_valid / sin_phi;
  // OCamCalib's theta = atan(z_ocam / |(x, y)|) = atan2(-cos phi, sin phi).
  const double theta = std::atan2(-cos_phi, sin_phi);
  double s = Polynomial(invpol, n_inv, theta) / sin_phi;
  if (!(s > lo && s < hi)) s = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    const double r = s * sin_phi;
    const double g = s * cos_phi + Polynomial(pol, n_pol, r);
    if (g == 0.0) {
      *s_out = s;
      return true;
    }
    (g < 0.0 ? lo : hi) = s;
    const double dg = cos_phi + sin_phi * PolynomialDerivative(pol, n_pol, r);
    double next = s - g / dg;
    if (!(dg > 0.0) || !(next >= lo && next <= hi)) next = 0.5 * (lo + hi);
    const double change = std::abs(next - s) * sin_phi;  // in pixels
    s = next;
    if (change < 1e-12 * (1.0 + r_valid)) {
      *s_out = s;
      return true;
    }
  }
  return false;
}

bool OcamModel::CamFromImg(const double* params, const double* uv, double* ray) {
  const double r_valid = params[kRValidIdx];
  if (!(r_valid > 0.0)) return false;
  const double row = uv[1] - params[kXcIdx], col = uv[0] - params[kYcIdx];
  const double c = params[kCIdx], d = params[kDIdx], e = params[kEIdx];
  const double inv_det = 1.0 / (c - d * e);
  const double xp = inv_det * (row - d * col);
  const double yp = inv_det * (-e * row + c * col);
  const double r = std::sqrt(xp * xp + yp * yp);
  if (!(r <= r_valid)) return false;
  const double zp = camera_internal::Polynomial(params + kHeaderSize, NumPol(params), r);
  // (x, y, z)_ours = (y, x, -z)_ocam.
  ray[0] = yp;
  ray[1] = xp;
  ray[2] = -zp;
  return true;
}

void OcamModel::ComputeValidField(int width, int height, std::vector<double>* params_ptr) {
  std::vector<double>& params = *params_ptr;
  params[kRValidIdx] = 0.0;
  params[kPhiMaxIdx] = 0.0;
  if (!HasValidLayout(params)) return;
  const double* pol = params.data() + kHeaderSize;
  const int n_pol = NumPol(params.data());
  const double xc = params[kXcIdx], yc = params[kYcIdx];
  const double c = params[kCIdx], d = params[kDIdx], e = params[kEIdx];
  const double det = c - d * e;
  if (!(det > 0.0) || !(pol[0] < 0.0)) return;
  // The image rectangle's corners (pixel edges at -0.5 and size - 0.5) in the
  // affine-corrected plane; the map is linear, so the farthest point of the
  // rectangle is a corner.
  double r_corner = 0.0;
  for (const double row : {-0.5, height - 0.5}) {
    for (const double col : {-0.5, width - 0.5}) {
      const double xp = ((row - xc) - d * (col - yc)) / det;
      const double yp = (-e * (row - xc) + c * (col - yc)) / det;
      r_corner = std::max(r_corner, std::sqrt(xp * xp + yp * yp));
    }
  }
  if (!std::isfinite(r_corner) || r_corner > 1e5) return;
  // phi(r) = atan2(r, -pol(r)) increases while r pol'(r) - pol(r) > 0
  // (positive at r = 0 since a0 < 0).
  const auto slope = [&](double r) {
    return r * camera_internal::PolynomialDerivative(pol, n_pol, r) -
           camera_internal::Polynomial(pol, n_pol, r);
  };
  const double r_valid = FirstNonPositive(slope, 0.25, r_corner);
  if (!(r_valid >= 1.0)) return;
  params[kRValidIdx] = r_valid;
  params[kPhiMaxIdx] = std::atan2(r_valid, -camera_internal::Polynomial(pol, n_pol, r_valid));
}

double OcamModel::InversePolyMaxErrorPx(const double* params) {
  const double r_valid = params[kRValidIdx];
  if (!(r_valid > 0.0)) return std::numeric_limits<double>::infinity();
  const double c = params[kCIdx], d = params[kDIdx], e = params[kEIdx];
  double worst = 0.0;
  for (int a = 0; a < 16; ++a) {
    const double angle = 2.0 * kPi * a / 16;
    for (int i = 1; i <= 100; ++i) {
      // A point at radius r of the affine-corrected plane, as a pixel.
      const double xp = r_valid * i / 100 * std::cos(angle);
      const double yp = r_valid * i / 100 * std::sin(angle);
      const double uv[2] = {params[kYcIdx] + e * xp + yp, params[kXcIdx] + c * xp + d * yp};
      double ray[3], back[2];
      if (!CamFromImg(params, uv, ray)) continue;
      World2Cam(params, ray, back);
      worst = std::max(worst, std::hypot(back[0] - uv[0], back[1] - uv[1]));
    }
  }
  return worst;
}

// ------------------------------------------------------------- unified ----

double UnifiedModel::MaxValidRadius(double xi, double k1, double k2) {
  // Smallest positive root s = r^2 of 1 + 3 k1 s + 5 k2 s^2 (a quadratic in
  // the stable form q = -(b + sign(b) sqrt(b^2 - 4 a c)) / 2, roots q/a, c/q).
  double r_max = 1e6;
  const double a = 5 * k2, b = 3 * k1;
  double s = std::numeric_limits<double>::infinity();
  if (a == 0.0) {
    if (b < 0.0) s = -1.0 / b;
  } else {
    const double disc = b * b - 4 * a;
    if (disc >= 0.0) {
      const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
      for (const double root : {q / a, q != 0.0 ? 1.0 / q : -1.0}) {
        if (root > 0.0) s = std::min(s, root);
      }
    }
  }
  if (std::isfinite(s)) r_max = std::min(r_max, std::sqrt(s));
  // For xi > 1 the projection folds at z_s = -1/xi, where |m| = 1/sqrt(xi^2 - 1).
  if (xi > 1.0) r_max = std::min(r_max, 1.0 / std::sqrt(xi * xi - 1.0));
  return r_max;
}

bool UnifiedModel::CamFromImg(const double* params, const double* uv, double* ray) {
  const double xd = (uv[0] - params[2]) / params[0];
  const double yd = (uv[1] - params[3]) / params[1];
  const double k[5] = {params[5], params[6], params[7], params[8], 0.0};
  double mx, my;
  if (!camera_internal::RadTanUndistort(k, xd, yd, &mx, &my)) return false;
  const double r2 = mx * mx + my * my;
  if (!(r2 <= params[9] * params[9])) return false;
  const double xi = params[4];
  const double disc = 1.0 + (1.0 - xi * xi) * r2;
  if (!(disc >= 0.0)) return false;
  const double lambda = (xi + std::sqrt(disc)) / (r2 + 1.0);
  ray[0] = lambda * mx;
  ray[1] = lambda * my;
  ray[2] = lambda - xi;
  // The fold itself (1 + xi z_s = 0) has no unique ray.
  if (!(lambda > 0.0) || !(1.0 + xi * ray[2] > 0.0)) return false;
  return true;
}

// -------------------------------------------------------------- Camera ----

Camera Camera::Pinhole(int width, int height, double fx, double fy, double cx, double cy,
                       const std::vector<double>& distortion) {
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

Camera Camera::Fisheye(int width, int height, double fx, double fy, double cx, double cy,
                       const std::vector<double>& distortion) {
  if (!(distortion.empty() || distortion.size() == 4)) {
    std::ostringstream s;
    s << "a fisheye camera takes 4 distortion coefficients (k1 k2 k3 k4), got "
      << distortion.size();
    throw Error(s.str());
  }
  Camera c;
  c.model_id = CameraModelId::kFisheye;
  c.width = width;
  c.height = height;
  c.params.assign(FisheyeModel::kNumParams, 0.0);
  c.params[0] = fx;
  c.params[1] = fy;
  c.params[2] = cx;
  c.params[3] = cy;
  for (size_t i = 0; i < distortion.size(); ++i) c.params[4 + i] = distortion[i];
  c.params[8] = FisheyeModel::MaxValidTheta(c.params[4], c.params[5], c.params[6], c.params[7]);
  return c;
}

Camera Camera::Ocam(int width, int height, const std::vector<double>& pol,
                    const std::vector<double>& invpol, double xc_row, double yc_col, double c,
                    double d, double e) {
  const auto check_count = [](const std::vector<double>& poly, const char* name) {
    if (poly.empty() || poly.size() > static_cast<size_t>(OcamModel::kMaxCoefficients)) {
      std::ostringstream s;
      s << "an ocam camera's " << name << " takes 1 to " << OcamModel::kMaxCoefficients
        << " coefficients, got " << poly.size();
      throw Error(s.str());
    }
  };
  check_count(pol, "poly (cam2world)");
  check_count(invpol, "inverse_poly (world2cam)");
  Camera cam;
  cam.model_id = CameraModelId::kOcam;
  cam.width = width;
  cam.height = height;
  cam.params.assign(OcamModel::kHeaderSize, 0.0);
  cam.params[OcamModel::kNumPolIdx] = static_cast<double>(pol.size());
  cam.params[OcamModel::kNumInvPolIdx] = static_cast<double>(invpol.size());
  cam.params[OcamModel::kXcIdx] = xc_row;
  cam.params[OcamModel::kYcIdx] = yc_col;
  cam.params[OcamModel::kCIdx] = c;
  cam.params[OcamModel::kDIdx] = d;
  cam.params[OcamModel::kEIdx] = e;
  cam.params.insert(cam.params.end(), pol.begin(), pol.end());
  cam.params.insert(cam.params.end(), invpol.begin(), invpol.end());
  OcamModel::ComputeValidField(width, height, &cam.params);
  return cam;
}

Camera Camera::Unified(int width, int height, double fx, double fy, double cx, double cy, double xi,
                       const std::vector<double>& distortion) {
  if (!(distortion.empty() || distortion.size() == 4)) {
    std::ostringstream s;
    s << "a unified camera takes 4 distortion coefficients (k1 k2 p1 p2), got "
      << distortion.size();
    throw Error(s.str());
  }
  Camera c;
  c.model_id = CameraModelId::kUnified;
  c.width = width;
  c.height = height;
  c.params.assign(UnifiedModel::kNumParams, 0.0);
  c.params[0] = fx;
  c.params[1] = fy;
  c.params[2] = cx;
  c.params[3] = cy;
  c.params[4] = xi;
  for (size_t i = 0; i < distortion.size(); ++i) c.params[5 + i] = distortion[i];
  c.params[9] = UnifiedModel::MaxValidRadius(xi, c.params[5], c.params[6]);
  return c;
}

std::string Camera::ModelName() const {
  switch (model_id) {
    case CameraModelId::kPinhole:
      return PinholeModel::kName;
    case CameraModelId::kFisheye:
      return FisheyeModel::kName;
    case CameraModelId::kOcam:
      return OcamModel::kName;
    case CameraModelId::kUnified:
      return UnifiedModel::kName;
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
    throw Error("the intrinsic matrix K exists only for the pinhole model, not for " + ModelName());
  }
  Eigen::Matrix3d k;
  k << params[0], 0, params[2], 0, params[1], params[3], 0, 0, 1;
  return k;
}

std::vector<double> Camera::OpenCvDistortion() const {
  if (model_id != CameraModelId::kPinhole) return {};
  return {params[4], params[5], params[6], params[7], params[8]};
}

double Camera::MaxFieldAngleDeg() const {
  constexpr double kDeg = 180.0 / kPi;
  switch (model_id) {
    case CameraModelId::kPinhole:
      return std::atan(params[9]) * kDeg;
    case CameraModelId::kFisheye:
      return params[8] * kDeg;
    case CameraModelId::kOcam:
      return params[OcamModel::kPhiMaxIdx] * kDeg;
    case CameraModelId::kUnified: {
      // Lift |m| = r_max to the sphere (see UnifiedModel).
      const double xi = params[4], r = params[9], r2 = r * r;
      const double lambda =
          (xi + std::sqrt(std::max(0.0, 1.0 + (1.0 - xi * xi) * r2))) / (r2 + 1.0);
      return std::atan2(lambda * r, lambda - xi) * kDeg;
    }
  }
  return 0.0;
}

bool Camera::Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const {
  switch (model_id) {
    case CameraModelId::kPinhole:
      if (params.size() != PinholeModel::kNumParams) return false;
      return PinholeModel::CamFromImg(params.data(), pixel.data(), ray->data());
    case CameraModelId::kFisheye:
      if (params.size() != FisheyeModel::kNumParams) return false;
      return FisheyeModel::CamFromImg(params.data(), pixel.data(), ray->data());
    case CameraModelId::kOcam:
      if (!OcamModel::HasValidLayout(params)) return false;
      return OcamModel::CamFromImg(params.data(), pixel.data(), ray->data());
    case CameraModelId::kUnified:
      if (params.size() != UnifiedModel::kNumParams) return false;
      return UnifiedModel::CamFromImg(params.data(), pixel.data(), ray->data());
  }
  return false;
}

namespace {

// The user-facing name of parameter `i` of a model, for messages.
std::string ParamName(const Camera& camera, size_t i) {
  static const char* const kPinhole[] = {"fx", "fy", "cx", "cy", "k1",
                                         "k2", "p1", "p2", "k3", "r_max (derived)"};
  static const char* const kFisheye[] = {
      "fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4", "theta_max (derived)"};
  static const char* const kUnified[] = {"fx", "fy", "cx", "cy", "xi",
                                         "k1", "k2", "p1", "p2", "r_max (derived)"};
  static const char* const kOcamHeader[] = {
      "poly count", "inverse_poly count", "center row (xc)",   "center column (yc)", "affine c",
      "affine d",   "affine e",           "r_valid (derived)", "phi_max (derived)"};
  switch (camera.model_id) {
    case CameraModelId::kPinhole:
      if (i < 10) return kPinhole[i];
      break;
    case CameraModelId::kFisheye:
      if (i < 9) return kFisheye[i];
      break;
    case CameraModelId::kUnified:
      if (i < 10) return kUnified[i];
      break;
    case CameraModelId::kOcam: {
      if (i < static_cast<size_t>(OcamModel::kHeaderSize)) return kOcamHeader[i];
      const size_t n_pol = static_cast<size_t>(camera.params[OcamModel::kNumPolIdx]);
      const size_t j = i - OcamModel::kHeaderSize;
      if (j < n_pol) return "poly[" + std::to_string(j) + "]";
      return "inverse_poly[" + std::to_string(j - n_pol) + "]";
    }
  }
  return "?";
}

}  // namespace

void Camera::Validate(const std::string& source) const {
  std::ostringstream s;
  if (width <= 0 || height <= 0 || width > 100000 || height > 100000) {
    s << source << ": image size " << width << "x" << height
      << " is not usable; give width and height in pixels (1..100000)";
    throw Error(s.str());
  }
  if (model_id == CameraModelId::kOcam && !OcamModel::HasValidLayout(params)) {
    s << source << ": ocam parameters are malformed (the poly / inverse_poly counts at the "
      << "front must match the array, 1.." << OcamModel::kMaxCoefficients << " each)";
    throw Error(s.str());
  }
  for (size_t i = 0; i < params.size(); ++i) {
    if (!std::isfinite(params[i])) {
      s << source << ": camera parameter " << i << " (" << ParamName(*this, i)
        << ") is not a finite number";
      throw Error(s.str());
    }
  }
  switch (model_id) {
    case CameraModelId::kPinhole:
      if (params.size() != PinholeModel::kNumParams || params[0] <= 0 || params[1] <= 0) {
        s << source << ": pinhole focal lengths fx, fy must be positive";
        throw Error(s.str());
      }
      break;
    case CameraModelId::kFisheye:
      if (params.size() != FisheyeModel::kNumParams || params[0] <= 0 || params[1] <= 0) {
        s << source << ": fisheye focal lengths fx, fy must be positive";
        throw Error(s.str());
      }
      break;
    case CameraModelId::kUnified:
      if (params.size() != UnifiedModel::kNumParams || params[0] <= 0 || params[1] <= 0) {
        s << source << ": unified focal lengths fx, fy must be positive";
        throw Error(s.str());
      }
      if (params[4] < 0) {
        s << source << ": unified xi = " << params[4] << " must be >= 0 (0 is a pinhole)";
        throw Error(s.str());
      }
      break;
    case CameraModelId::kOcam: {
      const double c = params[OcamModel::kCIdx], d = params[OcamModel::kDIdx],
                   e = params[OcamModel::kEIdx];
      if (!(c - d * e > 0)) {
        s << source << ": ocam affine parameters c = " << c << ", d = " << d << ", e = " << e
          << " give det [c d; e 1] = c - d e <= 0; OCamCalib's c is close to 1";
        throw Error(s.str());
      }
      if (!(params[OcamModel::kRValidIdx] > 0)) {
        const double a0 = params[OcamModel::kHeaderSize];
        s << source << ": ocam poly gives no valid field of view (";
        if (!(a0 < 0)) {
          s << "a0 = " << a0 << " must be negative: OCamCalib's visible rays have z < 0";
        } else {
          s << "the ray angle atan2(r, -poly(r)) does not increase from the centre";
        }
        s << "); check that 'poly' holds the cam2world coefficients a0, a1, a2, ... in that order";
        throw Error(s.str());
      }
      break;
    }
  }
}

double PixelsPerDegreeNearAxis(const Camera& camera) {
  const double step = kPi / 180.0;
  Eigen::Vector2d a, b;
  if (!camera.Project(Eigen::Vector3d(0, 0, 1), &a) ||
      !camera.Project(Eigen::Vector3d(std::sin(step), 0, std::cos(step)), &b))
    return 0.0;
  return (b - a).norm();
}

}  // namespace regcal
