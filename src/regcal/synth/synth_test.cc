// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "regcal/core/error.h"
#include "regcal/core/rigid3.h"
#include "regcal/io/calibration_io.h"
#include "regcal/io/camera_io.h"
#include "regcal/io/cloud_io.h"
#include "regcal/io/mask_io.h"
#include "regcal/io/mesh_io.h"
#include "regcal/io/scene_io.h"
#include "regcal/moments/polynomial_moments.h"
#include "regcal/region/region_render.h"
#include "regcal/synth/synth_scene.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;

// A smaller image than the default keeps the tests fast; the geometry is
// the same up to scale.
SynthOptions SmallOptions(uint64_t seed) {
  SynthOptions o;
  o.width = 960;
  o.height = 600;
  o.seed = seed;
  return o;
}

double TwiceArea2d(const std::vector<Eigen::Vector2d>& p) {
  double s = 0.0;
  for (size_t i = 0; i < p.size(); ++i) {
    const auto& a = p[i];
    const auto& b = p[(i + 1) % p.size()];
    s += a.x() * b.y() - a.y() * b.x();
  }
  return s;
}

double TriangleTwiceArea(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                         const Eigen::Vector2d& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

// Checks that the faces tile the polygon: all counter-clockwise with positive
// area, areas summing to the polygon's.
void ExpectTiles(const std::vector<Eigen::Vector2d>& p, const std::vector<Eigen::Vector3i>& faces) {
  ASSERT_EQ(faces.size(), p.size() - 2);
  double sum = 0.0;
  for (const auto& f : faces) {
    const double a2 = TriangleTwiceArea(p[f[0]], p[f[1]], p[f[2]]);
    EXPECT_GT(a2, 0.0);
    sum += a2;
  }
  EXPECT_NEAR(sum, std::abs(TwiceArea2d(p)), 1e-12 * std::abs(TwiceArea2d(p)));
}

// Area centroid of a planar mesh.
Eigen::Vector3d MeshCentroid(const TriangleMesh& mesh) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  double area = 0.0;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d &a = mesh.vertices[f[0]], &b = mesh.vertices[f[1]],
                          &d = mesh.vertices[f[2]];
    const double w = 0.5 * (b - a).cross(d - a).norm();
    c += w * (a + b + d) / 3.0;
    area += w;
  }
  return c / area;
}

// Area of the convex hull of the mesh vertices, in the plane.
double HullArea(const SynthRegion& r) {
  const Eigen::Vector3d n = r.plane.normal;
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  std::vector<cv::Point2f> pts;
  for (const auto& x : r.mesh.vertices) pts.emplace_back(u.dot(x), v.dot(x));
  std::vector<cv::Point2f> hull;
  cv::convexHull(pts, hull);
  return std::abs(cv::contourArea(hull));
}

// Pixels of a mask with a 4-neighbour outside (inner boundary).
long long BoundaryPixels(const cv::Mat1b& mask) {
  cv::Mat1b eroded;
  cv::erode(mask, eroded, cv::getStructuringElement(cv::MORPH_CROSS, cv::Size(3, 3)));
  return cv::countNonZero(mask != eroded);
}

