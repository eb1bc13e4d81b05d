// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/scene_loader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "regcal/io/camera_io.h"
#include "regcal/io/cloud_io.h"
#include "regcal/io/io_test_util.h"
#include "regcal/io/mask_io.h"
#include "regcal/io/mesh_io.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;
using test::ErrorMessage;
using test::TempDir;
using test::WriteFile;

constexpr int kWidth = 200, kHeight = 150;

// A spinning-lidar scan (x forward, z up; rings every degree from -7 to
// `top_ring_deg`, 0.2 degrees along a ring) of a wall x = 5 m, |y| < 1,
// |z| < 0.4 (label 3), and of the ground z = -1.5 (label 0) where the beams
// miss the wall.
PointCloud MakeScan(int top_ring_deg = 7) {
  PointCloud cloud;
  for (int ring = 0; ring <= top_ring_deg + 7; ++ring) {
    const double elevation = DegToRad(-7.0 + ring);
    for (double azimuth_deg = -30; azimuth_deg <= 30; azimuth_deg += 0.2) {
      const double azimuth = DegToRad(azimuth_deg);
      const Eigen::Vector3d d(std::cos(elevation) * std::cos(azimuth),
                              std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
      const double to_wall = 5.0 / d.x();
      const Eigen::Vector3d on_wall = to_wall * d;
      int label = -1;
      Eigen::Vector3d p;
      if (std::abs(on_wall.y()) < 1.0 && std::abs(on_wall.z()) < 0.4) {
        p = on_wall;
        label = 3;
      } else if (d.z() < 0) {
        p = (-1.5 / d.z()) * d;
        label = 0;
      }
      if (label < 0) continue;
      cloud.xyz.push_back(p);
      cloud.intensity.push_back(1.0f);
      cloud.ring.push_back(ring);
      cloud.label.push_back(label);
    }
  }
  return cloud;
}

class SceneLoaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteCameraJson(dir_ / "camera.json", Camera::Pinhole(kWidth, kHeight, 100, 100, 100, 75));
    cloud_ = MakeScan();
    WritePointCloudPly(dir_ / "cloud.ply", cloud_);
    cv::Mat1b mask = cv::Mat1b::zeros(kHeight, kWidth);
    cv::rectangle(mask, cv::Rect(60, 50, 80, 40), cv::Scalar(255), cv::FILLED);
    WriteMaskPng(dir_ / "masks/wall.png", mask);
    WriteMaskPng(dir_ / "masks/sign.png", mask);
    TriangleMesh sign;
    sign.vertices = {{4, -0.5, 1}, {4, 0.5, 1}, {4, 0.5, 2}, {4, -0.5, 2}};
    sign.faces = {{0, 1, 2}, {0, 2, 3}};
    WritePlyMesh(dir_ / "sign_mesh.ply", sign);
  }

  std::string WriteScene(const std::string& regions, const std::string& extra = "") {
    const std::string path = dir_ / "scene.yaml";
    WriteFile(path, "camera: camera.json\n" + extra +
                        "frames:\n  - cloud: cloud.ply\n    regions:\n" + regions);
    return path;
  }

  int LabelledPoints(int label) const {
    return static_cast<int>(std::count(cloud_.label.begin(), cloud_.label.end(), label));
  }

  TempDir dir_;
  PointCloud cloud_;
};

TEST_F(SceneLoaderTest, LoadsLabelledAndMeshRegions) {
  const std::string path = WriteScene(
      "      - {name: wall, mask: masks/wall.png, lidar_label: 3}\n"
      "      - {name: sign, mask: masks/sign.png, lidar: sign_mesh.ply}\n",
      "initial_cam_from_lidar: [[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0], [0, 0, 0, 1]]\n");
  const LoadedScene scene = LoadScene(path, MeshingOptions());
  EXPECT_EQ(scene.camera.width, kWidth);
  ASSERT_TRUE(scene.initial_cam_from_lidar.has_value());
  EXPECT_LT(
      (*scene.initial_cam_from_lidar * Eigen::Vector3d(5, 0, 0) - Eigen::Vector3d(0, 0, 5)).norm(),
      1e-12);
  ASSERT_EQ(scene.frames.size(), 1u);
  const Frame& frame = scene.frames[0];
  EXPECT_EQ(frame.cloud_path, dir_ / "cloud.ply");
  ASSERT_EQ(frame.regions.size(), 2u);

  const RegionPair& wall = frame.regions[0];
  EXPECT_EQ(wall.name, "wall");
  EXPECT_EQ(wall.mask.cols, kWidth);
  EXPECT_EQ(wall.mask.rows, kHeight);
  EXPECT_EQ(cv::countNonZero(wall.mask), 80 * 40);
  // Every labelled point (and only those) reached the mesher; they lie on
  // the wall x = 5.
  EXPECT_GT(LabelledPoints(3), 300);
  EXPECT_EQ(wall.lidar.input_points, LabelledPoints(3));
  for (const Eigen::Vector3d& p : wall.lidar.points) ASSERT_NEAR(p.x(), 5.0, 1e-6);
  EXPECT_GT(wall.lidar.mesh.faces.size(), 100u);
  EXPECT_EQ(wall.lidar.rings.size(), wall.lidar.points.size());

  const RegionPair& sign = frame.regions[1];
  EXPECT_EQ(sign.name, "sign");
  EXPECT_EQ(sign.lidar.mesh.faces.size(), 2u);
  EXPECT_NEAR(sign.lidar.mesh.Area(), 1.0, 1e-12);
}

