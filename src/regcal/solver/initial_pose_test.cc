// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/solver/initial_pose.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "regcal/core/error.h"
#include "regcal/synth/synth_frames.h"
#include "regcal/synth/synth_scene.h"

namespace regcal {
namespace {

// Four regions 4-20 m from a rig of any rotation, exact meshes and masks.
SynthOptions AnyRigRotation(const std::string& camera, double max_translation_m) {
  SynthOptions o;
  o.camera = camera;
  o.num_regions = 4;
  o.max_rig_rotation_deg = 180.0;
  o.max_rig_translation_m = max_translation_m;
  o.min_distance_m = 4.0;
  if (camera == "fisheye") o.min_region_radius_deg = 6.0;
  return o;
}

// The mean direction of a mask on the sphere and the direction of its
// region's area centroid differ by the region's extent (the centroid of the
// solid angle is not that of the area), up to 0.53 deg (pinhole) and
// 0.66 deg (fisheye) measured over 30 seeds of these scenes; a rig
// translation t adds at most the parallax atan(|t| / d) of the nearest region
// d away. The bound: 1.5 deg plus that parallax, on every seed.
constexpr double kExtentBoundDeg = 1.5;

double ParallaxDeg(const SynthScene& scene) {
  double nearest = 1e9;
  for (const SynthRegion& r : scene.regions)
    nearest = std::min(nearest, (scene.cam_from_lidar * r.centre).norm());
  return RadToDeg(std::atan(scene.cam_from_lidar.translation.norm() / nearest));
}

TEST(InitialPose, CentroidAlignmentIsNearTheTruthForAnyRigRotation) {
  SetWarningsEnabled(false);
  for (const std::string camera : {"pinhole", "fisheye"}) {
    for (const double max_translation_m : {0.0, 0.5}) {
      SynthOptions o = AnyRigRotation(camera, max_translation_m);
      for (int seed = 1; seed <= 10; ++seed) {
        o.seed = seed;
        const SynthScene scene = GenerateSynthScene(o);
        const Rigid3d pose = CentroidAlignmentPose(scene.camera, FramesFromSynthScene(scene, {}));
        EXPECT_LE(RotationErrorDeg(pose, scene.cam_from_lidar),
                  kExtentBoundDeg + ParallaxDeg(scene))
            << camera << " seed " << seed << " rig translation "
            << scene.cam_from_lidar.translation.norm() << " m";
        EXPECT_EQ(pose.translation, Eigen::Vector3d::Zero());
      }
    }
  }
}

// With one region the start is the least rotation that takes the lidar
// centroid's direction d to the mask's mean direction s: R d = s, and its
// angle is the angle between them.
TEST(InitialPose, OneRegionGivesTheLeastRotationOntoItsDirection) {
  SetWarningsEnabled(false);
  SynthOptions o = AnyRigRotation("pinhole", 0.0);
  o.num_regions = 1;
  o.seed = 3;
  const SynthScene scene = GenerateSynthScene(o);
  const std::vector<Frame> frames = FramesFromSynthScene(scene, {});
  const Rigid3d pose = CentroidAlignmentPose(scene.camera, frames);
  const Eigen::Vector3d d = scene.regions[0].centre.normalized();
  // Within the extent bound of the true direction, and R d on the unit
  // sphere; applying the pose to d lands where the truth does.
  const Eigen::Vector3d seen = pose.rotation * d;
  const Eigen::Vector3d truth = scene.cam_from_lidar.rotation * d;
  EXPECT_NEAR(seen.norm(), 1.0, 1e-12);
  EXPECT_LE(RadToDeg(std::acos(std::clamp(seen.dot(truth), -1.0, 1.0))), kExtentBoundDeg);
  // Least rotation: its angle is the angle between d and R d.
  const double angle = Eigen::AngleAxisd(pose.rotation).angle();
  EXPECT_NEAR(angle, std::acos(std::clamp(d.dot(seen), -1.0, 1.0)), 1e-9);
}

TEST(InitialPose, NoUsableRegionIsAnError) {
  SetWarningsEnabled(false);
  SynthOptions o = AnyRigRotation("pinhole", 0.0);
  const SynthScene scene = GenerateSynthScene(o);
  std::vector<Frame> frames = FramesFromSynthScene(scene, {});
  for (RegionPair& pair : frames[0].regions) pair.mask.setTo(0);
  try {
    CentroidAlignmentPose(scene.camera, frames);
    FAIL() << "empty masks gave a pose";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no region to estimate an initial pose from"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace regcal
