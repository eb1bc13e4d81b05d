// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/kitti_calib.h"

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>
#include <vector>

#include "regcal/core/error.h"
#include "regcal/io/keyed_text.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;
using Matrix34d = Eigen::Matrix<double, 3, 4>;

constexpr std::uintmax_t kMaxKittiFileBytes = 1u << 20;  // KITTI's own are under 2 kB
constexpr const char* kCamToCamName = "calib_cam_to_cam.txt";
constexpr const char* kVeloToCamName = "calib_velo_to_cam.txt";

enum class KittiKind { kNone, kProjections, kRawCamToCam, kRawVeloToCam };

std::string CameraDigit(int camera) { return std::to_string(camera); }

KittiKind KindOfKeys(const std::set<std::string>& keys) {
  if (keys.count("K") > 0) return KittiKind::kNone;  // CalibAnything's K:, D:, T: file
  for (int i = 0; i < 4; ++i) {
    if (keys.count("P" + CameraDigit(i)) > 0) return KittiKind::kProjections;
  }
  for (int i = 0; i < 4; ++i) {
    if (keys.count("P_rect_0" + CameraDigit(i)) > 0 || keys.count("S_rect_0" + CameraDigit(i)) > 0)
      return KittiKind::kRawCamToCam;
  }
  if (keys.count("R_rect_00") > 0) return KittiKind::kRawCamToCam;
  if (keys.count("R") > 0 && keys.count("T") > 0) return KittiKind::kRawVeloToCam;
  return KittiKind::kNone;
}

struct KittiFile {
  std::string path;
  std::string what;  // "KITTI calibration file '<path>'", for messages
  KeyedLines lines;
  KittiKind kind = KittiKind::kNone;
};

KittiFile LoadKittiFile(const std::string& path) {
  KittiFile file;
  file.path = path;
  file.what = "KITTI calibration file '" + path + "'";
  const std::string text = ReadSmallTextFile(path, "KITTI calibration file", kMaxKittiFileBytes);
  file.lines = ParseKeyedLines(text, file.what, KeySeparator::kColonOrBlank);
  file.kind = KindOfKeys(KeysOfLines(text, KeySeparator::kColonOrBlank));
  if (file.kind == KittiKind::kNone) {
    throw Error(file.what + " holds none of KITTI's calibration lines (P0..P3 and Tr, " +
                "P_rect_0i and R_rect_00, or R and T); give KITTI's calib.txt, " + kCamToCamName +
                " or " + kVeloToCamName + " as KITTI ships it");
  }
  return file;
}

// The numbers of `key`, which must be `count` of them.
std::vector<double> Numbers(const KittiFile& file, const std::string& key, size_t count,
                            const std::string& meaning) {
  const auto it = file.lines.find(key);
  if (it == file.lines.end()) {
    throw Error(file.what + " has no '" + key + ":' line (" + meaning + "); give the file as " +
                "KITTI ships it");
  }
  const std::vector<double> values = KeyedNumbers(it->second, key, file.what);
  if (values.size() != count) {
    std::ostringstream s;
    s << file.what << ": '" << key << ":' holds " << values.size() << " numbers but must hold "
      << count << " (" << meaning << ")";
    throw Error(s.str());
  }
  return values;
}

Matrix34d Matrix34(const std::vector<double>& v) {
  Matrix34d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = v[4 * r + c];
  }
  return m;
}

// `label` names the lines in messages ("'Tr:'").
Rigid3d RigidFromMatrix34(const Matrix34d& m, const KittiFile& file, const std::string& label) {
  Eigen::Matrix4d m4 = Eigen::Matrix4d::Identity();
  m4.topRows<3>() = m;
  try {
    return Rigid3d::FromMatrix4(m4);
  } catch (const Error& e) {
    throw Error(file.what + ": " + label + ": " + e.what());
  }
}

// A 3x3 rotation (R_rect_00, R0_rect, R) as a pose without translation.
Rigid3d Rotation(const KittiFile& file, const std::string& key, const std::string& meaning) {
  const std::vector<double> r = Numbers(file, key, 9, meaning);
  Matrix34d m = Matrix34d::Zero();
  for (int row = 0; row < 3; ++row) {
    for (int c = 0; c < 3; ++c) m(row, c) = r[3 * row + c];
  }
  return RigidFromMatrix34(m, file, "'" + key + ":'");
}

