// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/tools/recording_command.h"

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <ostream>

#include "regcal/core/error.h"
#include "regcal/io/atomic_file.h"
#include "regcal/io/calibration_io.h"
#include "regcal/io/camera_io.h"
#include "regcal/io/cloud_io.h"
#include "regcal/io/mask_io.h"
#include "regcal/tools/fuse_command.h"
#include "regcal/tools/report_command.h"

namespace regcal {

void ReadMaskFolder(const std::string& folder, int width, int height,
                    std::vector<std::string>* names, std::vector<cv::Mat1b>* masks,
                    std::vector<std::string>* skipped) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw Error("masks folder '" + folder + "' does not exist or is not a folder; give the " +
                "folder of PNG masks (nonzero = inside) made from the image");
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".png") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    throw Error("masks folder '" + folder + "' holds no PNG file; give one PNG mask per " +
                "segment (e.g. Segment Anything's output), nonzero = inside");
  }
  // Decoded in parallel (PNG decoding is most of a folder's reading time);
  // the first failure in file order is reported.
  std::vector<cv::Mat1b> decoded(files.size());
  std::vector<std::string> failed(files.size());
  cv::parallel_for_(cv::Range(0, static_cast<int>(files.size())), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      try {
        decoded[i] = ReadMask(files[i].string(), 0, 0, 0, /*allow_empty=*/true);
      } catch (const std::exception& e) {
        failed[i] = e.what();
        if (failed[i].empty()) failed[i] = "mask '" + files[i].string() + "' cannot be read";
      }
    }
  });
  for (size_t i = 0; i < files.size(); ++i) {
    if (!failed[i].empty()) throw Error(failed[i]);
    const fs::path& file = files[i];
    const cv::Mat1b& mask = decoded[i];
    if (mask.cols != width || mask.rows != height) {
      throw Error("mask '" + file.string() + "' is " + std::to_string(mask.cols) + "x" +
                  std::to_string(mask.rows) + " pixels but the image is " + std::to_string(width) +
                  "x" + std::to_string(height) +
                  "; give masks made from this image at its full resolution");
    }
    if (cv::countNonZero(mask) == 0) {
      if (skipped) skipped->push_back(file.filename().string() + ": empty mask");
      continue;
    }
    names->push_back(file.stem().string());
    masks->push_back(mask);
  }
}

// Every segment of frame `f` projected with the answer (one colour each,
// named), over the image darkened, with the outlines of the paired masks.
cv::Mat3b DrawSegments(const Camera& camera, const cv::Mat3b& image,
                       const RecordingCalibration& result, size_t f) {
  cv::Mat3b canvas = image * 0.5;
  cv::RNG rng(12345);
  std::vector<std::pair<cv::Point, std::string>> labels;
  for (const LidarRegion& segment : result.segments[f]) {
    const cv::Mat1b footprint =
        ProjectedFootprint(camera, result.report.cam_from_lidar, segment, 1);
    if (cv::countNonZero(footprint) == 0) continue;
    const cv::Vec3b colour(rng.uniform(64, 256), rng.uniform(64, 256), rng.uniform(64, 256));
    cv::Mat3b tinted(canvas.size(), colour);
    cv::Mat3b blended;
    cv::addWeighted(canvas, 0.4, tinted, 0.6, 0.0, blended);
    blended.copyTo(canvas, footprint);
    const cv::Moments m = cv::moments(footprint, true);
    labels.emplace_back(cv::Point(static_cast<int>(m.m10 / m.m00), static_cast<int>(m.m01 / m.m00)),
                        segment.name);
  }
  for (const RegionPair& pair : result.frames[f].regions) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(pair.mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(canvas, contours, -1, cv::Scalar(0, 255, 0), 2);
  }
  for (const auto& [at, name] : labels)
    cv::putText(canvas, name, at, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 2);
  return canvas;
}

void UseCalibAnythingFolder(const CalibAnythingFolder& folder, RecordingCommand* command) {
  command->camera = folder.calib_path;
  command->camera_model = folder.camera;
  if (command->initial.empty()) command->initial_cam_from_lidar = folder.initial_cam_from_lidar;
  for (const CalibAnythingFrame& frame : folder.frames) {
    command->clouds.push_back(frame.cloud_path);
    command->images.push_back(frame.image_path);
    command->masks.push_back(frame.mask_folder);
  }
}

