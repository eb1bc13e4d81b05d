// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// `regcal fuse` as a library function (tools/fuse_command.h): outputs and
// the messages for bad input.
#include "regcal/tools/fuse_command.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "regcal/core/error.h"
#include "regcal/fusion/fusion_test_util.h"
#include "regcal/io/calibration_io.h"
#include "regcal/io/cloud_io.h"
#include "regcal/synth/synth_scene.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;

// A scan-mode synthetic scene written under `dir`: scene.yaml, camera.json,
// cloud.ply, image.png, truth.json.
void WriteScene(const test::TempDir& dir) {
  SetWarningsEnabled(false);
  SynthOptions o;
  o.width = 960;
  o.height = 600;
  o.seed = 3;
  o.num_regions = 3;
  o.scan = true;
  WriteSynthScene(GenerateSynthScene(o), dir.path().string());
  SetWarningsEnabled(true);
}

FuseCommand CommandFor(const test::TempDir& dir) {
  FuseCommand c;
  c.camera = dir / "camera.json";
  c.cloud = dir / "cloud.ply";
  c.image = dir / "image.png";
  c.calibration = dir / "truth.json";
  c.output_dir = dir / "out";
  return c;
}

// The message of the regcal::Error `run` throws ("" when none).
template <typename F>
std::string ErrorOf(F&& run) {
  try {
    run();
  } catch (const Error& e) {
    std::printf("regcal: error: %s\n", e.what());
    return e.what();
  }
  return "";
}

TEST(RunFuse, WritesTheColouredCloudAndTheOverlay) {
  test::TempDir dir;
  WriteScene(dir);
  FuseCommand command = CommandFor(dir);
  command.write_pcd = true;
  std::ostringstream log;
  const FuseSummary summary = RunFuse(command, log);
  EXPECT_NE(log.str().find("colored.ply"), std::string::npos) << log.str();
  const PointCloud input = ReadPointCloud(dir / "cloud.ply");
  EXPECT_EQ(summary.points, static_cast<long long>(input.size()));
  EXPECT_GT(summary.visible, 0);
  EXPECT_LE(summary.visible, summary.in_image);
  // Read back (the io reader takes x y z and ignores the rest).
  EXPECT_EQ(ReadPointCloud(dir / "out/colored.ply").size(), input.size());
  EXPECT_EQ(ReadPointCloud(dir / "out/colored.pcd").size(), input.size());
  const cv::Mat overlay = cv::imread(dir / "out/overlay.png");
  EXPECT_EQ(overlay.cols, 960);
  EXPECT_EQ(overlay.rows, 600);
  // Nothing but the outputs in the folder (no temporaries left).
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir / "out")) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 3);
}

TEST(RunFuse, ImageOfAnotherSizeNamesBothFiles) {
  test::TempDir dir;
  WriteScene(dir);
  cv::Mat image = cv::imread(dir / "image.png");
  cv::resize(image, image, cv::Size(480, 300));
  cv::imwrite(dir / "small.png", image);
  FuseCommand command = CommandFor(dir);
  command.image = dir / "small.png";
  std::ostringstream log;
  const std::string message = ErrorOf([&] { RunFuse(command, log); });
  EXPECT_NE(message.find("small.png"), std::string::npos) << message;
  EXPECT_NE(message.find("480x300"), std::string::npos) << message;
  EXPECT_NE(message.find("960x600"), std::string::npos) << message;
  EXPECT_NE(message.find("camera.json"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "out/colored.ply"));
}

TEST(RunFuse, UnreadableImageNamesTheFile) {
  test::TempDir dir;
  WriteScene(dir);
  { std::ofstream(dir / "broken.png", std::ios::binary) << "\x89PNG\r\n\x1a\n not really"; }
  FuseCommand command = CommandFor(dir);
  command.image = dir / "broken.png";
  std::ostringstream log;
  std::string message = ErrorOf([&] { RunFuse(command, log); });
  EXPECT_NE(message.find("broken.png"), std::string::npos) << message;
  EXPECT_NE(message.find("cannot be decoded"), std::string::npos) << message;
  command.image = dir / "missing.png";
  message = ErrorOf([&] { RunFuse(command, log); });
  EXPECT_NE(message.find("missing.png"), std::string::npos) << message;
  EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "out/colored.ply"));
}

TEST(RunFuse, CalibrationThatIsNotRigidNamesTheFile) {
  test::TempDir dir;
  WriteScene(dir);
  FuseCommand command = CommandFor(dir);
  command.calibration = dir / "scaled.json";
  {
    std::ofstream(command.calibration)
        << R"({"cam_from_lidar": [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]})";
  }
  std::ostringstream log;
  std::string message = ErrorOf([&] { RunFuse(command, log); });
  EXPECT_NE(message.find("scaled.json"), std::string::npos) << message;
  EXPECT_NE(message.find("cam_from_lidar"), std::string::npos) << message;
  {
    std::ofstream(command.calibration)
        << R"({"cam_from_lidar": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]})";
  }
  message = ErrorOf([&] { RunFuse(command, log); });
  EXPECT_NE(message.find("scaled.json"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "out/colored.ply"));
}

}  // namespace
}  // namespace regcal
