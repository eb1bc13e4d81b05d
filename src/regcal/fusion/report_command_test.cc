// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// The outputs `regcal calibrate` writes next to calibration.json
// (tools/report_command.h).
#include "regcal/tools/report_command.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>

#include "regcal/core/error.h"
#include "regcal/fusion/fusion_test_util.h"
#include "regcal/fusion/overlay.h"
#include "regcal/io/scene_loader.h"
#include "regcal/region/region_overlap.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;

std::string ReadAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// The scene written by synth, loaded as `regcal calibrate` loads it, and a
// report at the true pose (what a perfect solve returns).
struct Loaded {
  LoadedScene scene;
  CalibrationReport report;
};

Loaded LoadSynth(const test::TempDir& dir, bool scan) {
  SetWarningsEnabled(false);
  SynthOptions o;
  o.width = 960;
  o.height = 600;
  o.seed = 5;
  o.num_regions = 3;
  o.scan = scan;
  const SynthScene synth = GenerateSynthScene(o);
  WriteSynthScene(synth, dir.path().string());
  Loaded l;
  l.scene = LoadScene(dir / "scene.yaml", MeshingOptions());
  SetWarningsEnabled(true);
  l.report.cam_from_lidar = synth.cam_from_lidar;
  l.report.initial_cam_from_lidar = synth.initial_cam_from_lidar;
  l.report.solver.formulation = Formulation::kPerspective;
  for (const Frame& f : l.scene.frames) {
    for (const RegionPair& pair : f.regions) {
      RegionReport r;
      r.name = pair.name;
      r.delta_percent_initial =
          RegionDeltaPercent(l.scene.camera, synth.initial_cam_from_lidar, pair);
      r.delta_percent = RegionDeltaPercent(l.scene.camera, synth.cam_from_lidar, pair);
      l.report.regions.push_back(r);
    }
  }
  return l;
}

TEST(WriteCalibrationOutputs, RegionsOverlayAndReportForAFrameWithImageAndCloud) {
  test::TempDir dir;
  const Loaded l = LoadSynth(dir, true);
  ASSERT_FALSE(l.scene.frames[0].image_path.empty());
  ASSERT_FALSE(l.scene.frames[0].cloud_path.empty());
  const std::string out = dir / "out";
  const std::vector<std::string> written =
      WriteCalibrationOutputs(l.scene.camera, l.scene.frames, l.report, out);
  ASSERT_EQ(written.size(), 3u);
  for (const char* name : {"regions.png", "overlay.png", "report.html"}) {
    EXPECT_TRUE(fs::exists(fs::path(out) / name)) << name;
  }
  const cv::Mat regions = cv::imread(out + "/regions.png");
  EXPECT_EQ(regions.cols, 960);
  EXPECT_EQ(regions.rows, 600);
  const std::string html = ReadAll(out + "/report.html");
  EXPECT_EQ(Count(html, "class=\"region-row\""), 3);
  // regions.png, overlay.png and the regions at the initial pose.
  EXPECT_EQ(Count(html, "<img "), 3);
  EXPECT_EQ(Count(html, "data:image/png;base64,"), 3);
}

TEST(WriteCalibrationOutputs, WithoutImageRegionsOnBlackAndNoOverlay) {
  test::TempDir dir;
  Loaded l = LoadSynth(dir, false);
  l.scene.frames[0].image_path.clear();
  const std::string out = dir / "out";
  WriteCalibrationOutputs(l.scene.camera, l.scene.frames, l.report, out);
  EXPECT_FALSE(fs::exists(out + "/overlay.png"));
  const cv::Mat3b regions = cv::imread(out + "/regions.png");
  ASSERT_FALSE(regions.empty());
  // Black but for the outlines, labels and key.
  EXPECT_GT(cv::countNonZero(cv::Mat1b(regions.reshape(1) == 0)), 0.9 * regions.total() * 3);
  const std::string html = ReadAll(out + "/report.html");
  EXPECT_EQ(Count(html, "<img "), 2);
}

TEST(WriteCalibrationOutputs, SeveralFramesGetNumberedFigures) {
  test::TempDir dir;
  Loaded l = LoadSynth(dir, false);
  l.scene.frames.push_back(l.scene.frames[0]);
  for (size_t k = 0; k < l.scene.frames[0].regions.size(); ++k)
    l.report.regions.push_back(l.report.regions[k]);
  const std::string out = dir / "out";
  WriteCalibrationOutputs(l.scene.camera, l.scene.frames, l.report, out);
  EXPECT_TRUE(fs::exists(out + "/regions.png"));
  EXPECT_TRUE(fs::exists(out + "/regions_frame2.png"));
  EXPECT_TRUE(fs::exists(out + "/overlay_frame2.png"));
  const std::string html = ReadAll(out + "/report.html");
  EXPECT_EQ(Count(html, "class=\"region-row\""), 6);
  EXPECT_NE(html.find("<th>frame</th>"), std::string::npos);
}

TEST(WriteCalibrationOutputs, UnreadableImageIsAnErrorNamingIt) {
  test::TempDir dir;
  Loaded l = LoadSynth(dir, false);
  { std::ofstream(dir / "image.png", std::ios::binary | std::ios::trunc) << "garbage"; }
  try {
    WriteCalibrationOutputs(l.scene.camera, l.scene.frames, l.report, dir / "out");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("image.png"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "out/report.html"));
}

}  // namespace
}  // namespace regcal
