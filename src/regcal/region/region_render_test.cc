// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/region/region_render.h"

#include <cmath>

#include <gtest/gtest.h>

#include "regcal/core/error.h"
#include "regcal/region/lidar_region.h"

namespace regcal {
namespace {

// Rectangle [x0, x1] x [y0, y1] in the plane Z = z of the camera frame, as
// a two-triangle region in the lidar frame.
LidarRegion Rectangle(const std::string& name, double x0, double x1, double y0, double y1, double z,
                      const Rigid3d& lidar_from_cam) {
  TriangleMesh mesh;
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(x0, y0, z), Eigen::Vector3d(x1, y0, z),
                                   Eigen::Vector3d(x1, y1, z), Eigen::Vector3d(x0, y1, z)}) {
    mesh.vertices.push_back(lidar_from_cam * p);
  }
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  return RegionFromMesh(name, mesh);
}

// Number of integers k with a <= k <= b (a, b not integers here).
int IntegersIn(double a, double b) {
  return static_cast<int>(std::floor(b)) - static_cast<int>(std::ceil(a)) + 1;
}

// Pixel centres (u, v) inside the image of the rectangle above, for a
// pinhole camera without distortion: u in [cx + fx x0/z, cx + fx x1/z], ...
int ExpectedPixels(const Camera& camera, double x0, double x1, double y0, double y1, double z) {
  const double fx = camera.params[0], fy = camera.params[1];
  const double cx = camera.params[2], cy = camera.params[3];
  return IntegersIn(cx + fx * x0 / z, cx + fx * x1 / z) *
         IntegersIn(cy + fy * y0 / z, cy + fy * y1 / z);
}

int Count(const cv::Mat& labels, int label) { return cv::countNonZero(labels == label); }

// Lidar frame x forward, y left, z up; camera x right, y down, z forward.
Rigid3d TypicalCamFromLidar() {
  Eigen::Matrix3d r;
  r << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  return Rigid3d(Eigen::Matrix3d(RotationFromVector(Eigen::Vector3d(0.02, -0.03, 0.01)) * r),
                 Eigen::Vector3d(0.1, -0.2, 0.3));
}

TEST(RenderRegionMask, PixelCountMatchesTheProjectedRectangle) {
  const Camera camera = Camera::Pinhole(640, 480, 500, 510, 319.3, 241.7);
  const double x0 = -0.731, x1 = 1.213, y0 = -0.412, y1 = 0.571, z = 5.0;
  const int expected = ExpectedPixels(camera, x0, x1, y0, y1, z);
  for (const Rigid3d& cam_from_lidar : {Rigid3d(), TypicalCamFromLidar()}) {
    const LidarRegion region = Rectangle("r", x0, x1, y0, y1, z, cam_from_lidar.Inverse());
    const cv::Mat1b mask = RenderRegionMask(camera, cam_from_lidar, region.mesh, region.plane);
    ASSERT_EQ(mask.rows, 480);
    ASSERT_EQ(mask.cols, 640);
    EXPECT_EQ(cv::countNonZero(mask == 255), cv::countNonZero(mask));
    // Exact: no pixel centre lies on the outline, so only a wrong ray or a
    // wrong inside test can change the count (the outline crosses ~600 pixels).
    EXPECT_EQ(cv::countNonZero(mask), expected);
    // The top-left pixel inside.
    const int u = static_cast<int>(std::ceil(319.3 + 500 * x0 / z));
    const int v = static_cast<int>(std::ceil(241.7 + 510 * y0 / z));
    EXPECT_EQ(mask(v, u), 255);
    EXPECT_EQ(mask(v - 1, u), 0);
    EXPECT_EQ(mask(v, u - 1), 0);
  }
}

TEST(RenderRegionLabels, NearerRegionWins) {
  const Camera camera = Camera::Pinhole(640, 480, 500, 500, 320.2, 240.6);
  const Rigid3d cam_from_lidar = TypicalCamFromLidar();
  const Rigid3d lidar_from_cam = cam_from_lidar.Inverse();
  // Near: 5 m, [-0.5, 0.5]^2. Far: 8 m, [0, 1.6] x [0, 1.2]; in the image
  // the far one spans [0, 100] x [0, 75] pixels from the centre, the near
  // one [-50, 50]^2, so they overlap in [0, 50] x [0, 50].
  const LidarRegion near_region = Rectangle("near", -0.5, 0.5, -0.5, 0.5, 5.0, lidar_from_cam);
  const LidarRegion far_region = Rectangle("far", 0.0, 1.6, 0.0, 1.2, 8.0, lidar_from_cam);
  const int near_pixels = ExpectedPixels(camera, -0.5, 0.5, -0.5, 0.5, 5.0);
  const int far_pixels = ExpectedPixels(camera, 0.0, 1.6, 0.0, 1.2, 8.0);
  const int overlap = ExpectedPixels(camera, 0.0, 0.5, 0.0, 0.5, 5.0);
  for (bool near_first : {true, false}) {
    std::vector<const TriangleMesh*> meshes = {&near_region.mesh, &far_region.mesh};
    std::vector<Plane> planes = {near_region.plane, far_region.plane};
    if (!near_first) {
      std::swap(meshes[0], meshes[1]);
      std::swap(planes[0], planes[1]);
    }
    const cv::Mat labels = RenderRegionLabels(camera, cam_from_lidar, meshes, planes);
    ASSERT_EQ(labels.type(), CV_32S);
    const int near_label = near_first ? 1 : 2, far_label = near_first ? 2 : 1;
    EXPECT_EQ(Count(labels, near_label), near_pixels);
    EXPECT_EQ(Count(labels, far_label), far_pixels - overlap);
    // Centre of the overlap, and a pixel of the far region alone.
    EXPECT_EQ(labels.at<int>(265, 345), near_label);
    EXPECT_EQ(labels.at<int>(300, 400), far_label);
    EXPECT_EQ(labels.at<int>(10, 10), 0);
  }
}