std::string TempFolder(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("regcal_synth_test_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(p);
  return p.string();
}

TEST(TriangulateSimplePolygon, ConvexAndNonConvexPolygonsAreTiled) {
  const std::vector<Eigen::Vector2d> square = {{0, 0}, {2, 0}, {2, 1}, {0, 1}};
  ExpectTiles(square, TriangulateSimplePolygon(square));
  const std::vector<Eigen::Vector2d> l_shape = {{0, 0}, {3, 0}, {3, 1}, {1, 1}, {1, 3}, {0, 3}};
  ExpectTiles(l_shape, TriangulateSimplePolygon(l_shape));
  std::vector<Eigen::Vector2d> star;
  for (int i = 0; i < 14; ++i) {
    const double r = (i % 2 == 0) ? 1.0 : 0.35, a = kPi * i / 7.0;
    star.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  ExpectTiles(star, TriangulateSimplePolygon(star));
  // Clockwise input: triangles still counter-clockwise.
  std::vector<Eigen::Vector2d> reversed(l_shape.rbegin(), l_shape.rend());
  ExpectTiles(reversed, TriangulateSimplePolygon(reversed));
}

TEST(TriangulateSimplePolygon, RefusesBadPolygons) {
  const std::vector<Eigen::Vector2d> bowtie = {{0, 0}, {1, 1}, {1, 0}, {0, 1}};
  EXPECT_THROW(TriangulateSimplePolygon(bowtie), Error);
  EXPECT_THROW(TriangulateSimplePolygon({{0, 0}, {1, 0}}), Error);
}

TEST(ApplyMaskNoise, ErosionAndDilationMoveTheOutlineByTheRadius) {
  cv::Mat1b disc(400, 400, uchar(0));
  cv::circle(disc, cv::Point(200, 200), 100, cv::Scalar(255), cv::FILLED);
  const double area = cv::countNonZero(disc);
  MaskNoiseOptions erode;
  erode.boundary_px = -3;
  const cv::Mat1b eroded = ApplyMaskNoise(disc, erode, 1);
  MaskNoiseOptions dilate;
  dilate.boundary_px = 3;
  const cv::Mat1b dilated = ApplyMaskNoise(disc, dilate, 1);
  EXPECT_EQ(cv::countNonZero(eroded & ~disc), 0);
  EXPECT_EQ(cv::countNonZero(disc & ~dilated), 0);
  // A disc of radius r shrinks / grows to radius r -+ 3: area change 2 pi r 3.
  const double change = 2.0 * kPi * 100.0 * 3.0;
  EXPECT_NEAR(area - cv::countNonZero(eroded), change, 0.05 * change);
  EXPECT_NEAR(cv::countNonZero(dilated) - area, change, 0.05 * change);
}

TEST(ApplyMaskNoise, FlipsTheRequestedShareOfBoundaryPixels) {
  cv::Mat1b disc(400, 400, uchar(0));
  cv::circle(disc, cv::Point(200, 200), 100, cv::Scalar(255), cv::FILLED);
  const long long area = cv::countNonZero(disc);
  for (double percent : {0.5, 2.0, 8.0}) {
    MaskNoiseOptions o;
    o.flip_percent = percent;
    const cv::Mat1b noisy = ApplyMaskNoise(disc, o, 7);
    const long long changed = cv::countNonZero(noisy != disc);
    EXPECT_EQ(changed, std::llround(percent / 100.0 * area)) << percent;
    // Changed pixels lie near the outline: within the band that holds twice
    // the flips (8 % of a disc of radius 100 needs a band of ~8 px).
    cv::Mat1f inside, outside;
    cv::distanceTransform(disc, inside, cv::DIST_L1, 3);
    cv::distanceTransform(~disc, outside, cv::DIST_L1, 3);
    float worst = 0.0f;
    for (int r = 0; r < disc.rows; ++r)
      for (int c = 0; c < disc.cols; ++c)
        if (noisy(r, c) != disc(r, c))
          worst = std::max(worst, std::max(inside(r, c), outside(r, c)));
    EXPECT_LE(worst, 2.0 * percent / 100.0 * area / (2.0 * 2.0 * kPi * 100.0) + 2.0) << percent;
    // Same seed, same noise; another seed, other pixels.
    EXPECT_EQ(cv::countNonZero(ApplyMaskNoise(disc, o, 7) != noisy), 0);
    EXPECT_GT(cv::countNonZero(ApplyMaskNoise(disc, o, 8) != noisy), 0);
  }
}

TEST(GenerateSynthScene, IsDeterministicForASeed) {
  SynthOptions o = SmallOptions(11);
  const SynthScene a = GenerateSynthScene(o);
  const SynthScene b = GenerateSynthScene(o);
  EXPECT_EQ(a.cam_from_lidar.ToMatrix4(), b.cam_from_lidar.ToMatrix4());
  EXPECT_EQ(a.initial_cam_from_lidar.ToMatrix4(), b.initial_cam_from_lidar.ToMatrix4());
  ASSERT_EQ(a.regions.size(), b.regions.size());
  for (size_t k = 0; k < a.regions.size(); ++k) {
    ASSERT_EQ(a.regions[k].mesh.vertices.size(), b.regions[k].mesh.vertices.size());
    for (size_t i = 0; i < a.regions[k].mesh.vertices.size(); ++i)
      EXPECT_EQ(a.regions[k].mesh.vertices[i], b.regions[k].mesh.vertices[i]);
    EXPECT_EQ(cv::countNonZero(a.regions[k].mask != b.regions[k].mask), 0);
  }
  o.seed = 12;
  const SynthScene c = GenerateSynthScene(o);
  EXPECT_GT(RotationErrorDeg(a.cam_from_lidar, c.cam_from_lidar), 1e-6);
  EXPECT_GT((a.regions[0].centre - c.regions[0].centre).norm(), 1e-6);
}

TEST(GenerateSynthScene, TruthIsTheNominalMountingWithinTheBounds) {
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    SynthOptions o = SmallOptions(seed);
    o.max_rig_rotation_deg = 4.0 + seed;
    o.max_rig_translation_m = 0.1 * seed;
    o.num_regions = 1;
    const SynthScene s = GenerateSynthScene(o);
    const Eigen::Matrix3d r = s.cam_from_lidar.RotationMatrix();
    auto angle_deg = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return RadToDeg(std::atan2(a.cross(b).norm(), a.dot(b)));
    };
    EXPECT_LE(angle_deg(r * Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()),
              o.max_rig_rotation_deg + 1e-9);
    EXPECT_LE(angle_deg(r * Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX()),
              o.max_rig_rotation_deg + 1e-9);
    EXPECT_LE(angle_deg(r * Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitY()),
              o.max_rig_rotation_deg + 1e-9);
    EXPECT_LE(s.cam_from_lidar.translation.norm(), o.max_rig_translation_m + 1e-12);
  }
  SynthOptions o = SmallOptions(3);
  o.max_rig_rotation_deg = 0.0;
  o.max_rig_translation_m = 0.0;
  const SynthScene s = GenerateSynthScene(o);
  Eigen::Matrix3d nominal;
  nominal << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  EXPECT_LT((s.cam_from_lidar.RotationMatrix() - nominal).norm(), 1e-12);
  EXPECT_EQ(s.cam_from_lidar.translation.norm(), 0.0);
}

