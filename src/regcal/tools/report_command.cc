// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/tools/report_command.h"

#include <filesystem>

#include "regcal/core/error.h"
#include "regcal/fusion/fuse_cloud.h"
#include "regcal/fusion/overlay.h"
#include "regcal/fusion/report_html.h"
#include "regcal/io/atomic_file.h"
#include "regcal/io/cloud_io.h"
#include "regcal/io/mask_io.h"
#include "regcal/tools/fuse_command.h"

namespace regcal {

std::vector<std::string> WriteCalibrationOutputs(const Camera& camera,
                                                 const std::vector<Frame>& frames,
                                                 const CalibrationReport& report,
                                                 const std::string& out_dir, StageTimer* timer) {
  namespace fs = std::filesystem;
  auto lap = [timer](const char* stage) {
    if (timer) timer->Lap(stage);
  };
  std::vector<std::string> written;
  std::vector<ReportFigure> figures;
  std::vector<int> region_frames;
  const bool several = frames.size() > 1;
  // Every image first, so that a bad one stops before anything is written.
  std::vector<cv::Mat3b> images(frames.size());
  for (size_t f = 0; f < frames.size(); ++f) {
    if (!frames[f].image_path.empty()) {
      images[f] = ReadCameraImage(frames[f].image_path, camera, "");
    }
  }
  lap("report: read images");
  CloudFuser fuser;
  for (size_t f = 0; f < frames.size(); ++f) {
    const Frame& frame = frames[f];
    const std::string suffix = f == 0 ? "" : "_frame" + std::to_string(f + 1);
    const std::string which = several ? " (frame " + std::to_string(f + 1) + ")" : "";
    for (size_t k = 0; k < frame.regions.size(); ++k) {
      region_frames.push_back(static_cast<int>(f) + 1);
    }
    const cv::Mat3b& image = images[f];

    const std::string regions_name = "regions" + suffix + ".png";
    const cv::Mat3b regions =
        DrawRegionOverlay(image, camera, report.cam_from_lidar, frame.regions);
    lap("overlays: draw");
    WriteImage((fs::path(out_dir) / regions_name).string(), regions);
    lap("overlays: encode and write");
    written.push_back((fs::path(out_dir) / regions_name).string());
    figures.push_back({regions_name + which,
                       "per region, the image mask's outline (green) and the lidar mesh "
                       "projected with the calibrated pose (magenta), with the region's delta",
                       regions});

    if (!image.empty()) {
      std::vector<Eigen::Vector3d> points;
      std::vector<int> rings;
      if (!frame.cloud_path.empty()) {
        PointCloud cloud = ReadPointCloud(frame.cloud_path);
        points = std::move(cloud.xyz);
        rings = std::move(cloud.ring);
      } else {
        for (const RegionPair& pair : frame.regions) {
          points.insert(points.end(), pair.lidar.points.begin(), pair.lidar.points.end());
        }
      }
      lap("report: read cloud");
      const FusedCloud& fused =
          fuser.Fuse(camera, report.cam_from_lidar, points, rings, image, FuseOptions());
      lap("overlays: fuse");
      const std::string overlay_name = "overlay" + suffix + ".png";
      const cv::Mat3b overlay = DrawRangeOverlay(image, fused);
      lap("overlays: draw");
      WriteImage((fs::path(out_dir) / overlay_name).string(), overlay);
      lap("overlays: encode and write");
      written.push_back((fs::path(out_dir) / overlay_name).string());
      figures.push_back({overlay_name + which,
                         "the lidar points the camera sees, drawn on the image with the "
                         "calibrated pose and coloured by their distance from the camera",
                         overlay});
    }
    figures.push_back(
        {"regions at the initial pose" + which,
         "the same outlines with the pose the solve started from",
         DrawRegionOverlay(image, camera, report.initial_cam_from_lidar, frame.regions)});
    lap("overlays: draw");
  }
  const std::string html = (fs::path(out_dir) / "report.html").string();
  WriteTextFileAtomically(
      html,
      CalibrationReportHtml(report, camera, figures, several ? region_frames : std::vector<int>()));
  lap("report: assemble (figures encoded) and write");
  written.push_back(html);
  return written;
}

}  // namespace regcal
