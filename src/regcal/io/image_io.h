// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Camera images read for the commands (docs/design.md, "Commands").
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "regcal/camera/camera.h"

namespace regcal {

// Decodes `path` as 8-bit BGR (grey and 16-bit images are converted); throws
// regcal::Error naming the file when it is missing or cannot be decoded.
cv::Mat3b DecodeImage(const std::string& path);

// The image at `path` as 8-bit BGR, checked against the camera's size.
// `camera_path` names the camera in the message. Throws regcal::Error when
// the file is missing, cannot be decoded, or has another size.
cv::Mat3b ReadCameraImage(const std::string& path, const Camera& camera,
                          const std::string& camera_path);

// Throws regcal::Error naming `path` (and `camera_path`, when given) when
// `image` is not of the camera's size.
void CheckImageSize(const std::string& path, const cv::Mat3b& image, const Camera& camera,
                    const std::string& camera_path);

}  // namespace regcal
