// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Pairing of lidar segments with generic image masks under the current pose
// (docs/design.md, "Pairing"): each segment is projected, clipped to the image, and scored
// against each mask clipped to the segment's lidar coverage; pairs must be
// planar, large enough, mostly seen by both sensors and unambiguous.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "regcal/camera/camera.h"
#include "regcal/core/calibration_report.h"
#include "regcal/core/rigid3.h"
#include "regcal/region/common_visibility.h"
#include "regcal/region/compact_mask.h"
#include "regcal/region/lidar_region.h"

namespace regcal {

struct PairingOptions {
  // Scores are computed on a grid of 1/grid_scale the image size.
  int grid_scale = 4;
  // Largest image shift (pixels, full resolution) between a segment's
  // projection and its mask that the current pose may still be off by; a
  // segment is compared with a mask after moving its projection toward the
  // mask's centroid by at most this much.
  double search_radius_px = 60.0;
  // A pair needs this intersection over union (after the shift) ...
  double min_iou = 0.5;
  // ... and the segment's second best mask at most this fraction of the
  // best one's IoU.
  double max_ambiguity = 0.75;
  long long min_mask_pixels = 400;
  // Masks thinner than this on average (2 area / perimeter, pixels) are left
  // out: lines, poles, curbs.
  double min_thickness_px = 12.0;
  int min_segment_points = 30;
  // Fraction of a segment's points that must project into the image, and of
  // a mask's pixels that must fall inside the segment's lidar coverage.
  // (0: a large surface such as the road is mostly outside the image, and
  // the part inside is what counts, docs/design.md, "Pairing").
  double min_segment_seen = 0.0;
  double min_mask_covered = 0.0;
  // A segment seen at more than this angle from its normal (at the centroid
  // of its points in the image) is edge-on. Roads are seen at 80-87 degrees.
  double max_viewing_angle_deg = 87.0;
  // A mask that lies at least this much inside a paired segment's footprint
  // joins its pair (RegionMatch::extra_masks); 0: masks pair alone.
  double min_part_inside = 0.8;
};

struct RegionMatch {
  int mask = -1;
  int segment = -1;
  double iou = 0.0;            // after the shift
  double iou_unshifted = 0.0;  // at the current pose
  double shift_px = 0.0;       // the shift applied (full-resolution pixels)
  cv::Point shift{0, 0};       // the same, on the scoring grid
  double mask_covered = 0.0;   // fraction of the mask inside the lidar coverage
  double segment_seen = 0.0;   // fraction of the segment's points in the image
  // The segment's projected footprint: its centroid (full-resolution
  // pixels), its share of the image, and whether it reaches the image's
  // border (its shift is then not the pose error's alone).
  Eigen::Vector2d footprint_centroid_px = Eigen::Vector2d::Zero();
  double footprint_fraction = 0.0;
  bool footprint_at_border = false;
  // Other masks that show parts of the same surface: the pair's image side
  // is the union of `mask` and these.
  std::vector<int> extra_masks;
};

struct PairingResult {
  std::vector<RegionMatch> pairs;
  // Every (mask, segment) scored with the segment moved toward the mask by
  // their centroids' difference (within the search radius), before any
  // consensus: the evidence a pose correction can be voted from.
  std::vector<RegionMatch> candidates;
  // Named by the mask's or segment's name, frame 0 (the caller's to set).
  std::vector<RejectionRecord> rejected_masks;
  std::vector<RejectionRecord> rejected_segments;
};

// The masks of one frame as the pairing scores them (on its grid, with their
// size and thickness, those too small or too thin set apart with the reason):
// they do not depend on the pose, so rounds of pairing prepare them once.
// Throws regcal::Error when a mask is not of the camera's size.
struct PairingMasks {
  int grid_scale = 0;
  std::vector<std::string> names;
  cv::Size grid_size;
  std::vector<cv::Mat1b> small;  // on the grid, the crop of `box`
  std::vector<bool> usable;
  std::vector<long long> pixels;  // full resolution
  std::vector<cv::Rect> box;      // on the grid
  std::vector<double> thickness;  // 2 area / perimeter, full-resolution pixels
  std::vector<RejectionRecord> rejected;
  // Mask m on the whole grid (grid_size), 0/255.
  cv::Mat1b OnGrid(size_t m) const {
    cv::Mat1b out = cv::Mat1b::zeros(grid_size);
    if (box[m].area() > 0) small[m].copyTo(out(box[m]));
    return out;
  }
};
PairingMasks PreparePairingMasks(const Camera& camera, const std::vector<std::string>& mask_names,
                                 const std::vector<cv::Mat1b>& masks,
                                 const PairingOptions& options);
PairingMasks PreparePairingMasks(const Camera& camera, const std::vector<std::string>& mask_names,
                                 const std::vector<CompactMask>& masks,
                                 const PairingOptions& options);

// segments: meshed lidar regions (whole, in the lidar frame); masks: 0/255 of
// the camera's size, or prepared (same options.grid_scale). Throws
// regcal::Error when a mask has another size.
PairingResult PairSegmentsWithMasks(const Camera& camera, const PixelRays& rays,
                                    const Rigid3d& cam_from_lidar,
                                    const std::vector<LidarRegion>& segments,
                                    const PairingMasks& masks, const PairingOptions& options);
PairingResult PairSegmentsWithMasks(const Camera& camera, const PixelRays& rays,
                                    const Rigid3d& cam_from_lidar,
                                    const std::vector<LidarRegion>& segments,
                                    const std::vector<std::string>& mask_names,
                                    const std::vector<cv::Mat1b>& masks,
                                    const PairingOptions& options);

// The 0/255 footprint of a meshed region projected into the image at
// `cam_from_lidar`, on a grid of 1/grid_scale the image size (triangles with
// a vertex outside the camera's valid field of view are left out).
cv::Mat1b ProjectedFootprint(const Camera& camera, const Rigid3d& cam_from_lidar,
                             const LidarRegion& region, int grid_scale);

}  // namespace regcal
