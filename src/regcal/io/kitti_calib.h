// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// KITTI's calibration files, read as KITTI ships them (the devkit readmes of
// the odometry, raw-data and object benchmarks) and recognised by content:
//  - odometry sequences/NN/calib.txt: P0: .. P3: (3x4 projections of the
//    rectified cameras, row-major) and Tr: (velodyne -> camera 0, 3x4);
//  - object calib/NNNNNN.txt: P0..P3, R0_rect (3x3), Tr_velo_to_cam,
//    Tr_imu_to_velo;
//  - CalibAnything's KITTI calib.txt (PJLab-ADG/SensorsCalibration,
//    lidar2camera/auto_calib_v2.0/data/kitti): P2:, D: 0, Tr:;
//  - tracking calib/NNNN.txt: P0: .. P3:, and "R_rect" and "Tr_velo_cam"
//    written without a ':' (the object file's R0_rect and Tr_velo_to_cam);
//  - raw-data calib_cam_to_cam.txt (S_rect_0i, R_rect_00, P_rect_0i, ...)
//    together with calib_velo_to_cam.txt (R:, T:) in the same folder; either
//    of the two may be named.
// For rectified camera i, P_i = K_i [I | b_i] and (devkit: y = P_i R_rect_00
// Tr_velo_to_cam x)
//   cam_i_rect_from_velo = [I | b_i] * R_rect_00 * Tr_velo_to_cam0,
//   b_i = K_i^-1 P_i[:, 3],
// with R_rect_00 = I when the file holds none (odometry's Tr already maps into
// rectified camera 0). The camera is a pinhole without distortion (rectified
// images).
// The raw-data files also describe the unrectified (distorted) images, which
// KITTI ships as its raw "extract" recordings: camera i is a pinhole with
// intrinsics K_0i, distortion D_0i (k1 k2 p1 p2 k3, OpenCV's order) and size
// S_0i, and (x_i = R_0i x_0 + T_0i, camera 0 unrectified)
//   cam_i_from_velo = [R_0i | T_0i] * Tr_velo_to_cam0.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "regcal/core/rigid3.h"

namespace regcal {

struct KittiOptions {
  int camera = 2;  // camera 0..3; 2 is the left colour camera
  // false: the camera's unrectified image (raw-data calib_cam_to_cam.txt
  // only); true: its rectified image.
  bool rectified = true;
};

// P = K [I | b]: the pinhole intrinsics of K and the baseline b, the
// translation of cam_rect_from_cam0_rect (p_in_cam = p_in_cam0 + b).
struct RectifiedProjection {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  Eigen::Vector3d baseline = Eigen::Vector3d::Zero();
};

// Throws regcal::Error naming `what` when the left 3x3 of `projection` is
// not [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0.
RectifiedProjection SplitProjection(const Eigen::Matrix<double, 3, 4>& projection,
                                    const std::string& what);

struct KittiCamera {
  // The rectified projection; for an unrectified camera, K_0i with a zero
  // baseline.
  RectifiedProjection projection;
  std::vector<double> distortion;  // k1 k2 p1 p2 k3 of an unrectified camera; empty otherwise
  // S_rect_0i (S_0i unrectified) of calib_cam_to_cam.txt; 0 when the file holds none
  int width = 0, height = 0;
};

// True when `text` is one of the KITTI files above (a P0..P3, P_rect_0i,
// R_rect_00 or S_rect_0i line, or the R: and T: lines of
// calib_velo_to_cam.txt); a CalibAnything K: file is not.
bool IsKittiCalibrationText(const std::string& text);

// Camera `options.camera` of a KITTI file. Throws regcal::Error naming the
// file and the key on a missing or malformed line, a camera the file does not
// hold, a missing calib_cam_to_cam.txt, or an unrectified camera asked of a
// file that holds only rectified projections.
KittiCamera ReadKittiCamera(const std::string& path, const KittiOptions& options);

// cam_i_rect_from_velo (cam_i_from_velo unrectified) of camera
// `options.camera` (the equations above).
// Throws regcal::Error naming the file and the key when Tr (or R/T) is
// missing, malformed or not rigid, when R_rect_00 is not a rotation, or when
// the sibling file of a raw-data pair is missing.
Rigid3d ReadKittiCamFromLidar(const std::string& path, const KittiOptions& options);

}  // namespace regcal
