// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/tools/fuse_command.h"

#include <chrono>
#include <filesystem>
#include <iomanip>
#include <ostream>

#include "regcal/core/error.h"
#include "regcal/fusion/colored_cloud_io.h"
#include "regcal/fusion/overlay.h"
#include "regcal/io/atomic_file.h"
#include "regcal/io/calibration_io.h"
#include "regcal/io/camera_io.h"
#include "regcal/io/cloud_io.h"
#include "regcal/io/image_io.h"
#include "regcal/io/mask_io.h"

namespace regcal {

FuseSummary RunFuse(const FuseCommand& command, std::ostream& log) {
  namespace fs = std::filesystem;
  // The image first: a camera file without a size (calib.txt) takes its size.
  const cv::Mat3b image = DecodeImage(command.image);
  const Camera camera = ReadCamera(command.camera, image.cols, image.rows, command.kitti);
  CheckImageSize(command.image, image, camera, command.camera);
  const Rigid3d cam_from_lidar = ReadCamFromLidar(command.calibration, command.kitti);
  const PointCloud cloud = ReadPointCloud(command.cloud);

  const auto start = std::chrono::steady_clock::now();
  FusedCloud fused;
  try {
    fused = FuseCloud(camera, cam_from_lidar, cloud.xyz, cloud.ring, image, command.options);
  } catch (const Error& e) {
    throw Error("fusing '" + command.cloud + "' into '" + command.image + "': " + e.what());
  }
  FuseSummary summary;
  summary.fuse_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  summary.points = static_cast<long long>(cloud.size());
  summary.in_image = fused.num_in_image;
  summary.visible = fused.num_visible;

  const fs::path out(command.output_dir);
  const std::string ply = (out / "colored.ply").string();
  WriteColoredPly(ply, cloud.xyz, fused);
  summary.written.push_back(ply);
  if (command.write_pcd) {
    const std::string pcd = (out / "colored.pcd").string();
    WriteColoredPcd(pcd, cloud.xyz, fused);
    summary.written.push_back(pcd);
  }
  const std::string overlay = (out / "overlay.png").string();
  WriteImage(overlay, DrawRangeOverlay(image, fused));
  summary.written.push_back(overlay);

  log << "regcal: " << summary.points << " points, " << summary.in_image
      << " project into the image, " << summary.visible << " seen by the camera (coloured); "
      << std::fixed << std::setprecision(1) << summary.fuse_ms << " ms\n";
  if (fused.scan.valid()) {
    log << "  splats: scan pattern " << std::setprecision(3) << RadToDeg(fused.scan.azimuth_step)
        << " deg along rings, " << RadToDeg(fused.scan.elevation_step) << " deg between rings\n";
  } else {
    log << "  splats: no ring structure found; median 4th-neighbour spacing "
        << std::setprecision(3) << fused.spacing_m << " m\n";
  }
  if (summary.visible == 0) {
    log << "  warning: no point is seen by the camera; check that the calibration belongs to "
           "this camera and cloud\n";
  }
  for (const std::string& path : summary.written) log << "  wrote " << path << "\n";
  return summary;
}

}  // namespace regcal
