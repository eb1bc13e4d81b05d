// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Occlusion-aware colouring of a lidar cloud from a camera image (the paper's
// last step, `regcal fuse`), for any camera model.
//
// Every point is moved into the camera (p_cam = R p + t) and projected with
// Camera::Project. A depth buffer at image resolution then decides which
// projected points the camera really sees: each point splats its footprint,
// the cell of the lidar's sampling around it, at its distance from the camera
// centre; a point is visible when its distance is at most the buffer's
// minimum at its pixel plus a tolerance. Visible points take the image's
// colour at their sub-pixel position (bilinear); the others a neutral colour.
//
// Footprint of a point p (lidar frame, sensor at the origin) at range
// r = |p|, elevation el and with unit tangents e_az (along its ring) and
// e_el (across rings): the parallelogram spanned in the image by
//   j_az = Project(p + r cos(el) h_az e_az) - Project(p),
//   j_el = Project(p + r h_el e_el) - Project(p),
// i.e. the pixels c + a j_az + b j_el, |a|, |b| <= 1 (a local linearisation of
// the camera model, so lens distortion and every model are handled alike),
// united with a disc of `min_splat_radius_px`. The angular half-extents are
// h_az = splat_extent * azimuth_step, h_el = splat_extent * elevation_step of
// the cloud's scan pattern (region/lidar_region.h EstimateScanPattern, from
// the `ring` field or elevation clusters). splat_extent = 0.5 tiles the
// sensor's field of view exactly (each cell half a step each side); larger
// values close the gaps left by irregular sampling and let a near surface
// reach further towards the first lidar ray that missed it. Without a ring
// structure both half-extents are splat_extent * 1.5 * s, with s the median
// angle between a point and its nearest neighbour (sampled). The footprint is
// in metres r h, so its size in pixels follows the spacing and the range.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "regcal/camera/camera.h"
#include "regcal/core/rigid3.h"
#include "regcal/region/lidar_region.h"

namespace regcal {

struct FuseOptions {
  // Splat half-extent in scan steps (see above).
  double splat_extent = 0.75;
  // Every splat covers at least the pixels within this radius of the point,
  // and at most this far along each footprint axis (a point very close to
  // the camera would otherwise cover the whole image).
  double min_splat_radius_px = 1.0;
  double max_splat_radius_px = 64.0;
  // A point is visible when d <= d_buffer + max(depth_tolerance_m,
  // depth_tolerance_relative * d_buffer), d its distance from the camera
  // centre, d_buffer the buffer at its pixel.
  double depth_tolerance_m = 0.1;
  double depth_tolerance_relative = 0.02;
  // Known scan pattern; estimated from the cloud when !valid().
  ScanPattern scan;
  // Colour (R, G, B) of points that are not visible.
  cv::Vec3b hidden_rgb = cv::Vec3b(128, 128, 128);
};

struct FusedCloud {
  // Per input point.
  std::vector<cv::Vec3b> rgb;          // R, G, B
  std::vector<uint8_t> visible;        // 1 when seen by the camera
  std::vector<Eigen::Vector2f> pixel;  // (u, v); NaN when not projected inside the image
  std::vector<float> range;            // distance from the camera centre (m); NaN as above
  long long num_in_image = 0;          // projected inside the image
  long long num_visible = 0;
  // The splat geometry used: the scan pattern, or (when it has no ring
  // structure) the isotropic step, both in radians.
  ScanPattern scan;
  double isotropic_step = 0.0;
  cv::Mat1f depth;  // the depth buffer (+inf where no splat), camera size
};

// `image_bgr` may be empty (visibility only, every colour hidden_rgb);
// otherwise it must be 8-bit BGR of the camera's size (regcal::Error else).
// `rings` is empty or holds one ring index per point. Non-finite points are
// never visible.
FusedCloud FuseCloud(const Camera& camera, const Rigid3d& cam_from_lidar,
                     const std::vector<Eigen::Vector3d>& points, const std::vector<int>& rings,
                     const cv::Mat3b& image_bgr, const FuseOptions& options);

// Bilinear interpolation of an 8-bit BGR image at (u, v) (pixel centres at
// integers, border pixels repeated), returned as R, G, B.
cv::Vec3b BilinearRgb(const cv::Mat3b& image_bgr, double u, double v);

// Median angle (radians) between a point's direction and its nearest
// neighbour's, over up to `samples` points spread evenly through the cloud;
// 0 for fewer than two distinct directions.
double MedianNeighbourAngle(const std::vector<Eigen::Vector3d>& points, int samples = 2000);

}  // namespace regcal
