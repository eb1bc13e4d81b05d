// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/mesh_io.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "regcal/io/cloud_io.h"
#include "regcal/io/io_test_util.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;
using test::ErrorMessage;
using test::TempDir;
using test::WriteFile;

TriangleMesh MakeMesh() {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 5}, {1.25, 0, 5}, {1.25, 0.75, 5.5}, {0, 0.75, 5.5}, {0.6, 0.3, 5.1}};
  mesh.faces = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  return mesh;
}

const char* kAsciiHeader =
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\n";

TEST(MeshIo, BinaryRoundTripIsExact) {
  TempDir dir;
  const TriangleMesh mesh = MakeMesh();
  WritePlyMesh(dir / "m.ply", mesh);
  EXPECT_TRUE(PlyHasFaces(dir / "m.ply"));
  const TriangleMesh back = ReadPlyMesh(dir / "m.ply");
  ASSERT_EQ(back.vertices.size(), mesh.vertices.size());
  ASSERT_EQ(back.faces.size(), mesh.faces.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) EXPECT_EQ(back.vertices[i], mesh.vertices[i]);
  for (size_t i = 0; i < mesh.faces.size(); ++i) EXPECT_EQ(back.faces[i], mesh.faces[i]);
}

TEST(MeshIo, AsciiQuadIsFanTriangulatedAndVertexIndexAccepted) {
  TempDir dir;
  WriteFile(dir / "quad.ply", std::string(kAsciiHeader) +
                                  "element face 1\nproperty list uchar int vertex_index\n"
                                  "end_header\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n4 0 1 2 3\n");
  const TriangleMesh mesh = ReadPlyMesh(dir / "quad.ply");
  ASSERT_EQ(mesh.vertices.size(), 4u);
  ASSERT_EQ(mesh.faces.size(), 2u);
  EXPECT_EQ(mesh.faces[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(mesh.faces[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(mesh.vertices[2], Eigen::Vector3d(1, 1, 1));
}

TEST(MeshIo, SkipsOtherElementsAndPropertiesInBinary) {
  TempDir dir;
  // Big-endian file with an extra vertex property, a face flag after the
  // list and an unknown element with a list before the faces.
  std::string body;
  auto be = [&](const void* p, size_t n) {
    const char* c = static_cast<const char*>(p);
    for (size_t i = 0; i < n; ++i) body.push_back(c[n - 1 - i]);
  };
  const float v[4][4] = {{0, 0, 2, 9}, {1, 0, 2, 9}, {1, 1, 2, 9}, {0, 1, 2, 9}};
  for (const auto& row : v) {
    for (float x : row) be(&x, 4);
  }
  const unsigned char two = 2;
  const short items[2] = {7, 8};
  be(&two, 1);
  be(&items[0], 2);
  be(&items[1], 2);
  const unsigned char three = 3, flag = 1;
  const int tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
  for (const auto& t : tri) {
    be(&three, 1);
    for (int i : t) be(&i, 4);
    be(&flag, 1);
  }
  WriteFile(dir / "be.ply",
            "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\n"
            "property float y\nproperty float z\nproperty float confidence\n"
            "element edge 1\nproperty list uchar short pair\n"
            "element face 2\nproperty list uchar int vertex_indices\nproperty uchar flags\n"
            "end_header\n" +
                body);
  const TriangleMesh mesh = ReadPlyMesh(dir / "be.ply");
  ASSERT_EQ(mesh.vertices.size(), 4u);
  ASSERT_EQ(mesh.faces.size(), 2u);
  EXPECT_EQ(mesh.vertices[2], Eigen::Vector3d(1, 1, 2));
  EXPECT_EQ(mesh.faces[1], Eigen::Vector3i(0, 2, 3));
}

TEST(MeshIo, FaceIndexingMissingVertexIsRefused) {
  TempDir dir;
  const std::string path = dir / "bad.ply";
  WriteFile(path, std::string(kAsciiHeader) +
                      "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0 1\n1 0 1\n1 1 1\n0 1 1\n3 0 1 2\n3 0 2 9\n");
  const std::string message = ErrorMessage([&]() { ReadPlyMesh(path); });
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "face 1");
  EXPECT_CONTAINS(message, "vertex 9");
  EXPECT_CONTAINS(message, "4 vertices");
}

TEST(MeshIo, FaceWithTwoVerticesIsRefused) {
  TempDir dir;
  const std::string path = dir / "bad.ply";
  WriteFile(path, std::string(kAsciiHeader) +
                      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0 1\n1 0 1\n1 1 1\n0 1 1\n2 0 1\n");
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadPlyMesh(path); }), "a face needs at least 3");
}

TEST(MeshIo, TruncatedMeshIsRefused) {
  TempDir dir;
  const std::string path = dir / "cut.ply";
  WritePlyMesh(path, MakeMesh());
  fs::resize_file(path, fs::file_size(path) - 6);  // inside the last face
  const std::string message = ErrorMessage([&]() { ReadPlyMesh(path); });
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "truncated");
  // Ascii: a face line missing.
  WriteFile(path, std::string(kAsciiHeader) +
                      "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0 1\n1 0 1\n1 1 1\n0 1 1\n3 0 1 2\n");
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadPlyMesh(path); }), "truncated");
}

