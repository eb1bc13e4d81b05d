// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/fusion/fuse_cloud.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "regcal/core/error.h"
#include "regcal/fusion/fusion_test_util.h"
#include "regcal/io/camera_io.h"
#include "regcal/synth/synth_scene.h"

namespace regcal {
namespace {

using test::FusionScore;
using test::ScoreFusion;

SynthOptions OcclusionOptions(const std::string& camera, uint64_t seed) {
  SynthOptions o;
  o.camera = camera;
  o.seed = seed;
  o.num_regions = 4;
  o.allow_overlap = true;
  o.scan = true;
  o.lidar.ground = false;
  return o;
}

TEST(FuseCloudExperiment, DISABLED_Seeds) {
  SetWarningsEnabled(false);
  const char* cam = std::getenv("CAM");
  const char* ext = std::getenv("EXT");
  const int seeds = std::getenv("SEEDS") ? std::atoi(std::getenv("SEEDS")) : 10;
  const int rings = std::getenv("RINGS") ? std::atoi(std::getenv("RINGS")) : 0;
  const double az = std::getenv("AZ") ? std::atof(std::getenv("AZ")) : 0;
  const double rmax = std::getenv("RMAX") ? std::atof(std::getenv("RMAX")) : 0;
  FusionScore total;
  for (int seed = 1; seed <= seeds; ++seed) {
    std::string camera = cam ? cam : "pinhole";
    if (camera == "fisheye") {
      camera = "/tmp/regcal_fisheye_camera.json";
      WriteCameraJson(camera, Camera::Fisheye(1280, 1024, 420, 420, 641.5, 509.5,
                                              {0.03, -0.01, 0.002, -0.0003}));
    }
    SynthOptions o = OcclusionOptions(camera, seed);
    if (rings) o.lidar.rings = rings;
    if (az) o.lidar.azimuth_step_deg = az;
    if (rmax) o.max_region_radius_deg = rmax;
    if (std::getenv("RMIN")) o.min_region_radius_deg = std::atof(std::getenv("RMIN"));
    if (std::getenv("TRANS")) o.max_rig_translation_m = std::atof(std::getenv("TRANS"));
    SynthScene scene;
    try {
      scene = GenerateSynthScene(o);
    } catch (const Error& e) {
      std::printf("seed %d: %s\n", seed, e.what());
      continue;
    }
    FuseOptions f;
    if (ext) f.boundary_extent = std::atof(ext);
    if (std::getenv("IN")) f.interior_extent = std::atof(std::getenv("IN"));
    if (std::getenv("JUMP")) f.surface_jump_relative = std::atof(std::getenv("JUMP"));
    const auto t0 = std::chrono::steady_clock::now();
    const FusedCloud fused =
        FuseCloud(scene.camera, scene.cam_from_lidar, scene.cloud.xyz, scene.cloud.ring,
                  scene.image, f);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const FusionScore s = ScoreFusion(scene, fused);
    if (std::getenv("DETAIL")) {
      const std::vector<int> truth = test::TrueVisibility(scene);
      for (size_t i = 0; i < truth.size(); ++i) {
        if (truth[i] < 0) continue;
        const int k = scene.cloud.label[i] - 1;
        const cv::Vec3b paint = test::RegionPaintRgb(scene, k);
        const bool bad = truth[i] == 1 ? (!fused.visible[i] || test::RgbDistance(fused.rgb[i], paint) > 60)
                                       : fused.visible[i];
        if (!bad) continue;
        const int x = std::lround(fused.pixel[i].x()), y = std::lround(fused.pixel[i].y());
        std::printf("   pt %zu region %d truth %d flag %d uv %.2f %.2f range %.3f buf %.3f rgb %d %d %d paint %d %d %d label@px %d\n",
            i, k, truth[i], fused.visible[i], fused.pixel[i].x(), fused.pixel[i].y(), fused.range[i],
            fused.depth(y, x), fused.rgb[i][0], fused.rgb[i][1], fused.rgb[i][2], paint[0], paint[1], paint[2],
            scene.labels.at<int>(y, x));
      }
    }
    total.visible += s.visible;
    total.visible_right += s.visible_right;
    total.visible_flagged += s.visible_flagged;
    total.occluded += s.occluded;
    total.occluded_coloured += s.occluded_coloured;
    if (!std::getenv("QUIET")) std::printf(
        "seed %2d: %zu pts, visible %lld right %.4f (flag %lld), occluded %lld coloured %.4f "
        "(%lld)  %.1f ms  az %.3f el %.3f\n",
        seed, scene.cloud.size(), s.visible, s.VisibleRightFraction(), s.visible_flagged,
        s.occluded, s.OccludedColouredFraction(), s.occluded_coloured, ms,
        RadToDeg(fused.scan.azimuth_step), RadToDeg(fused.scan.elevation_step));
  }
  std::printf("TOTAL ext %s: visible %lld right %.4f flagged %.4f; occluded %lld coloured %.4f (%lld)\n",
              ext ? ext : "default", total.visible, total.VisibleRightFraction(),
              double(total.visible_flagged) / total.visible, total.occluded,
              total.OccludedColouredFraction(), total.occluded_coloured);
}

}  // namespace
}  // namespace regcal
