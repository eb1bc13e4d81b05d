// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/region/common_visibility.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <random>

#include "regcal/core/error.h"
#include "regcal/region/region_render.h"
#include "regcal/region/region_test_util.h"

namespace regcal {
namespace {

using test::CamFromLidarAtOrigin;
using test::Wall;

// A scan pattern whose last ring is at `top_deg`.
ScanPattern SensorWithTopRing(double top_deg) {
  ScanPattern scan;
  scan.azimuth_step = DegToRad(0.2);
  scan.elevation_step = DegToRad(0.4);
  scan.sensor_min_elevation = DegToRad(-25.0);
  scan.sensor_max_elevation = DegToRad(top_deg);
  return scan;
}

TEST(CommonVisibility, MaskIsClippedAtTheSensorsLastRing) {
  const Camera camera = Camera::Pinhole(800, 600, 500, 500, 399.5, 299.5);
  const Rigid3d cam_from_lidar = CamFromLidarAtOrigin();
  const PixelRays rays(camera);
  // The camera sees the wall from -8 to +20 deg; the lidar only up to +3 deg,
  // its last ring, over the same azimuths.
  const LidarRegion seen_by_camera = Wall(10.0, 15.0, -8.0, 20.0);
  LidarRegion seen_by_lidar = Wall(10.0, 15.0, -8.0, 3.0);
  seen_by_lidar.scan = SensorWithTopRing(3.0);
  const cv::Mat1b mask =
      RenderRegionMask(camera, cam_from_lidar, seen_by_camera.mesh, seen_by_camera.plane);
  const cv::Mat1b expected =
      RenderRegionMask(camera, cam_from_lidar, seen_by_lidar.mesh, seen_by_lidar.plane);
  long long removed = 0;
  const cv::Mat1b clipped = ClipMaskToCoverage(mask, rays, cam_from_lidar, seen_by_lidar.plane,
                                               CoverageOfRegion(seen_by_lidar), &removed);
  const double kept = cv::countNonZero(clipped);
  EXPECT_EQ(removed, cv::countNonZero(mask) - static_cast<long long>(kept));
  // The part above the lidar's last ring is gone, the rest is kept: the
  // clipped mask is the lidar region's own image up to the pixels along the
  // cut (the rendered mesh has straight chords where the cut is curved):
  // at most two pixel rows along it.
  cv::Mat1b diff;
  cv::bitwise_xor(clipped, expected, diff);
  cv::Mat column_sums;
  cv::reduce(expected / 255, column_sums, 0, cv::REDUCE_SUM, CV_32S);
  const int cut_length = cv::countNonZero(column_sums);
  EXPECT_GT(cut_length, 200);
  EXPECT_LE(cv::countNonZero(diff), 2 * cut_length);
  EXPECT_GT(removed, 0.3 * cv::countNonZero(mask));
}

TEST(CommonVisibility, MaskIsNotClippedAtTheRegionsOwnEdges) {
  // A region that ends below the sensor's last ring ends where the surface
  // ends, which the mask decides (clipping it there would cut the surface
  // between the last hit and the first miss): a mask taller and wider than
  // the lidar region keeps its size.
  const Camera camera = Camera::Pinhole(800, 600, 500, 500, 399.5, 299.5);
  const Rigid3d cam_from_lidar = CamFromLidarAtOrigin();
  const PixelRays rays(camera);
  const LidarRegion larger = Wall(10.0, 12.0, -6.0, 6.0);
  LidarRegion region = Wall(10.0, 10.0, -5.0, 5.0);
  region.scan = SensorWithTopRing(15.0);
  const cv::Mat1b mask = RenderRegionMask(camera, cam_from_lidar, larger.mesh, larger.plane);
  const cv::Mat1b clipped =
      ClipMaskToCoverage(mask, rays, cam_from_lidar, region.plane, CoverageOfRegion(region));
  EXPECT_EQ(cv::countNonZero(clipped), cv::countNonZero(mask));
}

TEST(CommonVisibility, RoadMaskIsClippedBeyondTheLidarsRange) {
  // A road seen to the horizon in the image but by the lidar to 20 m only:
  // the mask keeps the road up to 1.05 x 20 m.
  const Camera camera = Camera::Pinhole(800, 600, 500, 500, 399.5, 299.5);
  const Rigid3d cam_from_lidar = CamFromLidarAtOrigin();
  const PixelRays rays(camera);
  auto road = [](double far) {
    TriangleMesh mesh;
    mesh.vertices = {{2, -8, -1.5}, {far, -8, -1.5}, {far, 8, -1.5}, {2, 8, -1.5}};
    mesh.faces = {{0, 1, 2}, {0, 2, 3}};
    return RegionFromMesh("road", mesh);
  };
  const LidarRegion to_horizon = road(500.0);
  const LidarRegion scanned = road(20.0);
  const cv::Mat1b mask =
      RenderRegionMask(camera, cam_from_lidar, to_horizon.mesh, to_horizon.plane);
  const cv::Mat1b clipped =
      ClipMaskToCoverage(mask, rays, cam_from_lidar, scanned.plane, CoverageOfRegion(scanned));
  // Every kept pixel's ray meets the road within 1.05 x the farthest vertex.
  const double far = 1.05 * Eigen::Vector3d(20, 8, -1.5).norm();
  int beyond = 0;
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x) {
      if (!clipped(y, x)) continue;
      const Eigen::Vector3d ray_lidar =
          cam_from_lidar.RotationMatrix().transpose() * rays.Ray(x, y);
      const double lambda = -1.5 / ray_lidar.z();
      if ((lambda * ray_lidar).norm() > far + 1e-6) ++beyond;
    }
  EXPECT_EQ(beyond, 0);
  EXPECT_LT(cv::countNonZero(clipped), cv::countNonZero(mask));
  // The near road is all kept.
  const LidarRegion near_part = road(15.0);
  const cv::Mat1b near_mask =
      RenderRegionMask(camera, cam_from_lidar, near_part.mesh, near_part.plane);
  cv::Mat1b lost;
  cv::bitwise_and(near_mask, ~clipped, lost);
  EXPECT_EQ(cv::countNonZero(lost), 0);
}

TEST(PixelRays, BlendedRaysMatchTheModelsRays) {
  // Strong distortion and a fisheye: every pixel's ray within 5e-5 rad
  // (0.025 px at these focal lengths) of the model's own unprojection.
  for (const Camera& camera :
       {Camera::Pinhole(641, 483, 500, 505, 320.2, 241.7, {-0.3, 0.12, 0.001, -0.002}),
        Camera::Fisheye(640, 480, 200, 200, 319.5, 239.5, {0.05, -0.01, 0.002, 0.0})}) {
    const PixelRays rays(camera);
    double worst = 0.0;
    int invalid = 0, wx = -1, wy = -1;
    for (int y = 0; y < camera.height; ++y)
      for (int x = 0; x < camera.width; ++x) {
        Eigen::Vector3d exact;
        if (!camera.Unproject(Eigen::Vector2d(x, y), &exact)) continue;
        if (!rays.Valid(x, y)) {
          ++invalid;
          continue;
        }
        const Eigen::Vector3d a = rays.Ray(x, y), b = exact.normalized();
        const double err = std::atan2(a.cross(b).norm(), a.dot(b));
        if (err > worst) {
          worst = err;
          wx = x;
          wy = y;
        }
      }
    EXPECT_LT(worst, 5e-5) << camera.ModelName() << " at " << wx << "," << wy;
    EXPECT_EQ(invalid, 0) << camera.ModelName();
  }
}

TEST(CommonVisibility, PointsOutsideTheImageOrBehindTheCameraAreNotSeen) {
  const Camera camera = Camera::Pinhole(800, 600, 500, 500, 399.5, 299.5);
  const Rigid3d cam_from_lidar = CamFromLidarAtOrigin();
  const std::vector<Eigen::Vector3d> points = {
      {10, 0, 0},     // straight ahead: seen
      {-10, 0, 0},    // behind
      {10, 20, 0},    // far left, outside the image
      {10, 0, -5.9},  // low, inside (v = 299.5 + 500 * 0.59 = 594.5)
      {10, 0, -6.1},  // just below the image
      {0, 0, 0},      // at the camera centre
  };
  const std::vector<int> seen = PointsSeenByCamera(points, camera, cam_from_lidar);
  EXPECT_EQ(seen, (std::vector<int>{0, 3}));
}

// A wall x = 10 m scanned by rings at elevations `rings_deg`, azimuths
// -10..10 deg every 0.5 deg, as a lidar region with its rings.
LidarRegion ScannedWall(const std::vector<double>& rings_deg) {
  std::vector<Eigen::Vector3d> points;
  std::vector<int> rings;
  for (size_t r = 0; r < rings_deg.size(); ++r)
    for (double a = -10.0; a <= 10.0 + 1e-9; a += 0.5) {
      const double e = DegToRad(rings_deg[r]), az = DegToRad(a);
      const Eigen::Vector3d d(std::cos(e) * std::cos(az), std::cos(e) * std::sin(az), std::sin(e));
      points.push_back(d * (10.0 / d.x()));
      rings.push_back(static_cast<int>(r));
    }
  MeshingOptions meshing;
  return MeshFromPoints("wall", points, rings, meshing);
}

// The sweep: the wall's rings, and one ring at `next_deg` whose returns, at
// the wall's azimuths, lie at `next_range` metres.
SweepByAzimuth SweepWithNextRing(const LidarRegion& wall, double next_deg, double next_range) {
  std::vector<Eigen::Vector3d> points = wall.points;
  for (double a = -10.0; a <= 10.0 + 1e-9; a += 0.5) {
    const double e = DegToRad(next_deg), az = DegToRad(a);
    points.push_back(next_range * Eigen::Vector3d(std::cos(e) * std::cos(az),
                                                  std::cos(e) * std::sin(az), std::sin(e)));
  }
  // Other azimuths: the same ring elsewhere, so that the sensor has it.
  for (double a = 100.0; a <= 200.0; a += 0.5) {
    const double e = DegToRad(next_deg), az = DegToRad(a);
    points.push_back(30.0 * Eigen::Vector3d(std::cos(e) * std::cos(az), std::cos(e) * std::sin(az),
                                            std::sin(e)));
  }
  return IndexSweepByAzimuth(points, 0.3);
}

TEST(CommonVisibility, SegmentPartsBeyondTheirMaskAreLeftOut) {
  // A wall 10 m ahead, points every 0.1 m over 4 m x 2 m; the mask shows its
  // upper 1 m only (a truck's panel above its bumper, in one plane).
  const Camera camera = Camera::Pinhole(800, 600, 500, 500, 399.5, 299.5);
  const Rigid3d cam_from_lidar = CamFromLidarAtOrigin();
  std::vector<Eigen::Vector3d> points;
  std::vector<int> all;
  for (double y = -2.0; y <= 2.0 + 1e-9; y += 0.1)
    for (double z = -1.0; z <= 1.0 + 1e-9; z += 0.1) {
      all.push_back(static_cast<int>(points.size()));
      points.emplace_back(10.0, y, z);
    }
  // Image rows of z = 1 m and z = 0 m: v = 299.5 - 500 z / 10.
  cv::Mat1b mask = cv::Mat1b::zeros(camera.height, camera.width);
  mask(cv::Rect(299, 249, 203, 51)).setTo(255);  // z in [0, 1] m, |y| <= 2 m
  const double tolerance = 10.0;                 // pixels, 0.2 m at 10 m
  const std::vector<int> kept =
      PointsNearMask(points, all, camera, cam_from_lidar, mask, tolerance);
  int wrongly_kept = 0, wrongly_dropped = 0;
  std::vector<bool> is_kept(points.size(), false);
  for (int i : kept) is_kept[i] = true;
  for (int i : all) {
    const double z = points[i].z();
    // Within the mask, or clearly less than the tolerance (0.2 m) below
    // it: kept; clearly more: left out.
    const bool near = z >= -0.15;
    const bool far = z <= -0.25;
    if (far && is_kept[i]) ++wrongly_kept;
    if (near && !is_kept[i]) ++wrongly_dropped;
  }
  EXPECT_EQ(wrongly_kept, 0);
  EXPECT_EQ(wrongly_dropped, 0);
  EXPECT_GT(kept.size(), all.size() / 2);
  EXPECT_LT(kept.size(), all.size());
  // With the pairing's image shift, 25 px down (0.5 m at 10 m), only the
  // points from z = 0.5 m up land on the mask.
  const std::vector<int> shifted =
      PointsNearMask(points, all, camera, cam_from_lidar, mask, 0.0, Eigen::Vector2d(0.0, 25.0));
  for (int i : shifted) EXPECT_GE(points[i].z(), 0.5 - 1e-6) << points[i].transpose();
  // An empty mask keeps nothing.
  EXPECT_TRUE(PointsNearMask(points, all, camera, cam_from_lidar,
                             cv::Mat1b::zeros(camera.height, camera.width), tolerance)
                  .empty());
}

TEST(CommonVisibility, CoverageEndsWhereTheNextRingWasBlocked) {
  const Camera camera = Camera::Pinhole(800, 600, 500, 500, 399.5, 299.5);
  const PixelRays rays(camera);
  const cv::Mat1b no_mask = cv::Mat1b::zeros(camera.height, camera.width);
  const LidarRegion wall = ScannedWall({-2.0, -1.0, 0.0, 1.0, 2.0});
  double lo = 1e300, hi = -1e300;
  for (const auto& v : wall.mesh.vertices) {
    const double e = std::atan2(v.z(), std::hypot(v.x(), v.y()));
    lo = std::min(lo, e);
    hi = std::max(hi, e);
  }
  // The ring below the wall's lowest hits something 5 m away, in front of
  // the wall (10 m): the wall went on hidden, so the coverage ends at the
  // mesh's lowest elevation; nothing was seen above the top ring (+4 deg,
  // looking up at the sky), so its top is the wall's own edge.
  {
    const SweepByAzimuth sweep = SweepWithNextRing(wall, -5.0, 5.0);
    LidarCoverage coverage;
    LimitCoverageToRegionRings(wall, no_mask, rays, CamFromLidarAtOrigin(), &coverage, 200, nullptr,
                               &sweep);
    EXPECT_NEAR(coverage.min_elevation, lo, 1e-12);
    EXPECT_GT(coverage.max_elevation, 1.0);
  }
  // The ring below hits 30 m away, behind the wall's plane: the wall ended
  // there, the lidar saw past it; no limit.
  {
    const SweepByAzimuth sweep = SweepWithNextRing(wall, -5.0, 30.0);
    LidarCoverage coverage;
    LimitCoverageToRegionRings(wall, no_mask, rays, CamFromLidarAtOrigin(), &coverage, 200, nullptr,
                               &sweep);
    EXPECT_LT(coverage.min_elevation, -1.0);
  }
  // The ring above (+5 deg, looking up) hits something 5 m away: hidden.
  {
    const SweepByAzimuth sweep = SweepWithNextRing(wall, 5.0, 5.0);
    LidarCoverage coverage;
    LimitCoverageToRegionRings(wall, no_mask, rays, CamFromLidarAtOrigin(), &coverage, 200, nullptr,
                               &sweep);
    EXPECT_NEAR(coverage.max_elevation, hi, 1e-12);
    EXPECT_LT(coverage.min_elevation, -1.0);
  }
}

TEST(CommonVisibility, CoverageEndsAtTheImageWhereTheSegmentGoesOn) {
  // The part of a wall inside the image (rings -2..2 deg) of a segment that
  // goes on to -4 deg outside it: the mask below the part's mesh has no lidar
  // counterpart in the pair, so the coverage ends at the mesh.
  const Camera camera = Camera::Pinhole(800, 600, 500, 500, 399.5, 299.5);
  const PixelRays rays(camera);
  const LidarRegion part = ScannedWall({-2.0, -1.0, 0.0, 1.0, 2.0});
  const LidarRegion whole = ScannedWall({-4.0, -3.0, -2.0, -1.0, 0.0, 1.0, 2.0});
  LidarCoverage coverage;
  LimitCoverageToRegionRings(part, cv::Mat1b::zeros(camera.height, camera.width), rays,
                             CamFromLidarAtOrigin(), &coverage, 200, &whole.points, nullptr);
  EXPECT_GT(coverage.min_elevation, DegToRad(-2.6));
  EXPECT_LT(coverage.min_elevation, DegToRad(-2.0));
  EXPECT_GT(coverage.max_elevation, 1.0);  // the top is the segment's own
}

TEST(CommonVisibility, MaskGoingOnPastTheLastRingIsClippedThere) {
  // The camera sees the wall from -8 deg; the lidar's lowest ring on it is
  // at -2 deg (rings 1 deg apart): more than a gap of mask below the mesh.
  const Camera camera = Camera::Pinhole(800, 600, 500, 500, 399.5, 299.5);
  const PixelRays rays(camera);
  const Rigid3d cam_from_lidar = CamFromLidarAtOrigin();
  const LidarRegion scanned = ScannedWall({-2.0, -1.0, 0.0, 1.0, 2.0});
  const LidarRegion seen_by_camera = Wall(10.0, 10.0, -8.0, 2.5);
  const cv::Mat1b mask =
      RenderRegionMask(camera, cam_from_lidar, seen_by_camera.mesh, seen_by_camera.plane);
  LidarCoverage coverage;
  LimitCoverageToRegionRings(scanned, mask, rays, cam_from_lidar, &coverage);
  EXPECT_GT(coverage.min_elevation, DegToRad(-2.6));
  EXPECT_LT(coverage.min_elevation, DegToRad(-2.0));
  // Within one gap (the mask ends at +2.5 deg, half a gap above the top
  // ring): the wall's own edge, not clipped.
  EXPECT_GT(coverage.max_elevation, 1.0);
}

TEST(CommonVisibility, HolesTheLidarCoversAreFilled) {
  // A road mask with three holes: a marking the lidar's plane covers (small,
  // filled), a car the lidar does not cover (stays), and a large covered
  // hole, more than 1 % of the mask (an occluder the footprint may cover
  // while the pose is off; stays).
  cv::Mat1b mask(400, 600, uchar(0));
  mask(cv::Rect(50, 50, 500, 300)).setTo(255);
  mask(cv::Rect(100, 100, 10, 40)).setTo(0);  // marking
  mask(cv::Rect(300, 100, 20, 20)).setTo(0);  // car
  mask(cv::Rect(400, 200, 60, 60)).setTo(0);  // large
  cv::Mat1b footprint(400, 600, uchar(0));
  footprint(cv::Rect(60, 60, 480, 280)).setTo(255);
  footprint(cv::Rect(295, 95, 30, 30)).setTo(0);  // the lidar saw no road under the car
  const cv::Mat1b filled = FillHolesCoveredBy(mask, footprint);
  EXPECT_EQ(filled(120, 105), 255);
  EXPECT_EQ(filled(110, 310), 0);
  EXPECT_EQ(filled(230, 430), 0);
  EXPECT_EQ(cv::countNonZero(filled) - cv::countNonZero(mask), 10 * 40);
  // With a larger allowance the large hole is filled too.
  const cv::Mat1b all = FillHolesCoveredBy(mask, footprint, 0.5, 0.1);
  EXPECT_EQ(all(230, 430), 255);
  EXPECT_EQ(all(110, 310), 0);
}

TEST(CommonVisibility, CoverageTestAgreesWithContains) {
  LidarCoverage c;
  c.min_elevation = DegToRad(-12.0);
  c.max_elevation = DegToRad(3.0);
  c.max_range = 40.0;
  const CoverageTest test(c);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  int disagreements = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), 0.3 * u(rng));
    if (test(p) != c.Contains(p)) ++disagreements;
  }
  EXPECT_EQ(disagreements, 0);
  EXPECT_TRUE(CoverageTest(LidarCoverage{})(Eigen::Vector3d(1e6, 0, -1e6)));
}

}  // namespace
}  // namespace regcal
