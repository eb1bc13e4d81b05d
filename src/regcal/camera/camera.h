// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Central camera models (SPEC §5.1). Each model is a small struct of static,
// scalar-templated functions over a flat parameter array, so that Ceres Jets
// pass through `ImgFromCam`:
//
//   ImgFromCam(params, p_in_cam[3], uv[2]) -> false when the point is outside
//       the model's valid field of view (never a wrong pixel);
//   CamFromImg(params, uv[2], ray[3])      -> false when the pixel has no ray.
//
// `Camera` holds a model id, the image size and the parameters, and dispatches.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace regcal {

enum class CameraModelId { kPinhole = 0, kFisheye = 1, kOcam = 2, kUnified = 3 };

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
    const T r2 = x * x + y * y;
    const T radial = T(1) + r2 * (params[4] + r2 * (params[5] + r2 * params[8]));
    *xd = x * radial + T(2) * params[6] * x * y + params[7] * (r2 + T(2) * x * x);
    *yd = y * radial + params[6] * (r2 + T(2) * y * y) + T(2) * params[7] * x * y;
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

class Camera {
 public:
  CameraModelId model_id = CameraModelId::kPinhole;
  int width = 0;
  int height = 0;
  std::vector<double> params;

  // distortion = k1 k2 p1 p2 [k3] (OpenCV order); empty means none.
  static Camera Pinhole(int width, int height, double fx, double fy, double cx,
                        double cy, const std::vector<double>& distortion = {});

  std::string ModelName() const;
  // True for models whose undistorted image is a perspective projection, so
  // that the perspective formulation (SPEC §4) applies.
  bool IsPerspective() const { return model_id == CameraModelId::kPinhole; }
  bool HasDistortion() const;

  // Pinhole only: intrinsic matrix and OpenCV distortion vector k1 k2 p1 p2 k3.
  Eigen::Matrix3d K() const;
  std::vector<double> OpenCvDistortion() const;

  template <typename T>
  bool ImgFromCam(const T* p_in_cam, T* uv) const;

  bool Project(const Eigen::Vector3d& p_in_cam, Eigen::Vector2d* pixel) const {
    return ImgFromCam(p_in_cam.data(), pixel->data());
  }
  // Ray through the pixel (not normalised).
  bool Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const;

  // Throws regcal::Error when the size or a parameter is unusable
  // (non-finite, fx <= 0, ...). `source` names the file for the message.
  void Validate(const std::string& source) const;
};

template <typename T>
bool Camera::ImgFromCam(const T* p_in_cam, T* uv) const {
  switch (model_id) {
    case CameraModelId::kPinhole: {
      T p[PinholeModel::kNumParams];
      for (int i = 0; i < PinholeModel::kNumParams; ++i) p[i] = T(params[i]);
      return PinholeModel::ImgFromCam(p, p_in_cam, uv);
    }
    default:
      return false;
  }
}

}  // namespace regcal
