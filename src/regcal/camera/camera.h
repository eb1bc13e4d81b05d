// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Central camera models (docs/design.md, "Camera models"). Each model is a small struct of static,
// scalar-templated functions over a flat parameter array, so that Ceres Jets
// pass through `ImgFromCam`:
//
//   ImgFromCam(params, p_in_cam[3], uv[2]) -> false when the point is outside
//       the model's valid field of view (never a wrong pixel);
//   CamFromImg(params, uv[2], ray[3])      -> false when the pixel has no ray.
//
// Camera frame: x right, y down, z forward; pixel (u, v) = (column, row) with
// pixel centres at integer coordinates (docs/design.md, "Conventions"). Each model's parameter
// array ends with a few derived values (the limits of its valid field of
// view), computed by the `Camera` factory functions, never given by users.
//
// `Camera` holds a model id, the image size and the parameters, and dispatches.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

namespace regcal {

enum class CameraModelId { kPinhole = 0, kFisheye = 1, kOcam = 2, kUnified = 3 };

namespace camera_internal {

// OpenCV's radial-tangential distortion of normalised coordinates (x, y):
//   r^2 = x^2 + y^2,
//   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2),
//   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y.
// `k` = k1 k2 p1 p2 k3 (OpenCV order).
template <typename T>
void RadTanDistort(const T* k, const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
  *xd = x * radial + T(2) * k[2] * x * y + k[3] * (r2 + T(2) * x * x);
  *yd = y * radial + k[2] * (r2 + T(2) * y * y) + T(2) * k[3] * x * y;
}

// Inverts RadTanDistort by Newton's method on (x, y); false when it does not
// converge. `k` = k1 k2 p1 p2 k3.
bool RadTanUndistort(const double* k, double xd, double yd, double* x, double* y);

// The value of a double or of a ceres::Jet (its scalar part, recursively),
// without depending on Ceres here.
inline double ScalarPart(double x) { return x; }
template <typename J>
double ScalarPart(const J& jet) {
  return ScalarPart(jet.a);
}

// Horner evaluation of c[0] + c[1] t + ... + c[n-1] t^(n-1).
template <typename T>
T Polynomial(const T* c, int n, const T& t) {
  T value = c[n - 1];
  for (int i = n - 2; i >= 0; --i) value = value * t + c[i];
  return value;
}

// Derivative of the polynomial above.
template <typename T>
T PolynomialDerivative(const T* c, int n, const T& t) {
  if (n < 2) return T(0);
  T value = T(static_cast<double>(n - 1)) * c[n - 1];
  for (int i = n - 2; i >= 1; --i) value = value * t + T(static_cast<double>(i)) * c[i];
  return value;
}

}  // namespace camera_internal

// Pinhole with OpenCV's radial-tangential distortion.
// params = fx fy cx cy k1 k2 p1 p2 k3.
//   x = X/Z, y = Y/Z, r^2 = x^2 + y^2,
//   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2),
//   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y,
//   u = fx x_d + cx, v = fy y_d + cy.
// params[9] is the largest undistorted radius r_max for which the radial
// distortion stays monotonic (derived, not user-given); points beyond it are
// outside the valid field of view.
struct PinholeModel {
  static constexpr int kNumParams = 10;
  static constexpr const char* kName = "pinhole";

  template <typename T>
  static void Distort(const T* params, const T& x, const T& y, T* xd, T* yd) {
    camera_internal::RadTanDistort(params + 4, x, y, xd, yd);
  }

  template <typename T>
  static bool ImgFromCam(const T* params, const T* p_in_cam, T* uv) {
    if (!(p_in_cam[2] > T(0))) return false;
    const T x = p_in_cam[0] / p_in_cam[2];
    const T y = p_in_cam[1] / p_in_cam[2];
    if (!(x * x + y * y <= T(params[9] * params[9]))) return false;
    T xd, yd;
    Distort(params, x, y, &xd, &yd);
    uv[0] = params[0] * xd + params[2];
    uv[1] = params[1] * yd + params[3];
    return true;
  }

  // Inverts the distortion by Newton's method on (x, y); ray = (x, y, 1).
  static bool CamFromImg(const double* params, const double* uv, double* ray);