TEST(GenerateSynthScene, InitialPoseIsExactlyTheRequestedDistanceFromTruth) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    SynthOptions o = SmallOptions(seed);
    o.num_regions = 1;
    o.initial_angle_deg = 2.5 * seed;
    o.initial_distance_m = 0.07 * seed;
    const SynthScene s = GenerateSynthScene(o);
    EXPECT_NEAR(RotationErrorDeg(s.initial_cam_from_lidar, s.cam_from_lidar), o.initial_angle_deg,
                1e-9);
    EXPECT_NEAR(TranslationError(s.initial_cam_from_lidar, s.cam_from_lidar), o.initial_distance_m,
                1e-9);
  }
}

TEST(GenerateSynthScene, RegionsRespectDistanceTiltShapeAndImageBounds) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    SynthOptions o = SmallOptions(seed);
    o.num_regions = 4;
    o.min_distance_m = 4.0;
    o.max_distance_m = 15.0;
    o.max_tilt_deg = 50.0;
    o.nonconvex_fraction = 0.5;
    const SynthScene s = GenerateSynthScene(o);
    ASSERT_EQ(s.regions.size(), 4u);
    int nonconvex = 0;
    for (size_t k = 0; k < s.regions.size(); ++k) {
      const SynthRegion& r = s.regions[k];
      EXPECT_EQ(r.name, "region" + std::to_string(k));
      // Vertices on the plane; the stored centre is the area centroid.
      for (const auto& v : r.mesh.vertices) EXPECT_NEAR(r.plane.SignedDistance(v), 0.0, 1e-9);
      EXPECT_NEAR(r.plane.normal.norm(), 1.0, 1e-12);
      const Eigen::Vector3d centroid = MeshCentroid(r.mesh);
      EXPECT_LT((centroid - r.centre).norm(), 1e-9);
      // Distance from the camera and tilt against the ray to the centre.
      const Eigen::Vector3d c_cam = s.cam_from_lidar * centroid;
      EXPECT_GE(c_cam.norm(), o.min_distance_m - 1e-9);
      EXPECT_LE(c_cam.norm(), o.max_distance_m + 1e-9);
      const Eigen::Vector3d n_cam = s.cam_from_lidar.rotation * r.plane.normal;
      const double cos_tilt = n_cam.dot(-c_cam.normalized());
      EXPECT_GT(cos_tilt, 0.0) << "normal must face the camera";
      EXPECT_LE(RadToDeg(std::acos(std::min(1.0, cos_tilt))), o.max_tilt_deg + 1e-9);
      // Faces counter-clockwise seen from the normal's side.
      for (const auto& f : r.mesh.faces) {
        const Eigen::Vector3d &a = r.mesh.vertices[f[0]], &b = r.mesh.vertices[f[1]],
                              &d = r.mesh.vertices[f[2]];
        EXPECT_GT((b - a).cross(d - a).dot(r.plane.normal), 0.0);
      }
      // Outline shape.
      const double area = r.mesh.Area(), hull = HullArea(r);
      if (r.convex) {
        EXPECT_NEAR(hull, area, 1e-6 * area);
        EXPECT_GE(r.outline.size(), 5u);
        EXPECT_LE(r.outline.size(), 9u);
      } else {
        EXPECT_GT(hull, 1.05 * area);
        ++nonconvex;
      }
      // Inside the image with the 2 % margin.
      for (const auto& v : r.outline) {
        Eigen::Vector2d uv;
        ASSERT_TRUE(s.camera.Project(s.cam_from_lidar * v, &uv));
        EXPECT_GE(uv.x(), 0.02 * s.camera.width - 1e-9);
        EXPECT_LE(uv.x(), 0.98 * s.camera.width - 1 + 1e-9);
        EXPECT_GE(uv.y(), 0.02 * s.camera.height - 1e-9);
        EXPECT_LE(uv.y(), 0.98 * s.camera.height - 1 + 1e-9);
      }
    }
    EXPECT_EQ(nonconvex, 2);
    // Planes pairwise more than 10 degrees apart.
    for (size_t i = 0; i < s.regions.size(); ++i)
      for (size_t j = i + 1; j < s.regions.size(); ++j) {
        const double c = std::abs(s.regions[i].plane.normal.dot(s.regions[j].plane.normal));
        EXPECT_GT(RadToDeg(std::acos(std::min(1.0, c))), 10.0);
      }
  }
}