TEST_F(SceneLoaderTest, RegionAsItsOwnCloudFile) {
  PointCloud wall;
  for (size_t i = 0; i < cloud_.size(); ++i) {
    if (cloud_.label[i] != 3) continue;
    wall.xyz.push_back(cloud_.xyz[i]);
    wall.ring.push_back(cloud_.ring[i]);
  }
  WritePointCloudPly(dir_ / "wall_points.ply", wall);
  const LoadedScene scene =
      LoadScene(WriteScene("      - {name: wall, mask: masks/wall.png, lidar: wall_points.ply}\n"),
                MeshingOptions());
  ASSERT_EQ(scene.frames[0].regions.size(), 1u);
  EXPECT_EQ(scene.frames[0].regions[0].lidar.input_points, static_cast<int>(wall.size()));
  EXPECT_GT(scene.frames[0].regions[0].lidar.mesh.faces.size(), 100u);
}

double MaxZ(const TriangleMesh& mesh) {
  double z = -1e9;
  for (const Eigen::Vector3d& v : mesh.vertices) z = std::max(z, v.z());
  return z;
}

// The sensor's top ring is known from the frame's whole cloud: a region
// reaching it is not extended there (it may go on outside the field of view),
// while the same points given alone (no frame cloud) are extended by half the
// 1-degree ring spacing.
TEST_F(SceneLoaderTest, SensorElevationLimitsComeFromTheFrameCloud) {
  cloud_ = MakeScan(2);  // top ring at +2 degrees cuts the wall (top at 4.6 degrees)
  WritePointCloudPly(dir_ / "cloud.ply", cloud_);
  PointCloud wall;
  for (size_t i = 0; i < cloud_.size(); ++i) {
    if (cloud_.label[i] != 3) continue;
    wall.xyz.push_back(cloud_.xyz[i]);
    wall.ring.push_back(cloud_.ring[i]);
  }
  WritePointCloudPly(dir_ / "wall_points.ply", wall);
  WriteFile(dir_ / "scene.yaml",
            "camera: camera.json\nframes:\n"
            "  - cloud: cloud.ply\n"
            "    regions: [{name: wall, mask: masks/wall.png, lidar_label: 3}]\n"
            "  - regions: [{name: wall, mask: masks/wall.png, lidar: wall_points.ply}]\n");
  const LoadedScene scene = LoadScene(dir_ / "scene.yaml", MeshingOptions());
  const double top_ring_z = 5.0 * std::tan(DegToRad(2.0));
  const double extended_z = 5.0 * std::tan(DegToRad(2.5));
  EXPECT_NEAR(MaxZ(scene.frames[0].regions[0].lidar.mesh), top_ring_z, 0.005);
  EXPECT_NEAR(MaxZ(scene.frames[1].regions[0].lidar.mesh), extended_z, 0.005);
}

TEST_F(SceneLoaderTest, LabelWithTooFewPointsIsRefused) {
  cloud_.label[0] = 5;
  cloud_.label[1] = 5;
  WritePointCloudPly(dir_ / "cloud.ply", cloud_);
  std::string message = ErrorMessage([&]() {
    LoadScene(WriteScene("      - {name: wall, mask: masks/wall.png, lidar_label: 5}\n"),
              MeshingOptions());
  });
  EXPECT_EQ(message, "region 'wall': lidar_label 5 has 2 points in " + (dir_ / "cloud.ply") +
                         "; a region needs at least 3 (check the label)");
  message = ErrorMessage([&]() {
    LoadScene(WriteScene("      - {name: wall, mask: masks/wall.png, lidar_label: 9}\n"),
              MeshingOptions());
  });
  EXPECT_CONTAINS(message, "region 'wall': lidar_label 9 has no points in " + (dir_ / "cloud.ply"));
  EXPECT_CONTAINS(message, "its labels are 0 3 5");
}

TEST_F(SceneLoaderTest, CloudWithoutLabelsIsRefusedForLidarLabel) {
  cloud_.label.clear();
  WritePointCloudPly(dir_ / "cloud.ply", cloud_);
  const std::string message = ErrorMessage([&]() {
    LoadScene(WriteScene("      - {name: wall, mask: masks/wall.png, lidar_label: 3}\n"),
              MeshingOptions());
  });
  EXPECT_CONTAINS(message, "region 'wall'");
  EXPECT_CONTAINS(message, dir_ / "cloud.ply");
  EXPECT_CONTAINS(message, "no 'label' field");
}