TEST(MeshIo, AbsurdFaceCountIsRefused) {
  TempDir dir;
  const std::string path = dir / "huge.ply";
  WriteFile(path,
            "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\nelement face 1000000000000\n"
            "property list uchar int vertex_indices\nend_header\n" +
                std::string(36, '\0'));
  const std::string message = ErrorMessage([&]() { ReadPlyMesh(path); });
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "header is corrupt");
}

TEST(MeshIo, NonFiniteVertexAndMissingFacesAreRefused) {
  TempDir dir;
  const std::string path = dir / "nan.ply";
  WriteFile(path, std::string(kAsciiHeader) +
                      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0 1\nnan 0 1\n1 1 1\n0 1 1\n3 0 1 2\n");
  std::string message = ErrorMessage([&]() { ReadPlyMesh(path); });
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "vertex 1 has a non-finite coordinate");

  PointCloud cloud;
  cloud.xyz = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  WritePointCloudPly(dir / "points.ply", cloud);
  message = ErrorMessage([&]() { ReadPlyMesh(dir / "points.ply"); });
  EXPECT_CONTAINS(message, dir / "points.ply");
  EXPECT_CONTAINS(message, "has no faces");
}

TEST(MeshIo, PlyHasFacesLooksAtTheHeaderOnly) {
  TempDir dir;
  PointCloud cloud;
  cloud.xyz = {{0, 0, 1}};
  WritePointCloudPly(dir / "points.ply", cloud);
  EXPECT_FALSE(PlyHasFaces(dir / "points.ply"));
  WriteFile(dir / "zero.ply", std::string(kAsciiHeader) +
                                  "element face 0\nproperty list uchar int vertex_indices\n"
                                  "end_header\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n");
  EXPECT_FALSE(PlyHasFaces(dir / "zero.ply"));
  WriteFile(dir / "cloud.pcd", "VERSION 0.7\nFIELDS x y z\n");
  EXPECT_FALSE(PlyHasFaces(dir / "cloud.pcd"));
  EXPECT_CONTAINS(ErrorMessage([&]() { PlyHasFaces(dir / "missing.ply"); }), "does not exist");
}

TEST(MeshIo, MalformedHeaderIsRefused) {
  TempDir dir;
  const std::string path = dir / "bad.ply";
  WriteFile(path, "ply\nformat ascii 1.0\nelement vertex 3\nproperty quaternion x\nend_header\n");
  std::string message = ErrorMessage([&]() { ReadPlyMesh(path); });
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "malformed header (line 4)");
  WriteFile(path, "ply\nformat binary_middle_endian 1.0\nend_header\n");
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadPlyMesh(path); }), "unknown format");
  WriteFile(path, "solid stl\n");
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadPlyMesh(path); }), "is not a PLY file");
}

// Face lists of a float type may hold NaN or fractions: a NaN index compares
// false with every bound, so it must be refused explicitly (found by review
// ahead of fuzz_ply_mesh; a cast of NaN to int is undefined behaviour).
TEST(MeshIo, NanOrFractionalFaceIndexIsRefused) {
  TempDir dir;
  const std::string path = dir / "bad.ply";
  for (const char* index : {"nan", "1.5", "-0.5", "inf"}) {
    WriteFile(path, std::string(kAsciiHeader) +
                        "element face 1\nproperty list uchar float vertex_indices\nend_header\n"
                        "0 0 1\n1 0 1\n1 1 1\n0 1 1\n3 0 " +
                        index + " 2\n");
    const std::string message = ErrorMessage([&]() { ReadPlyMesh(path); });
    EXPECT_CONTAINS(message, path);
    EXPECT_CONTAINS(message, "face 0 refers to vertex");
  }
}

// An element with a count but no properties has records of zero bytes: any
// count passes the size check, and reading would loop `count` times.
TEST(MeshIo, ElementWithoutPropertiesIsRefused) {
  TempDir dir;
  const std::string path = dir / "bad.ply";
  WriteFile(path,
            "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\nelement junk 1000000000000\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n" +
                std::string(36, '\0') + std::string("\x03\0\0\0\0\1\0\0\0\2\0\0\0", 13));
  std::string message = ErrorMessage([&]() { ReadPlyMesh(path); });
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "element 'junk' has 1000000000000 records but no properties");
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadPointCloud(path); }), "no properties");
}

}  // namespace
}  // namespace regcal