RecordingCalibration RunCalibrateRecording(const RecordingCommand& command, std::ostream& log) {
  namespace fs = std::filesystem;
  const size_t num_frames = command.clouds.size();
  if (num_frames == 0 || command.images.size() != num_frames ||
      command.masks.size() != num_frames) {
    throw Error("give --cloud, --image and --masks once per frame (got " +
                std::to_string(command.clouds.size()) + " clouds, " +
                std::to_string(command.images.size()) + " images, " +
                std::to_string(command.masks.size()) + " mask folders)");
  }
  if (command.initial.empty() && !command.initial_cam_from_lidar) {
    throw Error(
        "the real-recording mode needs a start: give --initial (a calibration file, "
        "a hand-written {\"cam_from_lidar\": ...}, or the CalibAnything calib.txt)");
  }
  // The first image gives a calib.txt camera its size.
  const cv::Mat3b first_image = DecodeImage(command.images[0]);
  const Camera camera = command.camera_model ? *command.camera_model
                                             : ReadCamera(command.camera, first_image.cols,
                                                          first_image.rows, command.kitti);
  const Rigid3d initial = command.initial.empty()
                              ? *command.initial_cam_from_lidar
                              : ReadCamFromLidar(command.initial, command.kitti);

  std::vector<RecordingFrame> frames(num_frames);
  std::vector<std::pair<int, std::string>> skipped;  // frame, file
  for (size_t f = 0; f < num_frames; ++f) {
    RecordingFrame& frame = frames[f];
    frame.cloud_path = command.clouds[f];
    frame.image_path = command.images[f];
    ReadCameraImage(frame.image_path, camera, command.camera);  // size check
    frame.cloud = ReadPointCloud(frame.cloud_path);
    std::vector<std::string> skipped_here;
    ReadMaskFolder(command.masks[f], camera.width, camera.height, &frame.mask_names, &frame.masks,
                   &skipped_here);
    for (std::string& s : skipped_here) skipped.emplace_back(static_cast<int>(f), std::move(s));
  }

  RecordingCalibration result = CalibrateRecording(camera, frames, initial, command.options);
  CalibrationReport& report = result.report;
  auto not_used = [&](RejectionKind kind) {
    return std::count_if(report.rejected.begin(), report.rejected.end(),
                         [&](const RejectionRecord& r) { return r.kind == kind; });
  };
  const long masks_not_used = not_used(RejectionKind::kMask);
  const long segments_not_used = not_used(RejectionKind::kSegment);
  for (const auto& [frame, s] : skipped)
    report.rejected.push_back({frame, RejectionKind::kMask, s, "empty"});
  report.delta_initial_percent = result.delta_initial_percent;
  report.delta_final_percent = result.delta_final_percent;

  const std::string out = (fs::path(command.output_dir) / "calibration.json").string();
  WriteCalibrationJson(out, report);

  log << std::fixed << std::setprecision(2);
  log << "regcal: " << num_frames << " frame(s), ";
  for (size_t f = 0; f < result.segments_per_frame.size(); ++f)
    log << (f ? "+" : "") << result.segments_per_frame[f];
  log << " planar segments, " << report.pairs.size() << " pairs, " << result.rounds << " rounds, "
      << std::setprecision(0) << report.solver.time_ms << " ms\n";
  log << std::setprecision(2)
      << "  region overlap (delta, paired regions): " << result.delta_initial_percent
      << "% at the start -> " << result.delta_final_percent << "%\n";
  for (const PairRecord& p : report.pairs) {
    log << "  pair: mask " << p.mask << " ~ " << p.segment << " (IoU " << p.iou << ", "
        << p.mask_pixels_used << " px, " << p.lidar_points_used << " points)";
    if (num_frames > 1) log << " frame " << p.frame + 1;
    log << "\n";
  }
  log << "  " << masks_not_used << " masks and " << segments_not_used
      << " segments not used (reasons in calibration.json)\n";
  log << "  std dev: rotation " << std::setprecision(3) << report.std_rotation_deg.transpose()
      << " deg, translation " << std::setprecision(3) << report.std_translation_m.transpose()
      << " m\n";
  for (const auto& w : report.warnings) log << "  warning: " << w << "\n";
  log << "  wrote " << out << "\n";
  for (size_t f = 0; f < num_frames; ++f) {
    const std::string name =
        f == 0 ? "segments.png" : "segments_frame" + std::to_string(f + 1) + ".png";
    const std::string path = (fs::path(command.output_dir) / name).string();
    WriteImage(path, DrawSegments(camera, f == 0 ? first_image : DecodeImage(frames[f].image_path),
                                  result, f));
    log << "  wrote " << path << "\n";
  }
  for (const std::string& path :
       WriteCalibrationOutputs(camera, result.frames, report, command.output_dir)) {
    log << "  wrote " << path << "\n";
  }
  return result;
}

}  // namespace regcal
