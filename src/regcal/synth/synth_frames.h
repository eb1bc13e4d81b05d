// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// A synthetic scene as the solver's input, without going through files:
// the region pairs exactly as `regcal calibrate` would build them from the
// written scene (exact meshes via RegionFromMesh, scans via MeshFromPoints).
#pragma once

#include <vector>

#include "regcal/region/lidar_region.h"
#include "regcal/region/region_pair.h"
#include "regcal/synth/synth_scene.h"

namespace regcal {

std::vector<Frame> FramesFromSynthScene(const SynthScene& scene, const MeshingOptions& meshing);

}  // namespace regcal
