// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// A scene file loaded into memory: camera, per-frame region pairs (mask and
// meshed lidar region), initial pose.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "regcal/camera/camera.h"
#include "regcal/core/rigid3.h"
#include "regcal/io/scene_io.h"
#include "regcal/region/lidar_region.h"
#include "regcal/region/region_pair.h"

namespace regcal {

struct LoadedScene {
  SceneFile file;
  Camera camera;
  std::optional<Rigid3d> initial_cam_from_lidar;
  std::vector<Frame> frames;
};

// Reads every file the scene names; meshes lidar regions given as points.
// Throws regcal::Error naming the file / region on any problem (missing file,
// mask size different from the camera's, empty mask, a lidar label with no or
// fewer than 3 points, ...).
LoadedScene LoadScene(const std::string& scene_path, const MeshingOptions& meshing);

}  // namespace regcal