TEST(GenerateSynthScene, FixedDistanceAndZeroTiltAreExact) {
  SynthOptions o = SmallOptions(41);
  o.num_regions = 3;
  o.min_distance_m = o.max_distance_m = 8.0;
  o.max_tilt_deg = 0.0;
  const SynthScene s = GenerateSynthScene(o);
  for (const SynthRegion& r : s.regions) {
    const Eigen::Vector3d c_cam = s.cam_from_lidar * MeshCentroid(r.mesh);
    EXPECT_NEAR(c_cam.norm(), 8.0, 1e-9);
    const Eigen::Vector3d n_cam = s.cam_from_lidar.rotation * r.plane.normal;
    EXPECT_NEAR(n_cam.dot(-c_cam.normalized()), 1.0, 1e-12);
  }
}

TEST(GenerateSynthScene, MasksAreExactUnoccludedAndMatchTheProjectedArea) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    SynthOptions o = SmallOptions(seed);
    o.num_regions = 3;
    const SynthScene s = GenerateSynthScene(o);
    cv::Mat1b any(s.camera.height, s.camera.width, uchar(0));
    for (const SynthRegion& r : s.regions) {
      ASSERT_EQ(r.mask.rows, s.camera.height);
      ASSERT_EQ(r.mask.cols, s.camera.width);
      const long long pixels = cv::countNonZero(r.mask);
      EXPECT_GT(pixels, 0);
      // Disjoint.
      EXPECT_EQ(cv::countNonZero(any & r.mask), 0);
      any |= r.mask;
      // Nothing occludes it: the region rendered alone is the same mask.
      const cv::Mat1b alone = RenderRegionMask(s.camera, s.cam_from_lidar, r.mesh, r.plane);
      EXPECT_EQ(cv::countNonZero(alone != r.mask), 0);
      // Area of the projected triangles (pinhole without distortion: a
      // triangle projects to the triangle of its projected vertices).
      double area = 0.0;
      for (const auto& f : r.mesh.faces) {
        Eigen::Vector2d p[3];
        for (int i = 0; i < 3; ++i)
          ASSERT_TRUE(s.camera.Project(s.cam_from_lidar * r.mesh.vertices[f[i]], &p[i]));
        double m[16];
        TriangleMoments(p[0].data(), p[1].data(), p[2].data(), m);
        area += m[MomentIndex(0, 0)];
      }
      EXPECT_NEAR(static_cast<double>(pixels), area, static_cast<double>(BoundaryPixels(r.mask)));
      EXPECT_NEAR(static_cast<double>(pixels), area, 0.01 * area);
    }
  }
}