// A fisheye lens bends the images of straight edges: the pixel box a
// region is restricted to must still hold all of it. Reference: every pixel
// of the image tested, without a box.
TEST(RenderRegionLabels, CurvedEdgesUnderFisheyeAreNotClipped) {
  const Camera camera = Camera::Fisheye(400, 300, 130, 130, 200.3, 150.2, {0.05, -0.01, 0.002, 0});
  const Rigid3d cam_from_lidar = TypicalCamFromLidar();
  // A large two-triangle rectangle close to the camera, seen at wide angles.
  const LidarRegion region =
      Rectangle("big", -1.2, 2.5, -0.9, 1.4, 1.1, cam_from_lidar.Inverse());
  const cv::Mat1b mask = RenderRegionMask(camera, cam_from_lidar, region.mesh, region.plane);
  const PlanarMeshLocator locator(region.mesh, region.plane);
  const Eigen::Matrix3d lidar_from_cam_rotation = cam_from_lidar.RotationMatrix().transpose();
  const Eigen::Vector3d centre = cam_from_lidar.TargetOriginInSource();
  int reference = 0, mismatches = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      Eigen::Vector3d ray;
      const bool hit = camera.Unproject(Eigen::Vector2d(u, v), &ray) &&
                       locator.IntersectRay(centre, lidar_from_cam_rotation * ray) > 0.0;
      reference += hit;
      mismatches += hit != (mask(v, u) == 255);
    }
  }
  EXPECT_GT(reference, 5000);
  EXPECT_EQ(mismatches, 0);
}

TEST(RenderRegionLabels, BehindTheCameraIsNotSeen) {
  const Camera camera = Camera::Pinhole(320, 240, 300, 300, 160.1, 120.2);
  const LidarRegion behind = Rectangle("behind", -1, 1, -1, 1, -5.0, Rigid3d());
  const cv::Mat1b mask = RenderRegionMask(camera, Rigid3d(), behind.mesh, behind.plane);
  EXPECT_EQ(cv::countNonZero(mask), 0);
}

// (Its speed is measured in bench/, not here.)
TEST(RenderRegionLabels, FullHdDistortedFrameLabelsEveryWall) {
  const Camera camera =
      Camera::Pinhole(1920, 1200, 1000, 1000, 959.5, 599.5, {-0.1, 0.02, 0.001, -0.0005});
  const Rigid3d cam_from_lidar = TypicalCamFromLidar();
  const Rigid3d lidar_from_cam = cam_from_lidar.Inverse();
  // Four walls from dense point grids, covering most of the image.
  std::vector<LidarRegion> regions;
  for (int k = 0; k < 4; ++k) {
    const double x0 = -4.5 + 2.3 * k, z = 6.0 + k;
    std::vector<Eigen::Vector3d> points;
    for (double x = x0; x < x0 + 2.2; x += 0.04) {
      for (double y = -3.0; y < 3.0; y += 0.04)
        points.push_back(lidar_from_cam * Eigen::Vector3d(x, y, z));
    }
    MeshingOptions options;
    options.correct_outline = false;
    regions.push_back(MeshFromPoints("wall" + std::to_string(k), points, {}, options));
  }
  std::vector<const TriangleMesh*> meshes;
  std::vector<Plane> planes;
  for (const LidarRegion& r : regions) {
    meshes.push_back(&r.mesh);
    planes.push_back(r.plane);
  }
  const cv::Mat labels = RenderRegionLabels(camera, cam_from_lidar, meshes, planes);
  EXPECT_GT(cv::countNonZero(labels), 1920 * 1200 / 4);
  for (int k = 1; k <= 4; ++k) EXPECT_GT(Count(labels, k), 0);
}

