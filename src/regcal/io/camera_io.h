// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Camera files (SPEC §7): the camera JSON, and the CalibAnything calib.txt
// (K:, D:, T: lines), recognised by content.
#pragma once

#include <string>

#include "regcal/camera/camera.h"

namespace regcal {

// Throws regcal::Error naming the file and the field on a missing file, a
// malformed document, an unknown model or a missing / unusable parameter.
Camera ReadCamera(const std::string& path);
std::string CameraToJson(const Camera& camera);
void WriteCameraJson(const std::string& path, const Camera& camera);

}  // namespace regcal