TEST(GenerateSynthScene, DefaultAndDistortedCameras) {
  SynthOptions o;
  o.seed = 5;
  const SynthScene s = GenerateSynthScene(o);
  EXPECT_EQ(s.camera.width, 1920);
  EXPECT_EQ(s.camera.height, 1200);
  EXPECT_FALSE(s.camera.HasDistortion());
  EXPECT_NEAR(s.camera.params[0], 2150.4, 1e-9);
  ASSERT_EQ(s.regions.size(), 3u);

  o.camera = "pinhole-distorted";
  const SynthScene d = GenerateSynthScene(o);
  ASSERT_TRUE(d.camera.HasDistortion());
  const std::vector<double> k = d.camera.OpenCvDistortion();
  EXPECT_EQ(k[0], -0.12);
  EXPECT_EQ(k[1], 0.16);
  EXPECT_EQ(k[2], 0.0007);
  EXPECT_EQ(k[3], 0.0014);
  ASSERT_EQ(d.regions.size(), 3u);
  for (const SynthRegion& r : d.regions) {
    EXPECT_GT(cv::countNonZero(r.mask), 0);
    EXPECT_EQ(
        cv::countNonZero(RenderRegionMask(d.camera, d.cam_from_lidar, r.mesh, r.plane) != r.mask),
        0);
  }
  EXPECT_EQ(d.image.rows, 1200);
  EXPECT_EQ(d.image.cols, 1920);
}

TEST(GenerateSynthScene, MaskNoiseChangesOnlyTheMasks) {
  SynthOptions o = SmallOptions(21);
  const SynthScene clean = GenerateSynthScene(o);
  o.mask_noise.boundary_px = -2;
  const SynthScene eroded = GenerateSynthScene(o);
  o.mask_noise.boundary_px = 0;
  o.mask_noise.flip_percent = 3.0;
  const SynthScene flipped = GenerateSynthScene(o);
  ASSERT_EQ(clean.regions.size(), eroded.regions.size());
  for (size_t k = 0; k < clean.regions.size(); ++k) {
    const cv::Mat1b& m = clean.regions[k].mask;
    EXPECT_EQ(cv::countNonZero(clean.labels != eroded.labels), 0);
    const cv::Mat1b& e = eroded.regions[k].mask;
    EXPECT_LT(cv::countNonZero(e), cv::countNonZero(m));
    EXPECT_EQ(cv::countNonZero(e & ~m), 0);
    const long long changed = cv::countNonZero(flipped.regions[k].mask != m);
    const double expected = 0.03 * cv::countNonZero(m);
    EXPECT_NEAR(changed, expected, 0.01 * expected + 1.0);
  }
}