std::string ProjectionKey(const KittiFile& file, int camera) {
  return (file.kind == KittiKind::kRawCamToCam ? "P_rect_0" : "P") + CameraDigit(camera);
}

void RequireCameraIndex(int camera) {
  if (camera < 0 || camera > 3) {
    throw Error("KITTI has no camera " + std::to_string(camera) + "; choose 0..3 (2 is the " +
                "left colour camera, 3 the right one, 0 and 1 the grey ones)");
  }
}

// P_i of camera `camera`, which the file must hold.
Matrix34d Projection(const KittiFile& file, int camera) {
  RequireCameraIndex(camera);
  const std::string key = ProjectionKey(file, camera);
  if (file.lines.count(key) == 0) {
    std::string held;
    for (int i = 0; i < 4; ++i) {
      if (file.lines.count(ProjectionKey(file, i)) > 0)
        held += (held.empty() ? "" : ", ") + CameraDigit(i);
    }
    throw Error(file.what + " has no '" + key + ":' line: it does not hold rectified camera " +
                CameraDigit(camera) +
                (held.empty() ? std::string("; give the file as KITTI ships it")
                              : "; it holds camera " + held + ": choose one (--kitti-camera N)"));
  }
  return Matrix34(Numbers(
      file, key, 12,
      "the 3x4 projection matrix of rectified camera " + CameraDigit(camera) + ", row-major"));
}

// The other half of a raw-data pair, from the folder of `file`.
KittiFile Sibling(const KittiFile& file, const char* name, KittiKind kind,
                  const std::string& purpose) {
  const std::string path = (fs::path(file.path).parent_path() / name).string();
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    throw Error(file.what + " is one half of KITTI's raw-data calibration: " + purpose +
                " needs '" + path + "' too; put KITTI's " + name + " in the same folder");
  }
  KittiFile sibling = LoadKittiFile(path);
  if (sibling.kind != kind) {
    throw Error(sibling.what + " is not KITTI's " + name + "; give the file as KITTI ships it");
  }
  return sibling;
}

// The one key of `keys` that `file` holds, or "" when it holds none; throws
// when it holds several.
std::string OneOfKeys(const KittiFile& file, const std::vector<std::string>& keys) {
  std::string found;
  for (const std::string& key : keys) {
    if (file.lines.count(key) == 0) continue;
    if (!found.empty()) {
      throw Error(file.what + " holds both '" + found + ":' and '" + key + ":'; keep one");
    }
    found = key;
  }
  return found;
}

// Tr_velo_to_cam0 of an odometry, object or tracking file.
Rigid3d VeloToCam0(const KittiFile& file) {
  const std::string key = OneOfKeys(file, {"Tr", "Tr_velo_to_cam", "Tr_velo_cam"});
  if (key.empty()) {
    throw Error(file.what + " has no 'Tr:' line (the velodyne -> camera 0 pose, 12 numbers, " +
                "row-major 3x4), nor the object benchmark's 'Tr_velo_to_cam:' or the tracking " +
                "benchmark's 'Tr_velo_cam'; give the file as KITTI ships it");
  }
  return RigidFromMatrix34(
      Matrix34(Numbers(file, key, 12, "the velodyne -> camera 0 pose, row-major 3x4")), file,
      "'" + key + ":'");
}

// [R | T] of calib_velo_to_cam.txt.
Rigid3d RawVeloToCam0(const KittiFile& velo_to_cam) {
  const std::vector<double> r =
      Numbers(velo_to_cam, "R", 9, "the velodyne -> camera 0 rotation, row-major");
  const std::vector<double> t =
      Numbers(velo_to_cam, "T", 3, "the velodyne -> camera 0 translation, m");
  Matrix34d m;
  for (int row = 0; row < 3; ++row) {
    for (int c = 0; c < 3; ++c) m(row, c) = r[3 * row + c];
    m(row, 3) = t[row];
  }
  return RigidFromMatrix34(m, velo_to_cam, "'R:' and 'T:'");
}

