// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// `regcal fuse` (docs/design.md, "Commands") as a library function: colours a lidar cloud from
// a camera image with a calibration, occlusion-aware (fusion/fuse_cloud.h).
#pragma once

#include <iosfwd>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "regcal/camera/camera.h"
#include "regcal/fusion/fuse_cloud.h"
#include "regcal/io/image_io.h"
#include "regcal/io/kitti_calib.h"

namespace regcal {

struct FuseCommand {
  std::string camera;       // camera file (any format of camera_io.h)
  std::string cloud;        // PCD, PLY or KITTI .bin
  std::string image;        // the camera's image
  std::string calibration;  // any file with cam_from_lidar (calibration.json, ...)
  std::string output_dir;
  bool write_pcd = false;  // also colored.pcd
  FuseOptions options;
  KittiOptions kitti;  // the camera of a KITTI calibration file
};

struct FuseSummary {
  long long points = 0;
  long long in_image = 0;
  long long visible = 0;
  double fuse_ms = 0.0;  // FuseCloud alone
  std::vector<std::string> written;
};

// Reads the four inputs, fuses, writes OUT/colored.ply, OUT/overlay.png and
// (write_pcd) OUT/colored.pcd, each atomically; prints a summary. Throws
// regcal::Error naming the file on unusable input: a missing or undecodable
// image, an image whose size differs from the camera's, a calibration that
// is not a rigid transform, an unreadable cloud or camera.
FuseSummary RunFuse(const FuseCommand& command, std::ostream& log);

}  // namespace regcal