TEST(GenerateSynthScene, ScanPointsLieOnTheirRegions) {
  for (uint64_t seed = 1; seed <= 2; ++seed) {
    SynthOptions o = SmallOptions(seed);
    o.scan = true;
    o.num_regions = 3;
    o.lidar.range_noise_m = 0.02;
    const SynthScene s = GenerateSynthScene(o);
    ASSERT_TRUE(s.scan);
    const PointCloud& c = s.cloud;
    ASSERT_GT(c.size(), 0u);
    ASSERT_EQ(c.ring.size(), c.size());
    ASSERT_EQ(c.label.size(), c.size());
    ASSERT_EQ(c.intensity.size(), c.size());
    const double sigma = o.lidar.range_noise_m;
    const double el_step =
        (o.lidar.max_elevation_deg - o.lidar.min_elevation_deg) / (o.lidar.rings - 1);
    std::vector<int> hits(s.regions.size() + 1, 0);
    std::vector<double> sum_sq(s.regions.size(), 0.0);
    for (size_t i = 0; i < c.size(); ++i) {
      ASSERT_GE(c.ring[i], 0);
      ASSERT_LT(c.ring[i], o.lidar.rings);
      ASSERT_GE(c.label[i], 0);
      ASSERT_LE(c.label[i], static_cast<int>(s.regions.size()));
      ++hits[c.label[i]];
      const Eigen::Vector3d& x = c.xyz[i];
      // The point lies on its ring's cone (noise is along the ray).
      const double el = RadToDeg(std::atan2(x.z(), std::hypot(x.x(), x.y())));
      EXPECT_NEAR(el, o.lidar.min_elevation_deg + c.ring[i] * el_step, 1e-9);
      if (c.label[i] == 0) {
        EXPECT_NEAR(x.z(), o.lidar.ground_z_m, 4.0 * sigma + 1e-9);
        continue;
      }
      const SynthRegion& r = s.regions[c.label[i] - 1];
      EXPECT_LE(std::abs(r.plane.SignedDistance(x)), 4.0 * sigma + 1e-9);
      // Range error along the ray.
      const Eigen::Vector3d d = x.normalized();
      const double lambda = r.plane.offset / r.plane.normal.dot(d);
      sum_sq[c.label[i] - 1] += (x.norm() - lambda) * (x.norm() - lambda);
    }
    for (size_t k = 0; k < s.regions.size(); ++k) {
      EXPECT_GE(hits[k + 1], o.lidar.min_region_hits);
      const double rms = std::sqrt(sum_sq[k] / hits[k + 1]);
      EXPECT_NEAR(rms, sigma, 0.25 * sigma) << "region " << k << " with " << hits[k + 1];
      // Inside the vertical field of view with one ring of margin.
      for (const auto& v : s.regions[k].outline) {
        const double el = RadToDeg(std::atan2(v.z(), std::hypot(v.x(), v.y())));
        EXPECT_GE(el, o.lidar.min_elevation_deg + el_step - 1e-9);
        EXPECT_LE(el, o.lidar.max_elevation_deg - el_step + 1e-9);
      }
    }
    EXPECT_GT(hits[0], 0) << "ground points";
  }
}

TEST(GenerateSynthScene, ScanRaysHitOneRegionOnly) {
  SynthOptions o = SmallOptions(3);
  o.scan = true;
  o.num_regions = 4;
  const SynthScene s = GenerateSynthScene(o);
  std::vector<PlanarMeshLocator> locators;
  for (const SynthRegion& r : s.regions) locators.emplace_back(r.mesh, r.plane);
  int checked = 0;
  for (size_t i = 0; i < s.cloud.size(); ++i) {
    if (s.cloud.label[i] == 0) continue;
    const Eigen::Vector3d d = s.cloud.xyz[i].normalized();
    for (size_t k = 0; k < locators.size(); ++k) {
      const bool own = static_cast<int>(k) + 1 == s.cloud.label[i];
      EXPECT_EQ(locators[k].IntersectRayFromOrigin(d) > 0.0, own) << "point " << i;
    }
    ++checked;
  }
  EXPECT_GT(checked, 4 * o.lidar.min_region_hits - 1);
}