// Throws unless `file` describes the unrectified image of `camera`: only
// calib_cam_to_cam.txt does (K_0i, D_0i).
void RequireUnrectified(const KittiFile& file, int camera) {
  RequireCameraIndex(camera);
  const std::string key = "K_0" + CameraDigit(camera);
  if (file.kind == KittiKind::kRawCamToCam && file.lines.count(key) > 0) return;
  if (file.kind == KittiKind::kRawCamToCam) {
    throw Error(file.what + " has no '" + key + ":' line: it does not describe the " +
                "unrectified image of camera " + CameraDigit(camera) +
                "; give KITTI's calib_cam_to_cam.txt as it ships, or drop --kitti-unrectified " +
                "for rectified images");
  }
  throw Error(file.what + " holds only rectified projections (P0..P3): the unrectified image " +
              "of camera " + CameraDigit(camera) + " needs the raw data's " + kCamToCamName +
              " (K_0i, D_0i, R_0i, T_0i); give that file, or drop --kitti-unrectified for " +
              "rectified images");
}

// The image size of `key` (S_rect_0i, S_0i), when the file holds it.
void ReadImageSize(const KittiFile& file, const std::string& key, const std::string& which,
                   KittiCamera& camera) {
  if (file.lines.count(key) == 0) return;
  const std::vector<double> size =
      Numbers(file, key, 2, "the width and height of the " + which + " image, pixels");
  for (const double v : size) {
    if (!(v >= 1.0) || v != std::floor(v) || v > 1e6) {
      throw Error(file.what + ": '" + key + ":' must hold two positive whole numbers " +
                  "of pixels (width, height)");
    }
  }
  camera.width = static_cast<int>(size[0]);
  camera.height = static_cast<int>(size[1]);
}

// cam_i_from_cam0 = [R_0i | T_0i] of calib_cam_to_cam.txt (unrectified cameras).
Rigid3d CamFromCam0(const KittiFile& cam_to_cam, int camera) {
  const std::string digit = CameraDigit(camera);
  const std::vector<double> r = Numbers(cam_to_cam, "R_0" + digit, 9,
                                        "the rotation camera 0 -> camera " + digit + ", row-major");
  const std::vector<double> t =
      Numbers(cam_to_cam, "T_0" + digit, 3, "the translation camera 0 -> camera " + digit + ", m");
  Matrix34d m;
  for (int row = 0; row < 3; ++row) {
    for (int c = 0; c < 3; ++c) m(row, c) = r[3 * row + c];
    m(row, 3) = t[row];
  }
  return RigidFromMatrix34(m, cam_to_cam, "'R_0" + digit + ":' and 'T_0" + digit + ":'");
}

}  // namespace

