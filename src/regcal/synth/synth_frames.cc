// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/synth/synth_frames.h"

namespace regcal {

std::vector<Frame> FramesFromSynthScene(const SynthScene& scene, const MeshingOptions& meshing) {
  Frame frame;
  for (size_t k = 0; k < scene.regions.size(); ++k) {
    const SynthRegion& region = scene.regions[k];
    RegionPair pair;
    pair.name = region.name;
    pair.mask = region.mask;
    if (scene.scan) {
      std::vector<Eigen::Vector3d> points;
      std::vector<int> rings;
      for (size_t i = 0; i < scene.cloud.size(); ++i) {
        if (scene.cloud.label[i] != static_cast<int>(k) + 1) continue;
        points.push_back(scene.cloud.xyz[i]);
        if (!scene.cloud.ring.empty()) rings.push_back(scene.cloud.ring[i]);
      }
      pair.lidar = MeshFromPoints(region.name, points, rings, meshing);
    } else {
      pair.lidar = RegionFromMesh(region.name, region.mesh);
    }
    frame.regions.push_back(std::move(pair));
  }
  return {frame};
}

}  // namespace regcal