TEST(GenerateSynthScene, OverlappingRegionsStayMostlyVisible) {
  SynthOptions o = SmallOptions(8);
  o.num_regions = 8;
  o.allow_overlap = true;
  const SynthScene s = GenerateSynthScene(o);
  ASSERT_EQ(s.regions.size(), 8u);
  long long occluded = 0;
  for (const SynthRegion& r : s.regions) {
    const cv::Mat1b alone = RenderRegionMask(s.camera, s.cam_from_lidar, r.mesh, r.plane);
    EXPECT_EQ(cv::countNonZero(r.mask & ~alone), 0);
    EXPECT_GE(cv::countNonZero(r.mask),
              0.25 * cv::countNonZero(alone) - 0.01 * cv::countNonZero(alone));
    occluded += cv::countNonZero(alone) - cv::countNonZero(r.mask);
  }
  // Labels are the nearest region: a pixel hidden from one region belongs to
  // another.
  cv::Mat1b any(s.camera.height, s.camera.width, uchar(0));
  for (const SynthRegion& r : s.regions) any |= r.mask;
  for (const SynthRegion& r : s.regions) {
    const cv::Mat1b alone = RenderRegionMask(s.camera, s.cam_from_lidar, r.mesh, r.plane);
    EXPECT_EQ(cv::countNonZero(alone & ~any), 0);
  }
  // With this seed the regions do overlap (the option has an effect).
  EXPECT_GT(occluded, 1000);
}

TEST(GenerateSynthScene, TakesACameraFile) {
  const std::string folder = TempFolder("camera");
  fs::create_directories(folder);
  const std::string path = folder + "/cam.json";
  WriteCameraJson(path,
                  Camera::Pinhole(800, 640, 700.0, 705.0, 398.0, 322.0, {-0.05, 0.01, 0.0, 0.0}));
  SynthOptions o = SmallOptions(4);
  o.camera = path;
  const SynthScene s = GenerateSynthScene(o);
  EXPECT_EQ(s.camera.width, 800);
  EXPECT_EQ(s.camera.height, 640);
  EXPECT_NEAR(s.camera.params[1], 705.0, 1e-12);
  ASSERT_EQ(s.regions.size(), 3u);
  for (const SynthRegion& r : s.regions) {
    EXPECT_EQ(r.mask.cols, 800);
    EXPECT_GT(cv::countNonZero(r.mask), 0);
  }
  fs::remove_all(folder);
}

TEST(GenerateSynthScene, RefusesImpossibleRequests) {
  SynthOptions o = SmallOptions(1);
  o.num_regions = 0;
  EXPECT_THROW(GenerateSynthScene(o), Error);
  o = SmallOptions(1);
  o.min_distance_m = 5.0;
  o.max_distance_m = 4.0;
  EXPECT_THROW(GenerateSynthScene(o), Error);
  // A lidar looking only upwards never sees what the camera sees.
  o = SmallOptions(1);
  o.scan = true;
  o.lidar.min_elevation_deg = 50.0;
  o.lidar.max_elevation_deg = 80.0;
  try {
    GenerateSynthScene(o);
    ADD_FAILURE() << "expected regcal::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("vertical field of view"), std::string::npos) << e.what();
  }
}

void ExpectSameMask(const cv::Mat1b& a, const cv::Mat1b& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(cv::countNonZero(a != b), 0);
}

