// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// The sphere formulation for any central camera (docs/design.md, "Sphere
// formulation"), against synthetic ground truth: the accuracy we require.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "regcal/core/error.h"
#include "regcal/solver/calibrate.h"
#include "regcal/solver/initial_pose.h"
#include "regcal/synth/synth_frames.h"
#include "regcal/synth/synth_scene.h"

namespace regcal {
namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
double Max(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

struct Stats {
  std::vector<double> rotation, translation;
};

Stats RunSeeds(SynthOptions o, int seeds, bool guess = true) {
  SetWarningsEnabled(false);
  Stats s;
  SolveOptions solve;
  solve.compute_delta = false;
  for (int seed = 1; seed <= seeds; ++seed) {
    o.seed = seed;
    const SynthScene scene = GenerateSynthScene(o);
    const auto frames = FramesFromSynthScene(scene, {});
    const CalibrationReport r =
        guess ? Calibrate(scene.camera, frames, scene.initial_cam_from_lidar, solve)
              : CalibrateWithoutGuess(scene.camera, frames, solve);
    EXPECT_EQ(r.solver.formulation, Formulation::kSphere);
    s.rotation.push_back(RotationErrorDeg(r.cam_from_lidar, scene.cam_from_lidar));
    s.translation.push_back(TranslationError(r.cam_from_lidar, scene.cam_from_lidar));
  }
  const size_t worst = static_cast<size_t>(
      std::max_element(s.translation.begin(), s.translation.end()) - s.translation.begin());
  std::cout << o.camera << (o.scan ? " scan" : " mesh") << ": median " << Median(s.rotation)
            << " deg " << Median(s.translation) << " m, max " << Max(s.rotation) << " deg "
            << Max(s.translation) << " m (worst translation: seed " << worst + 1 << ")\n";
  return s;
}

SynthOptions WideScene(const std::string& camera) {
  SynthOptions o;
  o.camera = camera;
  o.num_regions = 3;
  o.first_region_min_off_axis_deg = 60.0;  // at least one region > 60 deg off-axis
  // A wide-angle lens spreads few pixels over a degree (a 1280-px fisheye:
  // 7 px/deg against 37 for the 1920-px pinhole), so regions of angular
  // radius 6-12 deg are the size a 3 deg region is for the pinhole.
  o.min_region_radius_deg = 6.0;
  o.initial_angle_deg = 5.0;
  o.initial_distance_m = 0.3;
  return o;
}

// Target: median <= 0.05 deg / 1 cm and every seed within 0.2 deg / 3 cm.
TEST(SphereSolve, FisheyeExactMeshesFiftySeeds) {
  const Stats s = RunSeeds(WideScene("fisheye"), 50);
  EXPECT_LE(Median(s.rotation), 0.05);
  EXPECT_LE(Median(s.translation), 0.01);
  EXPECT_LE(Max(s.rotation), 0.2);
  EXPECT_LE(Max(s.translation), 0.03);
}

TEST(SphereSolve, OcamExactMeshesFiftySeeds) {
  const Stats s = RunSeeds(WideScene("ocam"), 50);
  EXPECT_LE(Median(s.rotation), 0.05);
  EXPECT_LE(Median(s.translation), 0.01);
  EXPECT_LE(Max(s.rotation), 0.2);
  EXPECT_LE(Max(s.translation), 0.03);
}

SynthOptions WideScan(const std::string& camera) {
  SynthOptions o = WideScene(camera);
  o.scan = true;
  o.lidar.rings = 64;
  o.lidar.range_noise_m = 0.02;
  o.min_region_radius_deg = 6.0;
  // The lidar's vertical field of view (HDL-64E-like, +2 .. -24.9 deg) keeps
  // regions from lying far above or below the horizon; off-axis regions lie
  // to the sides.
  o.first_region_min_off_axis_deg = 45.0;
  return o;
}

// Target: median <= 0.2 deg / 5 cm over 50 seeds.
TEST(SphereSolve, FisheyeSimulatedSixtyFourRingLidar) {
  const Stats s = RunSeeds(WideScan("fisheye"), 50);
  EXPECT_LE(Median(s.rotation), 0.2);
  EXPECT_LE(Median(s.translation), 0.05);
}

TEST(SphereSolve, OcamSimulatedSixtyFourRingLidar) {
  const Stats s = RunSeeds(WideScan("ocam"), 50);
  EXPECT_LE(Median(s.rotation), 0.2);
  EXPECT_LE(Median(s.translation), 0.05);
}

// The reported 1-sigma (generalised least squares, residual variance over
// the whitened residuals, no fudge factor) against the actual errors, per
// axis, on scenes not used to choose anything (seeds 101-124): a Gaussian
// gives a median |error| / sigma of 0.67.
TEST(SphereSolve, ReportedUncertaintyMatchesTheActualErrors) {
  SetWarningsEnabled(false);
  struct Case {
    std::string name;
    SynthOptions options;
  };
  std::vector<Case> cases = {{"fisheye scan", WideScan("fisheye")},
                             {"fisheye exact meshes", WideScene("fisheye")},
                             {"ocam exact meshes, 1% mask flips", WideScene("ocam")}};
  cases[2].options.mask_noise.flip_percent = 1.0;
  for (auto& c : cases) {
    std::vector<double> z;
    SolveOptions solve;
    solve.compute_delta = false;
    for (int seed = 101; seed <= 124; ++seed) {
      c.options.seed = seed;
      const SynthScene scene = GenerateSynthScene(c.options);
      const auto frames = FramesFromSynthScene(scene, {});
      const CalibrationReport r =
          Calibrate(scene.camera, frames, scene.initial_cam_from_lidar, solve);
      const Eigen::AngleAxisd d(r.cam_from_lidar.RotationMatrix() *
                                scene.cam_from_lidar.RotationMatrix().transpose());
      const Eigen::Vector3d w = RadToDeg(d.angle()) * d.axis();
      const Eigen::Vector3d dt = r.cam_from_lidar.translation - scene.cam_from_lidar.translation;
      for (int i = 0; i < 3; ++i) {
        z.push_back(std::abs(w[i]) / r.std_rotation_deg[i]);
        z.push_back(std::abs(dt[i]) / r.std_translation_m[i]);
      }
    }
    const double median = Median(z);
    std::cout << c.name << ": median |error| / sigma " << median << "\n";
    EXPECT_GT(median, 0.3) << c.name;
    EXPECT_LT(median, 1.3) << c.name;
  }
}

TEST(SphereSolve, NoInitialGuessAnyRigRotation) {
  for (const std::string camera : {"pinhole", "fisheye"}) {
    SynthOptions o;
    o.camera = camera;
    o.num_regions = 3;
    o.max_rig_rotation_deg = 180.0;  // any rotation
    o.max_rig_translation_m = 0.5;
    if (camera == "fisheye") o.min_region_radius_deg = 6.0;
    SetWarningsEnabled(false);
    int ok = 0;
    const int seeds = 50;
    SolveOptions solve;
    solve.compute_delta = false;
    for (int seed = 1; seed <= seeds; ++seed) {
      o.seed = seed;
      const SynthScene scene = GenerateSynthScene(o);
      const auto frames = FramesFromSynthScene(scene, {});
      try {
        const CalibrationReport r = CalibrateWithoutGuess(scene.camera, frames, solve);
        if (RotationErrorDeg(r.cam_from_lidar, scene.cam_from_lidar) <= 0.1 &&
            TranslationError(r.cam_from_lidar, scene.cam_from_lidar) <= 0.02)
          ++ok;
      } catch (const Error&) {
      }
    }
    std::cout << camera << " without a guess: " << ok << " / " << seeds
              << " within 0.1 deg, 2 cm\n";
    // The target: 95%.
    EXPECT_GE(ok, 0.95 * seeds) << camera;
  }
}

TEST(SphereSolve, PinholeSceneAgreesWithThePerspectiveFormulation) {
  SynthOptions o = WideScene("pinhole");
  o.first_region_min_off_axis_deg = 0;
  SolveOptions solve;
  solve.compute_delta = false;
  for (int seed = 1; seed <= 5; ++seed) {
    o.seed = seed;
    const SynthScene scene = GenerateSynthScene(o);
    const auto frames = FramesFromSynthScene(scene, {});
    solve.formulation = Formulation::kPerspective;
    const CalibrationReport p =
        Calibrate(scene.camera, frames, scene.initial_cam_from_lidar, solve);
    solve.formulation = Formulation::kSphere;
    const CalibrationReport s =
        Calibrate(scene.camera, frames, scene.initial_cam_from_lidar, solve);
    EXPECT_EQ(s.solver.formulation, Formulation::kSphere);
    EXPECT_LT(RotationErrorDeg(p.cam_from_lidar, s.cam_from_lidar), 0.05) << "seed " << seed;
    EXPECT_LT(TranslationError(p.cam_from_lidar, s.cam_from_lidar), 0.01) << "seed " << seed;
  }
}

TEST(SphereSolve, RegionOutsideTheFieldOfViewIsRefused) {
  const SynthScene scene = GenerateSynthScene(WideScene("fisheye"));
  auto frames = FramesFromSynthScene(scene, {});
  // Move region 0 behind the camera (beyond the ~200 deg field of view).
  LidarRegion& region = frames[0].regions[0].lidar;
  const Rigid3d& c = scene.cam_from_lidar;
  for (auto& v : region.mesh.vertices) {
    Eigen::Vector3d p = c * v;
    p = Eigen::Vector3d(0.01 * p.x(), 0.01 * p.y(), -std::abs(p.z()) - 5.0);  // straight behind
    v = c.Inverse() * p;
  }
  try {
    Calibrate(scene.camera, frames, scene.cam_from_lidar, {});
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("outside the camera's field of view"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(frames[0].regions[0].name), std::string::npos);
  }
}

TEST(SphereSolve, MaskOfAnotherSizeIsRefused) {
  const SynthScene scene = GenerateSynthScene(WideScene("fisheye"));
  auto frames = FramesFromSynthScene(scene, {});
  cv::Mat1b bigger = cv::Mat1b::zeros(scene.camera.height + 10, scene.camera.width + 10);
  frames[0].regions[1].mask.copyTo(bigger(cv::Rect(0, 0, scene.camera.width, scene.camera.height)));
  frames[0].regions[1].mask = bigger;
  try {
    Calibrate(scene.camera, frames, scene.initial_cam_from_lidar, {});
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("camera's image size"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace regcal