  // Radius up to which r (1 + k1 r^2 + k2 r^4 + k3 r^6) increases; capped at
  // a field of view of 170 degrees (tan 85 deg).
  static double MaxValidRadius(double k1, double k2, double k3);
};

// OpenCV fisheye / Kannala-Brandt equidistant model.
// params = fx fy cx cy k1 k2 k3 k4 theta_max.
//   r = sqrt(X^2 + Y^2), theta = atan2(r, Z)  (the angle from the optical
//       axis, in [0, pi]; Z <= 0 is fine: fields of view beyond 180 deg),
//   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8),
//   u = fx theta_d X / r + cx, v = fy theta_d Y / r + cy.
// On the axis (r -> 0, Z > 0) theta_d / r -> 1 / Z, so u = fx X / Z + cx.
// theta_max (params[8], derived) is the first turning point of theta_d(theta),
// i.e. the first root of d theta_d / d theta =
// 1 + 3 k1 theta^2 + 5 k2 theta^4 + 7 k3 theta^6 + 9 k4 theta^8, capped at pi;
// rays with theta > theta_max (and the backward axis theta = pi) are outside
// the valid field of view.
struct FisheyeModel {
  static constexpr int kNumParams = 9;
  static constexpr const char* kName = "fisheye";

  template <typename T>
  static T DistortTheta(const T* params, const T& theta) {
    const T t2 = theta * theta;
    return theta * (T(1) + t2 * (params[4] + t2 * (params[5] + t2 * (params[6] + t2 * params[7]))));
  }

  template <typename T>
  static bool ImgFromCam(const T* params, const T* p_in_cam, T* uv) {
    using std::atan2;
    using std::sqrt;
    const T& x = p_in_cam[0];
    const T& y = p_in_cam[1];
    const T& z = p_in_cam[2];
    const T r2 = x * x + y * y;
    if (!(r2 > T(1e-24) * z * z)) {
      // On the optical axis: theta ~ r / Z, theta_d / r = 1/Z + O(theta^2).
      if (!(z > T(0))) return false;  // the origin, or the backward axis
      uv[0] = params[0] * x / z + params[2];
      uv[1] = params[1] * y / z + params[3];
      return true;
    }
    const T r = sqrt(r2);
    const T theta = atan2(r, z);
    if (!(theta <= params[8])) return false;
    const T scale = DistortTheta(params, theta) / r;
    uv[0] = params[0] * scale * x + params[2];
    uv[1] = params[1] * scale * y + params[3];
    return true;
  }

  // Newton (safeguarded by bisection) on theta_d(theta) = |m|, with
  // m = ((u - cx) / fx, (v - cy) / fy); ray = (sin theta m / |m|, cos theta),
  // a unit vector.
  static bool CamFromImg(const double* params, const double* uv, double* ray);

  // First turning point of theta_d(theta), capped at pi.
  static double MaxValidTheta(double k1, double k2, double k3, double k4);
};

// Scaramuzza's polynomial model, as OCamCalib writes it (calib_results.txt).
// params = n_pol n_inv xc yc c d e r_valid phi_max pol[n_pol] invpol[n_inv]
//   (indices below); xc is the centre's ROW, yc its COLUMN (0-based);
//   affine matrix A = [c d; e 1]; r_valid and phi_max are derived.
// OCamCalib's frame has x along rows, y along columns and (since a0 < 0) the
// visible rays at negative z; ours is (x, y, z)_ours = (y, x, -z)_ocam.
// cam2world of pixel (u, v) = (col, row):
//   xp = ((row - xc) - d (col - yc)) / (c - d e),
//   yp = (-e (row - xc) + c (col - yc)) / (c - d e),
//   r = sqrt(xp^2 + yp^2), zp = pol(r) = a0 + a1 r + a2 r^2 + ...,
//   ray_ocam = (xp, yp, zp), ray_ours = (yp, xp, -zp).
// world2cam (OCamCalib, invpol): theta = atan(z_ocam / sqrt(x^2 + y^2)),
//   rho = invpol(theta), (x', y') = rho (x, y)_ocam / |(x, y)_ocam|,
//   row = xc + c x' + d y', col = yc + e x' + y'.
// invpol is only a fitted approximation of pol's inverse (often to 0.01 px,
// sometimes far worse), so ImgFromCam takes world2cam's rho as the start and
// solves pol exactly: with phi the ray's angle from our optical axis, the
// image radius r solves r cos(phi) + pol(r) sin(phi) = 0, i.e. the pixel whose
// cam2world ray has angle phi; solved for s = r / sin(phi), which stays smooth
// on the axis (s -> -a0 there). Project and Unproject are then exact inverses.
// Valid field of view: radii 0 <= r <= r_valid, where r_valid is the largest
// radius of the image rectangle (its corners, in the affine-corrected plane)
// or, if smaller, the first radius where the ray angle
// phi(r) = atan2(r, -pol(r)) stops increasing (d phi/dr has the sign of
// r pol'(r) - pol(r)); phi_max = phi(r_valid). Rays with phi > phi_max are
// rejected. A pol with a0 >= 0 or r_valid < 1 px has no valid field of view
// (r_valid = 0; Validate refuses it).
struct OcamModel {
  static constexpr const char* kName = "ocam";
  static constexpr int kNumPolIdx = 0;
  static constexpr int kNumInvPolIdx = 1;
  static constexpr int kXcIdx = 2;  // row
  static constexpr int kYcIdx = 3;  // column
  static constexpr int kCIdx = 4;
  static constexpr int kDIdx = 5;
  static constexpr int kEIdx = 6;
  static constexpr int kRValidIdx = 7;
  static constexpr int kPhiMaxIdx = 8;
  static constexpr int kHeaderSize = 9;
  static constexpr int kMaxCoefficients = 32;  // per polynomial
  static constexpr int kMaxNumParams = kHeaderSize + 2 * kMaxCoefficients;

