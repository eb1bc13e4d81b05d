// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// The stages of `regcal calibrate` and `regcal fuse` on the bundled frame
// (data/calibanything-ours1, docs/benchmarks.md, "Whole process"), one
// benchmark each, so that a change that slows one stage shows in its number:
// decoding the image, the sweep and the 68 masks, the library's calibration,
// the overlays and report, PNG encoding, and the fusion.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "regcal/fusion/fuse_cloud.h"
#include "regcal/fusion/overlay.h"
#include "regcal/io/calibration_io.h"
#include "regcal/io/camera_io.h"
#include "regcal/io/cloud_io.h"
#include "regcal/io/image_io.h"
#include "regcal/io/mask_io.h"
#include "regcal/pipeline/recording_calibration.h"
#include "regcal/tools/report_command.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;

const std::string kFrame = std::string(REGCAL_DATA_DIR) + "/calibanything-ours1";
const std::string kStart =
    std::string(REGCAL_DATA_DIR) + "/calibanything-ours1-start/initial_3deg_per_axis.json";

struct Inputs {
  cv::Mat3b image;
  Camera camera;
  Rigid3d start, reference;
  std::vector<RecordingFrame> frames;
};

const Inputs& BundledFrame() {
  static const Inputs in = [] {
    Inputs d;
    d.image = DecodeImage(kFrame + "/calib.jpg");
    d.camera = ReadCamera(kFrame + "/calib.txt", d.image.cols, d.image.rows);
    d.start = ReadCamFromLidar(kStart);
    d.reference = ReadCamFromLidar(kFrame + "/calib.txt");
    d.frames.resize(1);
    RecordingFrame& f = d.frames[0];
    f.cloud_path = kFrame + "/calib.pcd";
    f.image_path = kFrame + "/calib.jpg";
    f.cloud = ReadPointCloud(f.cloud_path);
    ReadMaskFolder(kFrame + "/masks", d.camera.width, d.camera.height, &f.mask_names, &f.masks,
                   nullptr);
    return d;
  }();
  return in;
}

const RecordingCalibration& Calibrated() {
  static const RecordingCalibration result = CalibrateRecording(
      BundledFrame().camera, BundledFrame().frames, BundledFrame().start, RecordingOptions());
  return result;
}

void BM_DecodeImage(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(DecodeImage(kFrame + "/calib.jpg"));
}
BENCHMARK(BM_DecodeImage)->Unit(benchmark::kMillisecond);

void BM_ReadPointCloud(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(ReadPointCloud(kFrame + "/calib.pcd"));
}
BENCHMARK(BM_ReadPointCloud)->Unit(benchmark::kMillisecond);

// 68 full-size PNG masks decoded (in parallel) and cropped to their boxes.
void BM_ReadMaskFolder(benchmark::State& state) {
  for (auto _ : state) {
    std::vector<std::string> names;
    std::vector<CompactMask> masks;
    ReadMaskFolder(kFrame + "/masks", 1920, 1200, &names, &masks, nullptr);
    benchmark::DoNotOptimize(masks.data());
  }
}
BENCHMARK(BM_ReadMaskFolder)->Unit(benchmark::kMillisecond)->UseRealTime();

// The library's whole calibration (segmentation, rounds, jackknife) from
// the producers' 3-deg-per-axis start.
void BM_CalibrateRecording(benchmark::State& state) {
  const Inputs& in = BundledFrame();
  for (auto _ : state) {
    const RecordingCalibration r =
        CalibrateRecording(in.camera, in.frames, in.start, RecordingOptions());
    state.counters["segments_ms"] = r.stage_ms.segments;
    state.counters["pairing_ms"] = r.stage_ms.pairing;
    state.counters["solving_ms"] = r.stage_ms.solving;
  }
}
BENCHMARK(BM_CalibrateRecording)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_DrawRegionOverlay(benchmark::State& state) {
  const Inputs& in = BundledFrame();
  const RecordingCalibration& r = Calibrated();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        DrawRegionOverlay(in.image, in.camera, r.report.cam_from_lidar, r.frames[0].regions));
}
BENCHMARK(BM_DrawRegionOverlay)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EncodeOverlayPng(benchmark::State& state) {
  const Inputs& in = BundledFrame();
  const cv::Mat3b overlay = DrawRegionOverlay(
      in.image, in.camera, Calibrated().report.cam_from_lidar, Calibrated().frames[0].regions);
  for (auto _ : state) benchmark::DoNotOptimize(EncodeImage("regions.png", overlay));
}
BENCHMARK(BM_EncodeOverlayPng)->Unit(benchmark::kMillisecond);

// regions.png, overlay.png and report.html, as `regcal calibrate` writes them
// (the images and the sweep already read).
void BM_WriteCalibrationOutputs(benchmark::State& state) {
  const Inputs& in = BundledFrame();
  const RecordingCalibration& r = Calibrated();
  const fs::path out =
      fs::temp_directory_path() / ("regcal_stages_bench_" + std::to_string(getpid()));
  fs::create_directories(out);
  for (auto _ : state)
    WriteCalibrationOutputs(in.camera, r.frames, r.report, out.string(), nullptr, {in.image},
                            {&in.frames[0].cloud});
  fs::remove_all(out);
}
BENCHMARK(BM_WriteCalibrationOutputs)->Unit(benchmark::kMillisecond)->UseRealTime();

// The fusion of `regcal fuse` (occlusion-aware colouring of the sweep).
void BM_FuseBundledFrame(benchmark::State& state) {
  const Inputs& in = BundledFrame();
  const PointCloud& cloud = in.frames[0].cloud;
  for (auto _ : state)
    benchmark::DoNotOptimize(
        FuseCloud(in.camera, in.reference, cloud.xyz, cloud.ring, in.image, FuseOptions()));
}
BENCHMARK(BM_FuseBundledFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace regcal

BENCHMARK_MAIN();
