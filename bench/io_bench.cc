// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Speed of the readers' refusals of hostile files (the unit tests check the
// messages; these the time): headers that claim a trillion points or records,
// a PNG that claims 10^10 pixels, an OCamCalib affine far from the identity,
// and a scene of 1000 frames whose frames 2-1000 name missing files. Each must
// be refused from its header or its file list, without allocating, decoding
// or meshing what it claims.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "regcal/core/error.h"
#include "regcal/core/rigid3.h"
#include "regcal/io/camera_io.h"
#include "regcal/io/cloud_io.h"
#include "regcal/io/mask_io.h"
#include "regcal/io/mesh_io.h"
#include "regcal/io/ocam_io.h"
#include "regcal/io/scene_loader.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;

// A folder under the system temp folder, made once for the whole run.
const fs::path& BenchDir() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("regcal_io_bench_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

std::string WriteBenchFile(const std::string& name, const std::string& contents) {
  const std::string path = (BenchDir() / name).string();
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
  return path;
}

std::string FloatBytes(const std::vector<float>& values) {
  std::string bytes(values.size() * 4, '\0');
  std::memcpy(&bytes[0], values.data(), bytes.size());
  return bytes;
}

// Runs `read`, which must throw regcal::Error; a benchmark error otherwise.
template <typename F>
void ExpectRefused(benchmark::State& state, F&& read) {
  try {
    read();
  } catch (const Error&) {
    return;
  }
  state.SkipWithError("the hostile input was not refused");
}

void BM_RefuseTrillionPointPcdHeader(benchmark::State& state) {
  const std::string path =
      WriteBenchFile("huge.pcd",
                     "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                     "WIDTH 1000000000000\nHEIGHT 1\nPOINTS 1000000000000\nDATA binary\n" +
                         FloatBytes({1, 2, 3}));
  for (auto _ : state) ExpectRefused(state, [&] { ReadPointCloud(path); });
}
BENCHMARK(BM_RefuseTrillionPointPcdHeader)->Unit(benchmark::kMicrosecond);

void BM_RefuseTrillionVertexPlyHeader(benchmark::State& state) {
  const std::string path =
      WriteBenchFile("huge.ply",
                     "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
                     "property float x\nproperty float y\nproperty float z\nend_header\n" +
                         FloatBytes({1, 2, 3}));
  for (auto _ : state) ExpectRefused(state, [&] { ReadPointCloud(path); });
}
BENCHMARK(BM_RefuseTrillionVertexPlyHeader)->Unit(benchmark::kMicrosecond);

void BM_RefusePlyElementWithoutProperties(benchmark::State& state) {
  const std::string path =
      WriteBenchFile("junk.ply",
                     "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                     "property float y\nproperty float z\nelement junk 1000000000000\n"
                     "element face 1\nproperty list uchar int vertex_indices\nend_header\n" +
                         std::string(36, '\0') + std::string("\x03\0\0\0\0\1\0\0\0\2\0\0\0", 13));
  for (auto _ : state) ExpectRefused(state, [&] { ReadPlyMesh(path); });
}
BENCHMARK(BM_RefusePlyElementWithoutProperties)->Unit(benchmark::kMicrosecond);

// A small valid PNG whose IHDR is rewritten to claim width x height.
std::string PngClaiming(uint32_t width, uint32_t height) {
  std::vector<uchar> bytes;
  cv::imencode(".png", cv::Mat1b(8, 8, uchar{255}), bytes);
  std::string png(bytes.begin(), bytes.end());
  for (int i = 0; i < 4; ++i) {
    png[16 + i] = static_cast<char>(width >> (24 - 8 * i));
    png[20 + i] = static_cast<char>(height >> (24 - 8 * i));
  }
  return png;
}

void BM_RefuseHugePngHeader(benchmark::State& state) {
  const std::string path = WriteBenchFile("huge.png", PngClaiming(100000, 100000));
  for (auto _ : state) ExpectRefused(state, [&] { ReadMask(path, 0, 0); });
}
BENCHMARK(BM_RefuseHugePngHeader)->Unit(benchmark::kMicrosecond);

// fuzz_ocam found an input that took 0.5 s: a near-singular affine matrix.
void BM_RefuseOcamAffineFarFromIdentity(benchmark::State& state) {
  const std::string text =
      "5 -2.065170e+02 0.000000e+00 2.207161e-03 -4.879622e-06 1.865656e-08 \n\n"
      "12 294.182260 152.289570 -12.191217 27.959546 8.241525 -1.970397 10.689256 1.871609 "
      "-6.437684 0.430037 3.215544 0.921484 \n\n"
      "241.800066 394.552874\n\n0.000330 0.000219 0.000257\n\n480 752\n";
  for (auto _ : state)
    ExpectRefused(state, [&] { ParseOcamCalibResults(text, "calib_results.txt"); });
}
BENCHMARK(BM_RefuseOcamAffineFarFromIdentity)->Unit(benchmark::kMicrosecond);

// Frame 1 complete (a wall of label 3 in a 15-ring scan); frames 2-1000 name
// files that do not exist: refused at frame 2 before frame 1 is read.
void BM_RefuseThousandFrameSceneWithMissingFiles(benchmark::State& state) {
  constexpr int kWidth = 200, kHeight = 150;
  WriteCameraJson((BenchDir() / "scene/camera.json").string(),
                  Camera::Pinhole(kWidth, kHeight, 100, 100, 100, 75));
  PointCloud cloud;
  for (int ring = 0; ring < 15; ++ring) {
    const double elevation = (-7.0 + ring) * kPi / 180.0;
    for (double azimuth_deg = -30; azimuth_deg <= 30; azimuth_deg += 0.2) {
      const double azimuth = azimuth_deg * kPi / 180.0;
      const Eigen::Vector3d d(std::cos(elevation) * std::cos(azimuth),
                              std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
      cloud.xyz.push_back((5.0 / d.x()) * d);
      cloud.intensity.push_back(1.0f);
      cloud.ring.push_back(ring);
      cloud.label.push_back(3);
    }
  }
  fs::create_directories(BenchDir() / "scene/masks");
  WritePointCloudPly((BenchDir() / "scene/cloud.ply").string(), cloud);
  cv::Mat1b mask = cv::Mat1b::zeros(kHeight, kWidth);
  cv::rectangle(mask, cv::Rect(60, 50, 80, 40), cv::Scalar(255), cv::FILLED);
  WriteMaskPng((BenchDir() / "scene/masks/wall.png").string(), mask);
  std::string yaml =
      "camera: camera.json\nframes:\n  - cloud: cloud.ply\n    regions: [{name: "
      "wall, mask: masks/wall.png, lidar_label: 3}]\n";
  for (int f = 2; f <= 1000; ++f) {
    yaml += "  - cloud: gone/cloud" + std::to_string(f) + ".pcd\n    regions: [{name: wall, " +
            "mask: gone/mask" + std::to_string(f) + ".png, lidar_label: 3}]\n";
  }
  const std::string path = WriteBenchFile("scene/scene.yaml", yaml);
  for (auto _ : state) ExpectRefused(state, [&] { LoadScene(path, {}); });
}
BENCHMARK(BM_RefuseThousandFrameSceneWithMissingFiles)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace regcal

int main(int argc, char** argv) {
  regcal::SetWarningsEnabled(false);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::filesystem::remove_all(regcal::BenchDir());
  return 0;
}
