// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// The input of a calibration: per frame, region pairs (an image mask and the
// lidar region of the same planar surface).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "regcal/region/lidar_region.h"

namespace regcal {

struct RegionPair {
  std::string name;
  cv::Mat1b mask;      // camera size, 0/255
  LidarRegion lidar;
};

struct Frame {
  std::string cloud_path;  // may be empty
  std::string image_path;  // may be empty
  std::vector<RegionPair> regions;
};

}  // namespace regcal
