// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/fusion/colored_cloud_io.h"

#include <gtest/gtest.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "regcal/core/error.h"
#include "regcal/fusion/fusion_test_util.h"

namespace regcal {
namespace {

struct Sample {
  std::vector<Eigen::Vector3d> points = {{1.5, -2.25, 3.0}, {-0.125, 4.0, 1e-3}, {7.0, 8.0, -9.5}};
  FusedCloud fused;
  Sample() {
    fused.rgb.push_back(cv::Vec3b(255, 0, 10));
    fused.rgb.push_back(cv::Vec3b(128, 128, 128));
    fused.rgb.push_back(cv::Vec3b(1, 2, 3));
    fused.visible = {1, 0, 1};
  }
};

std::string ReadAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// Offset of `name` in a PCLPointCloud2, or -1.
int FieldOffset(const pcl::PCLPointCloud2& cloud, const std::string& name, uint8_t* type) {
  for (const auto& f : cloud.fields) {
    if (f.name == name) {
      *type = f.datatype;
      return static_cast<int>(f.offset);
    }
  }
  return -1;
}

TEST(WriteColoredPly, ExactLayout) {
  test::TempDir dir;
  const Sample s;
  const std::string path = dir / "colored.ply";
  WriteColoredPly(path, s.points, s.fused);
  const std::string bytes = ReadAll(path);
  const std::string end = "end_header\n";
  const size_t body = bytes.find(end);
  ASSERT_NE(body, std::string::npos);
  const std::string header = bytes.substr(0, body + end.size());
  EXPECT_EQ(header.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u) << header;
  for (const char* line : {"element vertex 3\n",
                           "property float x\nproperty float y\nproperty float z\n"
                           "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                           "property uchar visible\nend_header\n"}) {
    EXPECT_NE(header.find(line), std::string::npos) << line;
  }
  ASSERT_EQ(bytes.size(), header.size() + 3 * 16);
  for (int i = 0; i < 3; ++i) {
    const char* r = bytes.data() + header.size() + 16 * i;
    for (int k = 0; k < 3; ++k) {
      float value;
      std::memcpy(&value, r + 4 * k, 4);  // the test machine is little-endian
      EXPECT_EQ(value, static_cast<float>(s.points[i][k]));
    }
    EXPECT_EQ(static_cast<uint8_t>(r[12]), s.fused.rgb[i][0]);
    EXPECT_EQ(static_cast<uint8_t>(r[13]), s.fused.rgb[i][1]);
    EXPECT_EQ(static_cast<uint8_t>(r[14]), s.fused.rgb[i][2]);
    EXPECT_EQ(static_cast<uint8_t>(r[15]), s.fused.visible[i]);
  }
}

TEST(WriteColoredPly, PclReadsIt) {
  test::TempDir dir;
  const Sample s;
  const std::string path = dir / "colored.ply";
  WriteColoredPly(path, s.points, s.fused);
  pcl::PCLPointCloud2 cloud;
  pcl::PLYReader reader;
  ASSERT_EQ(reader.read(path, cloud), 0);
  ASSERT_EQ(cloud.width * cloud.height, 3u);
  uint8_t type = 0;
  const int x = FieldOffset(cloud, "x", &type);
  ASSERT_GE(x, 0);
  const int visible = FieldOffset(cloud, "visible", &type);
  ASSERT_GE(visible, 0);
  EXPECT_EQ(type, pcl::PCLPointField::UINT8);
  // PCL packs red, green, blue into its `rgb` field.
  const int rgb = FieldOffset(cloud, "rgb", &type);
  ASSERT_GE(rgb, 0);
  for (int i = 0; i < 3; ++i) {
    const uint8_t* p = cloud.data.data() + i * cloud.point_step;
    float xf;
    std::memcpy(&xf, p + x, 4);
    EXPECT_EQ(xf, static_cast<float>(s.points[i].x()));
    uint32_t packed;
    std::memcpy(&packed, p + rgb, 4);
    EXPECT_EQ((packed >> 16) & 255u, s.fused.rgb[i][0]);
    EXPECT_EQ((packed >> 8) & 255u, s.fused.rgb[i][1]);
    EXPECT_EQ(packed & 255u, s.fused.rgb[i][2]);
    EXPECT_EQ(p[visible], s.fused.visible[i]);
  }
}

TEST(WriteColoredPcd, PclReadsColoursAndFlags) {
  test::TempDir dir;
  const Sample s;
  const std::string path = dir / "colored.pcd";
  WriteColoredPcd(path, s.points, s.fused);
  EXPECT_NE(ReadAll(path).find("DATA binary\n"), std::string::npos);
  pcl::PointCloud<pcl::PointXYZRGB> xyzrgb;
  ASSERT_EQ(pcl::io::loadPCDFile(path, xyzrgb), 0);
  ASSERT_EQ(xyzrgb.size(), 3u);
  pcl::PCLPointCloud2 raw;
  ASSERT_EQ(pcl::io::loadPCDFile(path, raw), 0);
  uint8_t type = 0;
  const int visible = FieldOffset(raw, "visible", &type);
  ASSERT_GE(visible, 0);
  EXPECT_EQ(type, pcl::PCLPointField::UINT8);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(xyzrgb[i].x, static_cast<float>(s.points[i].x()));
    EXPECT_EQ(xyzrgb[i].z, static_cast<float>(s.points[i].z()));
    EXPECT_EQ(xyzrgb[i].r, s.fused.rgb[i][0]);
    EXPECT_EQ(xyzrgb[i].g, s.fused.rgb[i][1]);
    EXPECT_EQ(xyzrgb[i].b, s.fused.rgb[i][2]);
    EXPECT_EQ(raw.data[i * raw.point_step + visible], s.fused.visible[i]);
  }
}

TEST(WriteColoredPly, RefusesMismatchedSizesAndLeavesNoFile) {
  test::TempDir dir;
  Sample s;
  s.fused.visible.pop_back();
  const std::string path = dir / "colored.ply";
  EXPECT_THROW(WriteColoredPly(path, s.points, s.fused), Error);
  EXPECT_THROW(WriteColoredPcd(dir / "colored.pcd", s.points, s.fused), Error);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(WriteColoredPly, UnwritableFolderIsAnErrorNamingThePath) {
  test::TempDir dir;
  const Sample s;
  // A file where the folder should be.
  { std::ofstream(dir / "not_a_folder") << "x"; }
  const std::string path = dir / "not_a_folder/colored.ply";
  try {
    WriteColoredPly(path, s.points, s.fused);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not_a_folder"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace regcal