  static int NumPol(const double* params) { return static_cast<int>(params[kNumPolIdx]); }
  static int NumInvPol(const double* params) { return static_cast<int>(params[kNumInvPolIdx]); }
  // The counts at the front agree with the array's length (1..32 each).
  static bool HasValidLayout(const std::vector<double>& params);

  // OCamCalib's world2cam, exactly (invpol only), for a point in OUR frame;
  // (u, v) = (col, row). On the axis it returns the centre, as OCamCalib does.
  // No field-of-view check: this is the reference formula, not the model.
  template <typename T>
  static void World2Cam(const T* params, const T* p_in_cam, T* uv) {
    using std::atan;
    using std::sqrt;
    const int n_pol = static_cast<int>(camera_internal::ScalarPart(params[kNumPolIdx]));
    const int n_inv = static_cast<int>(camera_internal::ScalarPart(params[kNumInvPolIdx]));
    const T x_o = p_in_cam[1], y_o = p_in_cam[0], z_o = -p_in_cam[2];
    const T norm2 = x_o * x_o + y_o * y_o;
    if (!(norm2 > T(0))) {
      uv[0] = params[kYcIdx];
      uv[1] = params[kXcIdx];
      return;
    }
    const T norm = sqrt(norm2);
    const T theta = atan(z_o / norm);
    const T rho = camera_internal::Polynomial(params + kHeaderSize + n_pol, n_inv, theta);
    const T xp = x_o / norm * rho, yp = y_o / norm * rho;
    uv[1] = xp * params[kCIdx] + yp * params[kDIdx] + params[kXcIdx];
    uv[0] = xp * params[kEIdx] + yp + params[kYcIdx];
  }

  template <typename T>
  static bool ImgFromCam(const T* params, const T* p_in_cam, T* uv) {
    using std::cos;
    using std::sqrt;
    const int n_pol = static_cast<int>(camera_internal::ScalarPart(params[kNumPolIdx]));
    const int n_inv = static_cast<int>(camera_internal::ScalarPart(params[kNumInvPolIdx]));
    const T r_valid = params[kRValidIdx];
    if (!(r_valid > T(0)) || n_pol < 1 || n_pol > kMaxCoefficients || n_inv < 1 ||
        n_inv > kMaxCoefficients) {
      return false;
    }
    const T* pol = params + kHeaderSize;
    const T* invpol = pol + n_pol;
    // OCamCalib frame.
    const T x_o = p_in_cam[1], y_o = p_in_cam[0], z_o = -p_in_cam[2];
    const T rho2 = x_o * x_o + y_o * y_o;
    const T n2 = rho2 + z_o * z_o;
    if (!(n2 > T(0))) return false;
    const T n = sqrt(n2);
    const T cos_phi = -z_o / n;  // our z / |p|
    if (!(cos_phi >= cos(params[kPhiMaxIdx]))) return false;
    T s;  // image radius per unit sin(phi): r = s sin(phi), x' = s x_o / n
    if (!(rho2 > T(1e-18) * n2)) {
      // On the axis: pol(s sin phi) = a0 + O(a1 sin phi) (a1 = 0 in OCamCalib).
      s = -pol[0] / cos_phi;
    } else {
      const T sin_phi = sqrt(rho2) / n;
      double pol_d[kMaxCoefficients], invpol_d[kMaxCoefficients];
      for (int i = 0; i < n_pol; ++i) pol_d[i] = camera_internal::ScalarPart(pol[i]);
      for (int i = 0; i < n_inv; ++i) invpol_d[i] = camera_internal::ScalarPart(invpol[i]);
      double s0;
      if (!SolveRadiusScale(pol_d, n_pol, invpol_d, n_inv, camera_internal::ScalarPart(r_valid),
                            camera_internal::ScalarPart(cos_phi),
                            camera_internal::ScalarPart(sin_phi), &s0)) {
        return false;
      }
      // One Newton step from the root s0 (a constant): the value stays s0
      // and, for Jets, it carries the implicit-function derivative
      // ds = -(dg/dinputs) / (dg/ds).
      const T r = T(s0) * sin_phi;
      s = T(s0) - (T(s0) * cos_phi + camera_internal::Polynomial(pol, n_pol, r)) /
                      (cos_phi + sin_phi * camera_internal::PolynomialDerivative(pol, n_pol, r));
    }
    if (!(s >= T(0))) return false;
    const T xp = s * x_o / n, yp = s * y_o / n;
    uv[1] = params[kXcIdx] + params[kCIdx] * xp + params[kDIdx] * yp;  // row
    uv[0] = params[kYcIdx] + params[kEIdx] * xp + yp;                  // column
    return true;
  }

