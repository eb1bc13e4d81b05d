// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Edge alignment (docs/design.md, "Edge alignment"): before any mask is
// paired with a lidar segment, the rotation of a rough start is corrected by
// bringing the sweep's depth edges (region/scan_edges.h) onto the outlines
// of the image's masks. With D(u) the distance (pixels) from pixel u to the
// nearest mask outline and p_i the edge points,
//
//   E(R, c) = (1 / N) sum_i min(D(pi(R (p_i - c))), tau)
//
// (pi the camera's projection, c the camera centre in the lidar frame; the
// points are those the start shows in the image, and one that a rotation
// moves out counts tau). E is a truncated chamfer distance:
// edges of objects that only one sensor sees cost at most tau each and do
// not pull. It is minimised over the rotation with the camera centre held,
// first on a grid of rotations about the camera axes (tau of the order of
// the grid step in pixels), then by a compass search with shrinking steps
// and tau. Translation is left to the region solve: a centre error moves
// near and far edges by different amounts, which the edges alone hardly
// tell from noise.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "regcal/camera/camera.h"
#include "regcal/core/rigid3.h"

namespace regcal {

// D(u): the Euclidean distance (pixels) from each pixel to the nearest
// outline pixel of any mask (a mask pixel with a 4-neighbour outside it;
// the image's border is no outline). Masks of the camera's size, 0/255.
cv::Mat1f MaskOutlineDistance(const std::vector<cv::Mat1b>& masks, cv::Size size);

// The pixels per degree that set tau from an angle: PixelsPerDegreeNearAxis
// (camera/camera.h), at least 1e-3, and 1 when the optical axis does not
// project.
double EdgePixelsPerDegree(const Camera& camera);

struct EdgeAlignmentOptions {
  // Half-width of the rotation grid about each camera axis (degrees) and
  // its step.
  double search_deg = 4.5;
  double grid_step_deg = 1.5;
  // The compass search stops below this step (degrees).
  double final_step_deg = 0.02;
  // Truncation tau (pixels) of the finest level.
  double final_tau_px = 6.0;
  // At most this many edge points are used (evenly subsampled).
  int max_points = 4000;
};

struct EdgeAlignment {
  Rigid3d cam_from_lidar;
  double cost_start = 0.0;  // E at the start, with the final tau
  double cost = 0.0;        // E at the answer, with the final tau
  int points = 0;           // edge points used
  int evaluations = 0;
};

// Minimises E over the rotation of `start` (camera centre held). Returns the
// start unchanged when there are too few edge points (fewer than 50).
EdgeAlignment AlignEdgesToMasks(const Camera& camera, const cv::Mat1f& outline_distance,
                                const std::vector<Eigen::Vector3d>& edge_points_in_lidar,
                                const Rigid3d& start, const EdgeAlignmentOptions& options = {});

// E at a pose with truncation tau (for checks and tests).
double EdgeAlignmentCost(const Camera& camera, const cv::Mat1f& outline_distance,
                         const std::vector<Eigen::Vector3d>& edge_points_in_lidar,
                         const Rigid3d& cam_from_lidar, double tau_px);

}  // namespace regcal