TEST(WriteSynthScene, ExactSceneReadsBack) {
  SynthOptions o = SmallOptions(31);
  const SynthScene s = GenerateSynthScene(o);
  const std::string folder = TempFolder("exact");
  WriteSynthScene(s, folder);
  for (const char* f : {"scene.yaml", "camera.json", "truth.json", "image.png"})
    EXPECT_TRUE(fs::exists(fs::path(folder) / f)) << f;
  const SceneFile file = ReadSceneYaml((fs::path(folder) / "scene.yaml").string());
  const Camera camera = ReadCamera(file.camera);
  EXPECT_EQ(camera.width, s.camera.width);
  EXPECT_EQ(camera.height, s.camera.height);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(camera.params[i], s.camera.params[i], 1e-9);
  ASSERT_TRUE(file.initial_cam_from_lidar.has_value());
  EXPECT_LT(RotationErrorDeg(*file.initial_cam_from_lidar, s.initial_cam_from_lidar), 1e-6);
  EXPECT_LT(TranslationError(*file.initial_cam_from_lidar, s.initial_cam_from_lidar), 1e-9);
  const Rigid3d truth = ReadCamFromLidar((fs::path(folder) / "truth.json").string());
  EXPECT_LT(RotationErrorDeg(truth, s.cam_from_lidar), 1e-6);
  EXPECT_LT(TranslationError(truth, s.cam_from_lidar), 1e-9);
  ASSERT_EQ(file.frames.size(), 1u);
  const SceneFrameEntry& frame = file.frames[0];
  EXPECT_TRUE(frame.cloud.empty());
  ASSERT_FALSE(frame.image.empty());
  const cv::Mat image = cv::imread(frame.image, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(cv::norm(image, s.image, cv::NORM_INF), 0.0);
  ASSERT_EQ(frame.regions.size(), s.regions.size());
  for (size_t k = 0; k < s.regions.size(); ++k) {
    const SceneRegionEntry& e = frame.regions[k];
    EXPECT_EQ(e.name, s.regions[k].name);
    EXPECT_EQ(e.lidar_label, 0);
    ExpectSameMask(ReadMask(e.mask, camera.width, camera.height), s.regions[k].mask);
    const TriangleMesh mesh = ReadPlyMesh(e.lidar);
    ASSERT_EQ(mesh.vertices.size(), s.regions[k].mesh.vertices.size());
    ASSERT_EQ(mesh.faces.size(), s.regions[k].mesh.faces.size());
    for (size_t i = 0; i < mesh.vertices.size(); ++i)
      EXPECT_LT((mesh.vertices[i] - s.regions[k].mesh.vertices[i]).norm(), 1e-5);
    for (size_t i = 0; i < mesh.faces.size(); ++i)
      EXPECT_EQ(mesh.faces[i], s.regions[k].mesh.faces[i]);
  }
  fs::remove_all(folder);
}

TEST(WriteSynthScene, ScanSceneReadsBack) {
  SynthOptions o = SmallOptions(32);
  o.scan = true;
  o.num_regions = 2;
  const SynthScene s = GenerateSynthScene(o);
  const std::string folder = TempFolder("scan") + "/nested";
  WriteSynthScene(s, folder);
  const SceneFile file = ReadSceneYaml((fs::path(folder) / "scene.yaml").string());
  ASSERT_EQ(file.frames.size(), 1u);
  const SceneFrameEntry& frame = file.frames[0];
  ASSERT_FALSE(frame.cloud.empty());
  const PointCloud cloud = ReadPointCloud(frame.cloud);
  ASSERT_EQ(cloud.size(), s.cloud.size());
  ASSERT_EQ(cloud.label.size(), s.cloud.size());
  ASSERT_EQ(cloud.ring.size(), s.cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    ASSERT_LT((cloud.xyz[i] - s.cloud.xyz[i]).norm(), 1e-5);
    ASSERT_EQ(cloud.label[i], s.cloud.label[i]);
    ASSERT_EQ(cloud.ring[i], s.cloud.ring[i]);
  }
  ASSERT_EQ(frame.regions.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(frame.regions[k].lidar_label, static_cast<int>(k) + 1);
    EXPECT_TRUE(frame.regions[k].lidar.empty());
    ExpectSameMask(ReadMask(frame.regions[k].mask, s.camera.width, s.camera.height),
                   s.regions[k].mask);
  }
  fs::remove_all(fs::path(folder).parent_path());
}

}  // namespace
}  // namespace regcal
