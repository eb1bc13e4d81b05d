// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// check.html (docs/design.md, "Check"): one self-contained page (pictures as
// base64 PNG data URIs, plots as inline SVG) showing a `regcal check`: the
// verdict and the preferred correction with its sigma, per frame the signals'
// sensitivity curves about each camera axis, the overlays at the checked
// pose and at the preferred correction, and the drift of the preferred
// correction over the frames.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "regcal/pipeline/calibration_check.h"

namespace regcal {

struct CheckOverlays {
  cv::Mat3b at_pose;        // the range overlay at the checked pose
  cv::Mat3b at_correction;  // and at the preferred correction
};

// `overlays` holds the first frames' overlays (may be fewer than frames).
// An inline script marks each <img> with data-loaded="1" once decoded and
// writes the counts into <body data-images-loaded data-images-total>, and
// the number of plots into data-plots.
std::string CheckReportHtml(const SetCheck& check, const Rigid3d& cam_from_lidar,
                            const std::vector<CheckOverlays>& overlays);

}  // namespace regcal