  // Solves g(s) = s cos(phi) + pol(s sin(phi)) = 0 for s on the bracket
  // [0, r_valid / sin(phi)] (g(0) = a0 < 0 < g(r_valid / sin(phi)) when
  // phi <= phi_max), starting from OCamCalib's world2cam radius
  // invpol(theta) / sin(phi): Newton, bisection when a step leaves the bracket.
  static bool SolveRadiusScale(const double* pol, int n_pol, const double* invpol, int n_inv,
                               double r_valid, double cos_phi, double sin_phi, double* s);

  // cam2world (pol) with the affine inverse above; the ray is in our frame,
  // not normalised. False beyond r_valid.
  static bool CamFromImg(const double* params, const double* uv, double* ray);

  // Derived limits: sets params[kRValidIdx] and params[kPhiMaxIdx] from pol,
  // the affine matrix, the centre and the image size.
  static void ComputeValidField(int width, int height, std::vector<double>* params);

  // The largest distance in pixels between OCamCalib's world2cam (invpol) and
  // the exact inverse of pol, sampled over the valid field of view.
  static double InversePolyMaxErrorPx(const double* params);
};

// Mei's unified model (sphere, then a pinhole shifted by xi along -z, then
// radial-tangential distortion).
// params = fx fy cx cy xi k1 k2 p1 p2 r_max.
//   X_s = X / |X|, m = (x_s, y_s) / (z_s + xi),
//   m_d = radtan(m; k1 k2 p1 p2, k3 = 0) (the pinhole equations above),
//   u = fx m_dx + cx, v = fy m_dy + cy.
// Valid where z_s + xi > 0 and 1 + xi z_s > 0 (for xi > 1 the projection
// folds back at z_s = -1/xi: d|m|/d phi has the sign of 1 + xi cos phi), and
// |m| <= r_max (params[9], derived): the first radius where
// r (1 + k1 r^2 + k2 r^4) stops increasing (1 + 3 k1 r^2 + 5 k2 r^4 = 0),
// capped at 1e6 and, for xi > 1, at 1 / sqrt(xi^2 - 1) (the fold).
// Lifting m back to the sphere (r^2 = |m|^2):
//   X_s = (xi + sqrt(1 + (1 - xi^2) r^2)) / (r^2 + 1) (m_x, m_y, 1) - (0, 0, xi).
struct UnifiedModel {
  static constexpr int kNumParams = 10;
  static constexpr const char* kName = "unified";

  template <typename T>
  static bool ImgFromCam(const T* params, const T* p_in_cam, T* uv) {
    using std::sqrt;
    const T& x = p_in_cam[0];
    const T& y = p_in_cam[1];
    const T& z = p_in_cam[2];
    const T n2 = x * x + y * y + z * z;
    if (!(n2 > T(0))) return false;
    const T n = sqrt(n2);
    const T& xi = params[4];
    const T denom = z + xi * n;  // |X| (z_s + xi)
    if (!(denom > T(0)) || !(n + xi * z > T(0))) return false;
    const T mx = x / denom, my = y / denom;
    if (!(mx * mx + my * my <= params[9] * params[9])) return false;
    const T k[5] = {params[5], params[6], params[7], params[8], T(0)};
    T xd, yd;
    camera_internal::RadTanDistort(k, mx, my, &xd, &yd);
    uv[0] = params[0] * xd + params[2];
    uv[1] = params[1] * yd + params[3];
    return true;
  }

  // Undistorts (Newton), then lifts to the unit sphere (formula above).
  static bool CamFromImg(const double* params, const double* uv, double* ray);