// A 4 x 4 square with a 2 x 2 hole in the plane z = 2 (normal -z, toward the
// origin).
TriangleMesh HoledSquare() {
  TriangleMesh mesh;
  mesh.vertices = {{-2, -2, 2}, {2, -2, 2}, {2, 2, 2}, {-2, 2, 2},
                   {-1, -1, 2}, {1, -1, 2}, {1, 1, 2}, {-1, 1, 2}};
  mesh.faces = {{0, 5, 1}, {0, 4, 5}, {1, 6, 2}, {1, 5, 6},
                {2, 7, 3}, {2, 6, 7}, {3, 4, 0}, {3, 7, 4}};
  return mesh;
}

TEST(PlanarMeshLocator, RayIntersections) {
  Plane plane;
  plane.normal = Eigen::Vector3d(0, 0, -1);
  plane.offset = -2.0;
  const PlanarMeshLocator locator(HoledSquare(), plane);
  // Along dir the plane z = 2 is met at lambda = 2 / dir_z.
  EXPECT_NEAR(locator.IntersectRayFromOrigin(Eigen::Vector3d(1.5, -1.7, 2.0)), 1.0, 1e-12);
  EXPECT_NEAR(locator.IntersectRayFromOrigin(Eigen::Vector3d(0.75, 0.8, 1.0)), 2.0, 1e-12);
  EXPECT_LT(locator.IntersectRayFromOrigin(Eigen::Vector3d(0.2, 0.3, 2.0)), 0.0);   // hole
  EXPECT_LT(locator.IntersectRayFromOrigin(Eigen::Vector3d(2.5, 0.0, 2.0)), 0.0);   // outside
  EXPECT_LT(locator.IntersectRayFromOrigin(Eigen::Vector3d(1.5, 1.5, -2.0)), 0.0);  // behind
  EXPECT_LT(locator.IntersectRayFromOrigin(Eigen::Vector3d(1.0, 0.0, 0.0)), 0.0);   // parallel
  // From (1.5, 0, 5) straight down: meets z = 2 after 3 units.
  EXPECT_NEAR(locator.IntersectRay(Eigen::Vector3d(1.5, 0, 5), Eigen::Vector3d(0, 0, -1)), 3.0,
              1e-12);
  EXPECT_LT(locator.IntersectRay(Eigen::Vector3d(0.5, 0, 5), Eigen::Vector3d(0, 0, -1)), 0.0);
  // Plane coordinates of the frame regcal uses everywhere.
  const PlaneFrame frame(plane);
  EXPECT_TRUE(locator.ContainsPlanePoint(frame.ToPlane(Eigen::Vector3d(-1.5, 1.9, 2))));
  EXPECT_FALSE(locator.ContainsPlanePoint(frame.ToPlane(Eigen::Vector3d(-0.9, 0.9, 2))));
  // On a shared edge and on the outline: inside.
  EXPECT_TRUE(locator.ContainsPlanePoint(frame.ToPlane(Eigen::Vector3d(1.5, -1.5, 2))));
  EXPECT_TRUE(locator.ContainsPlanePoint(frame.ToPlane(Eigen::Vector3d(2.0, 0.3, 2))));
}

TEST(PlanarMeshLocator, ManyTrianglesAgreeWithBruteForce) {
  const double h = 0.05;
  std::vector<Eigen::Vector3d> points;
  for (double y = -1; y < 1; y += h) {
    for (double z = -1; z < 1; z += h) {
      if (y * y + z * z < 1.0 && (y - 0.3) * (y - 0.3) + z * z > 0.09) {
        points.emplace_back(7.0 + 0.3 * y, y, z);
      }
    }
  }
  MeshingOptions options;
  options.correct_outline = false;
  const LidarRegion region = MeshFromPoints("disc", points, {}, options);
  const PlanarMeshLocator locator(region.mesh, region.plane);
  const PlaneFrame frame(region.plane);
  int disagreements = 0, inside = 0;
  for (double y = -1.1; y < 1.1; y += 0.0137) {
    for (double z = -1.1; z < 1.1; z += 0.0131) {
      const Eigen::Vector2d uv = frame.ToPlane(Eigen::Vector3d(7.0 + 0.3 * y, y, z));
      bool brute = false;
      for (const Eigen::Vector3i& f : region.mesh.faces) {
        Eigen::Vector2d t[3];
        for (int k = 0; k < 3; ++k) t[k] = frame.ToPlane(region.mesh.vertices[f[k]]);
        double w[3];
        for (int e = 0; e < 3; ++e) {
          const Eigen::Vector2d a = t[(e + 1) % 3] - t[e], b = uv - t[e];
          w[e] = a.x() * b.y() - a.y() * b.x();
        }
        brute = brute || (w[0] >= 0 && w[1] >= 0 && w[2] >= 0);
      }
      inside += brute;
      disagreements += brute != locator.ContainsPlanePoint(uv);
    }
  }
  EXPECT_GT(inside, 1000);
  EXPECT_EQ(disagreements, 0);
}

}  // namespace
}  // namespace regcal