RectifiedProjection SplitProjection(const Matrix34d& projection, const std::string& what) {
  const Eigen::Matrix3d k = projection.leftCols<3>();
  if (!projection.allFinite() || !(k(0, 0) > 0.0) || !(k(1, 1) > 0.0) || k(1, 0) != 0.0 ||
      k(2, 0) != 0.0 || k(2, 1) != 0.0 || std::abs(k(2, 2) - 1.0) > 1e-9) {
    throw Error(what + " is not a rectified projection K [I | b]: its left 3x3 must be " +
                "[fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  }
  if (std::abs(k(0, 1)) > 1e-9 * k(0, 0)) {
    throw Error(what + " has a skew term (P[0][1] = " + std::to_string(k(0, 1)) +
                "), which the pinhole model does not support");
  }
  RectifiedProjection split;
  split.fx = k(0, 0);
  split.fy = k(1, 1);
  split.cx = k(0, 2);
  split.cy = k(1, 2);
  split.baseline = k.triangularView<Eigen::Upper>().solve(projection.col(3));
  return split;
}

bool IsKittiCalibrationText(const std::string& text) {
  return KindOfKeys(KeysOfLines(text, KeySeparator::kColonOrBlank)) != KittiKind::kNone;
}

KittiCamera ReadKittiCamera(const std::string& path, const KittiOptions& options) {
  KittiFile file = LoadKittiFile(path);
  if (file.kind == KittiKind::kRawVeloToCam) {
    file = Sibling(file, kCamToCamName, KittiKind::kRawCamToCam, "the camera");
  }
  KittiCamera camera;
  if (!options.rectified) {
    RequireUnrectified(file, options.camera);
    const std::string digit = CameraDigit(options.camera);
    const std::string k_key = "K_0" + digit;
    const std::vector<double> k =
        Numbers(file, k_key, 9, "the 3x3 intrinsics of camera " + digit + " before rectification");
    Matrix34d k_as_projection = Matrix34d::Zero();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) k_as_projection(r, c) = k[3 * r + c];
    }
    camera.projection = SplitProjection(k_as_projection, file.what + ": '" + k_key + ":'");
    camera.distortion =
        Numbers(file, "D_0" + digit, 5,
                "the distortion k1 k2 p1 p2 k3 of camera " + digit + " before rectification");
    ReadImageSize(file, "S_0" + digit, "unrectified", camera);
    return camera;
  }
  camera.projection =
      SplitProjection(Projection(file, options.camera),
                      file.what + ": '" + ProjectionKey(file, options.camera) + ":'");
  if (file.kind == KittiKind::kRawCamToCam) {
    ReadImageSize(file, "S_rect_0" + CameraDigit(options.camera), "rectified", camera);
  }
  // CalibAnything's KITTI file carries a D: line; its P is of a rectified
  // image, which CalibAnything does not undistort either.
  if (file.lines.count("D") > 0) {
    for (const double d : KeyedNumbers(file.lines.at("D"), "D", file.what)) {
      if (d != 0.0) {
        Warn(file.what + ": ignoring the distortion of 'D:' (a 'P" + CameraDigit(options.camera) +
             ":' projection is of a rectified image)");
        break;
      }
    }
  }
  return camera;
}

Rigid3d ReadKittiCamFromLidar(const std::string& path, const KittiOptions& options) {
  const KittiFile file = LoadKittiFile(path);
  if (file.kind == KittiKind::kProjections) {
    if (!options.rectified) RequireUnrectified(file, options.camera);
    const Matrix34d projection = Projection(file, options.camera);
    const std::string projection_what =
        file.what + ": '" + ProjectionKey(file, options.camera) + ":'";
    Rigid3d rect0_from_cam0;  // R0_rect (identity when the file holds none)
    const std::string rect_key = OneOfKeys(file, {"R0_rect", "R_rect"});
    if (!rect_key.empty()) {
      rect0_from_cam0 = Rotation(file, rect_key, "the rectifying rotation of camera 0, row-major");
    }
    const Rigid3d cam_rect_from_rect0(Eigen::Matrix3d::Identity(),
                                      SplitProjection(projection, projection_what).baseline);
    return cam_rect_from_rect0 * rect0_from_cam0 * VeloToCam0(file);
  }
  const bool named_cam_to_cam = file.kind == KittiKind::kRawCamToCam;
  const KittiFile cam_to_cam =
      named_cam_to_cam ? file : Sibling(file, kCamToCamName, KittiKind::kRawCamToCam, "the pose");
  const KittiFile velo_to_cam =
      named_cam_to_cam ? Sibling(file, kVeloToCamName, KittiKind::kRawVeloToCam, "the pose") : file;
  const Rigid3d cam0_from_velo = RawVeloToCam0(velo_to_cam);
  if (!options.rectified) {
    RequireUnrectified(cam_to_cam, options.camera);
    return CamFromCam0(cam_to_cam, options.camera) * cam0_from_velo;
  }
  const Matrix34d projection = Projection(cam_to_cam, options.camera);
  const std::string projection_what =
      cam_to_cam.what + ": '" + ProjectionKey(cam_to_cam, options.camera) + ":'";
  const Rigid3d rect0_from_cam0 =
      Rotation(cam_to_cam, "R_rect_00", "the rectifying rotation of camera 0, row-major");
  const Rigid3d cam_rect_from_rect0(Eigen::Matrix3d::Identity(),
                                    SplitProjection(projection, projection_what).baseline);
  return cam_rect_from_rect0 * rect0_from_cam0 * cam0_from_velo;
}

}  // namespace regcal
