// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Helpers shared by the fusion/ tests (not part of the library): the scoring of a fused synthetic
// scene against the exact geometry.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "regcal/fusion/fuse_cloud.h"
#include "regcal/io/io_test_util.h"
#include "regcal/region/region_render.h"
#include "regcal/synth/synth_scene.h"

namespace regcal {
namespace test {

// TempDir (a fresh temporary folder) comes from the io/ tests' helpers.

// Ground truth and score of a fused scan-mode synthetic scene. A lidar point
// of region k (label k + 1) stands for the surface point its beam hit (the
// noise-free intersection of the beam with region k's mesh); it is truly
// visible when the ray from the camera centre to that surface point meets no
// other region's mesh before it (PlanarMeshLocator per region, exact
// polygons), else occluded. A point "takes its region's
// colour" when it is flagged visible and its colour is nearer (RGB distance)
// to region k's paint than to any other region's paint or the grey
// background.
struct FusionScore {
  long long visible = 0;                  // truly visible region points
  long long visible_right = 0;            // ... flagged visible with their region's colour
  long long visible_flagged = 0;          // ... flagged visible at all
  long long occluded = 0;                 // truly occluded region points
  long long occluded_coloured = 0;        // ... flagged visible (took a colour)
  double max_visible_colour_error = 0.0;  // of the right ones, RGB distance to the paint
  // The counts of `other` added (the scores of several scenes as one).
  FusionScore& operator+=(const FusionScore& other) {
    visible += other.visible;
    visible_right += other.visible_right;
    visible_flagged += other.visible_flagged;
    occluded += other.occluded;
    occluded_coloured += other.occluded_coloured;
    max_visible_colour_error = std::max(max_visible_colour_error, other.max_visible_colour_error);
    return *this;
  }
  double VisibleRightFraction() const {
    return visible > 0 ? static_cast<double>(visible_right) / visible : 0.0;
  }
  double OccludedColouredFraction() const {
    return occluded > 0 ? static_cast<double>(occluded_coloured) / occluded : 0.0;
  }
};

// The paint of region k in the scene's image (R, G, B), read from a pixel
// the noise-free label image gives to it.
inline cv::Vec3b RegionPaintRgb(const SynthScene& scene, int k) {
  for (int v = 0; v < scene.labels.rows; ++v)
    for (int u = 0; u < scene.labels.cols; ++u)
      if (scene.labels.at<int>(v, u) == k + 1) {
        const cv::Vec3b bgr = scene.image(v, u);
        return cv::Vec3b(bgr[2], bgr[1], bgr[0]);
      }
  return cv::Vec3b(0, 0, 0);
}

inline double RgbDistance(const cv::Vec3b& a, const cv::Vec3b& b) {
  const double dr = a[0] - b[0], dg = a[1] - b[1], db = a[2] - b[2];
  return std::sqrt(dr * dr + dg * dg + db * db);
}

// Truth per cloud point: -1 not a region point (or not projected), 0
// occluded, 1 visible.
inline std::vector<int> TrueVisibility(const SynthScene& scene) {
  std::vector<std::unique_ptr<PlanarMeshLocator>> locators;
  for (const SynthRegion& r : scene.regions)
    locators.push_back(std::make_unique<PlanarMeshLocator>(r.mesh, r.plane));
  const Eigen::Vector3d centre = scene.cam_from_lidar.TargetOriginInSource();
  std::vector<int> truth(scene.cloud.size(), -1);
  for (size_t i = 0; i < scene.cloud.size(); ++i) {
    const int k = scene.cloud.label[i] - 1;
    if (k < 0) continue;
    const Eigen::Vector3d beam = scene.cloud.xyz[i].normalized();
    const double hit = locators[k]->IntersectRayFromOrigin(beam);
    const Eigen::Vector3d p = hit > 0.0 ? Eigen::Vector3d(hit * beam) : scene.cloud.xyz[i];
    Eigen::Vector2d uv;
    if (!scene.camera.Project(scene.cam_from_lidar * p, &uv) || uv.x() < -0.5 || uv.y() < -0.5 ||
        uv.x() >= scene.camera.width - 0.5 || uv.y() >= scene.camera.height - 0.5)
      continue;
    bool occluded = false;
    for (size_t j = 0; j < locators.size(); ++j) {
      if (static_cast<int>(j) == k) continue;
      const double lambda = locators[j]->IntersectRay(centre, p - centre);
      if (lambda > 0.0 && lambda < 1.0) occluded = true;
    }
    truth[i] = occluded ? 0 : 1;
  }
  return truth;
}

inline FusionScore ScoreFusion(const SynthScene& scene, const FusedCloud& fused) {
  std::vector<cv::Vec3b> paints;
  for (size_t k = 0; k < scene.regions.size(); ++k)
    paints.push_back(RegionPaintRgb(scene, static_cast<int>(k)));
  const cv::Vec3b grey(128, 128, 128);
  const std::vector<int> truth = TrueVisibility(scene);
  FusionScore score;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (truth[i] < 0) continue;
    const int k = scene.cloud.label[i] - 1;
    if (truth[i] == 0) {
      ++score.occluded;
      if (fused.visible[i]) ++score.occluded_coloured;
      continue;
    }
    ++score.visible;
    if (!fused.visible[i]) continue;
    ++score.visible_flagged;
    const double own = RgbDistance(fused.rgb[i], paints[k]);
    bool nearest = own < RgbDistance(fused.rgb[i], grey);
    for (size_t j = 0; j < paints.size(); ++j)
      if (static_cast<int>(j) != k && RgbDistance(fused.rgb[i], paints[j]) <= own) nearest = false;
    if (nearest) {
      ++score.visible_right;
      score.max_visible_colour_error = std::max(score.max_visible_colour_error, own);
    }
  }
  return score;
}

}  // namespace test
}  // namespace regcal