TEST_F(SceneLoaderTest, MaskOfWrongSizeIsRefused) {
  WriteMaskPng(dir_ / "masks/small.png", cv::Mat1b(10, 10, uchar{255}));
  const std::string message = ErrorMessage([&]() {
    LoadScene(WriteScene("      - {name: wall, mask: masks/small.png, lidar_label: 3}\n"),
              MeshingOptions());
  });
  EXPECT_CONTAINS(message, dir_ / "masks/small.png");
  EXPECT_CONTAINS(message, "10x10");
  EXPECT_CONTAINS(message, "200x150");
}

TEST_F(SceneLoaderTest, FirstMissingFileIsNamedBeforeAnythingIsRead) {
  std::string regions;
  for (int i = 0; i < 1000; ++i) {
    regions += "      - {name: r" + std::to_string(i) + ", mask: missing/m" + std::to_string(i) +
               ".png, lidar: missing/l" + std::to_string(i) + ".ply}\n";
  }
  // The cloud is corrupt: were it read first, the message would be about it.
  WriteFile(dir_ / "cloud.ply", "ply\nformat ascii 1.0\nelement vertex 5\n");
  const std::string message = ErrorMessage([&]() { LoadScene(WriteScene(regions), {}); });
  EXPECT_CONTAINS(message, (dir_.path() / "missing/m0.png").string());
  EXPECT_CONTAINS(message, "region 'r0'");
  EXPECT_CONTAINS(message, "does not exist");

  fs::remove(dir_ / "camera.json");
  EXPECT_CONTAINS(ErrorMessage([&]() { LoadScene(WriteScene(regions), {}); }),
                  "camera file (named in " + (dir_ / "scene.yaml") + ")");
}

TEST_F(SceneLoaderTest, CalibAnythingCameraTakesTheFrameImageSize) {
  WriteFile(dir_ / "calib.txt", "K: 100 0 100 0 100 75 0 0 1\nD: 0 0 0 0\n");
  cv::imwrite(dir_ / "image.png", cv::Mat3b(kHeight, kWidth, cv::Vec3b(1, 2, 3)));
  // A decoy image next to calib.txt of another size is not used.
  cv::imwrite(dir_ / "calib.png", cv::Mat3b(10, 10, cv::Vec3b(1, 2, 3)));
  WriteFile(dir_ / "scene.yaml",
            "camera: calib.txt\nframes:\n  - cloud: cloud.ply\n    image: image.png\n"
            "    regions: [{name: wall, mask: masks/wall.png, lidar_label: 3}]\n");
  const LoadedScene scene = LoadScene(dir_ / "scene.yaml", MeshingOptions());
  EXPECT_EQ(scene.camera.width, kWidth);
  EXPECT_EQ(scene.camera.height, kHeight);
  EXPECT_EQ(scene.frames[0].image_path, dir_ / "image.png");
}

// The real ACFR scene (fisheye camera, one region file per frame): loads
// completely once the fisheye model exists; until then it fails on the
// camera, with the camera's own message, before any cloud is read.
TEST(SceneLoader, RealAcfrScene) {
  std::string folder = std::string(REGCAL_TEST_DATA_DIR) + "/acfr-vlp16-fisheye";
  ASSERT_TRUE(fs::exists(folder + "/scene.yaml")) << "bundled sample missing: " << folder;
  const std::string camera_error = ErrorMessage([&]() { ReadCamera(folder + "/camera.json"); });
  if (camera_error.find("not supported yet") != std::string::npos) {
    EXPECT_EQ(ErrorMessage([&]() { LoadScene(folder + "/scene.yaml", MeshingOptions()); }),
              camera_error);
    EXPECT_CONTAINS(camera_error, "camera model 'fisheye' in " + folder + "/camera.json");
    return;
  }
  const LoadedScene scene = LoadScene(folder + "/scene.yaml", MeshingOptions());
  ASSERT_EQ(scene.frames.size(), 20u);
  for (const Frame& frame : scene.frames) {
    ASSERT_EQ(frame.regions.size(), 1u);
    EXPECT_EQ(frame.regions[0].mask.cols, scene.camera.width);
    EXPECT_GT(frame.regions[0].lidar.mesh.faces.size(), 10u);
  }
}

TEST_F(SceneLoaderTest, ThousandFramesOfMissingFilesFailOnTheFirst) {
  // Frame 1 is complete; frames 2..1000 name clouds and masks that do not
  // exist. The first missing one is named before any cloud or mask is read.
  std::string yaml =
      "camera: camera.json\nframes:\n  - cloud: cloud.ply\n    regions: [{name: "
      "wall, mask: masks/wall.png, lidar_label: 3}]\n";
  for (int f = 2; f <= 1000; ++f) {
    yaml += "  - cloud: gone/cloud" + std::to_string(f) + ".pcd\n    regions: [{name: wall, " +
            "mask: gone/mask" + std::to_string(f) + ".png, lidar_label: 3}]\n";
  }
  WriteFile(dir_ / "scene.yaml", yaml);
  const std::string message = ErrorMessage([&]() { LoadScene(dir_ / "scene.yaml", {}); });
  EXPECT_CONTAINS(message, (dir_.path() / "gone/cloud2.pcd").string());
  EXPECT_CONTAINS(message, "frame 2");
  EXPECT_CONTAINS(message, "does not exist");
}

}  // namespace
}  // namespace regcal