  static double MaxValidRadius(double xi, double k1, double k2);
};

class Camera {
 public:
  CameraModelId model_id = CameraModelId::kPinhole;
  int width = 0;
  int height = 0;
  std::vector<double> params;

  // distortion = k1 k2 p1 p2 [k3] (OpenCV order); empty means none.
  static Camera Pinhole(int width, int height, double fx, double fy, double cx, double cy,
                        const std::vector<double>& distortion = {});
  // distortion = k1 k2 k3 k4 (OpenCV fisheye order); empty means none.
  static Camera Fisheye(int width, int height, double fx, double fy, double cx, double cy,
                        const std::vector<double>& distortion = {});
  // pol and invpol as OCamCalib writes them (lowest order first, without the
  // leading count); xc_row, yc_col: the centre's row and column (0-based);
  // affine matrix [c d; e 1].
  static Camera Ocam(int width, int height, const std::vector<double>& pol,
                     const std::vector<double>& invpol, double xc_row, double yc_col, double c,
                     double d, double e);
  // distortion = k1 k2 p1 p2; empty means none.
  static Camera Unified(int width, int height, double fx, double fy, double cx, double cy,
                        double xi, const std::vector<double>& distortion = {});

  std::string ModelName() const;
  // True for models whose undistorted image is a perspective projection, so
  // that the perspective formulation (docs/design.md, "Perspective formulation") applies.
  bool IsPerspective() const { return model_id == CameraModelId::kPinhole; }
  bool HasDistortion() const;

  // Pinhole only: intrinsic matrix and OpenCV distortion vector k1 k2 p1 p2 k3.
  Eigen::Matrix3d K() const;
  std::vector<double> OpenCvDistortion() const;

  // Half-angle in degrees, from the optical axis (+z), of the model's valid
  // field of view (not clipped to the image rectangle, except for ocam whose
  // valid radius is bounded by the image corners): pinhole atan(r_max),
  // fisheye theta_max, ocam phi_max, unified the angle of |m| = r_max.
  double MaxFieldAngleDeg() const;

  template <typename T>
  bool ImgFromCam(const T* p_in_cam, T* uv) const;

  bool Project(const Eigen::Vector3d& p_in_cam, Eigen::Vector2d* pixel) const {
    return ImgFromCam(p_in_cam.data(), pixel->data());
  }
  // Ray through the pixel (not normalised).
  bool Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const;

  // Throws regcal::Error when the size or a parameter is unusable
  // (non-finite, fx <= 0, xi < 0, an ocam poly without a valid field of
  // view, ...). `source` names the file for the message.
  void Validate(const std::string& source) const;

 private:
  template <typename T, int kMaxParams, typename Model>
  bool CallImgFromCam(const T* p_in_cam, T* uv) const;
};

template <typename T, int kMaxParams, typename Model>
bool Camera::CallImgFromCam(const T* p_in_cam, T* uv) const {
  if (params.size() > static_cast<size_t>(kMaxParams)) return false;
  if constexpr (std::is_same<T, double>::value) {
    return Model::ImgFromCam(params.data(), p_in_cam, uv);
  } else {
    std::array<T, kMaxParams> p;
    for (size_t i = 0; i < params.size(); ++i) p[i] = T(params[i]);
    return Model::ImgFromCam(p.data(), p_in_cam, uv);
  }
}

// |pi(R_y(1 deg) e_z) - pi(e_z)|: the image shift (pixels) of a rotation by
// one degree about the camera's y axis, at the optical axis; 0 when either
// ray does not project.
double PixelsPerDegreeNearAxis(const Camera& camera);

template <typename T>
bool Camera::ImgFromCam(const T* p_in_cam, T* uv) const {
  switch (model_id) {
    case CameraModelId::kPinhole:
      if (params.size() != PinholeModel::kNumParams) return false;
      return CallImgFromCam<T, PinholeModel::kNumParams, PinholeModel>(p_in_cam, uv);
    case CameraModelId::kFisheye:
      if (params.size() != FisheyeModel::kNumParams) return false;
      return CallImgFromCam<T, FisheyeModel::kNumParams, FisheyeModel>(p_in_cam, uv);
    case CameraModelId::kOcam:
      if (!OcamModel::HasValidLayout(params)) return false;
      return CallImgFromCam<T, OcamModel::kMaxNumParams, OcamModel>(p_in_cam, uv);
    case CameraModelId::kUnified:
      if (params.size() != UnifiedModel::kNumParams) return false;
      return CallImgFromCam<T, UnifiedModel::kNumParams, UnifiedModel>(p_in_cam, uv);
  }
  return false;
}

}  // namespace regcal
