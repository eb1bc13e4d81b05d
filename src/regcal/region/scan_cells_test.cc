// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/region/scan_cells.h"

#include <cmath>
#include <iostream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "regcal/region/lidar_region.h"

namespace regcal {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A 2 m x 2 m square 10 m ahead, turned by `in_plane_deg` in its plane and
// tilted by `tilt_deg` about the vertical, sampled by a spinning lidar with
// the given steps (an arbitrary phase), no noise.
void SampleSquare(double in_plane_deg, double tilt_deg, double az_deg, double el_deg,
                  std::vector<Eigen::Vector3d>* points, std::vector<int>* rings) {
  const Eigen::Vector3d c(10, 0, 0);
  const Eigen::Vector3d n(-std::cos(tilt_deg * kDeg), -std::sin(tilt_deg * kDeg), 0);
  const Eigen::Vector3d e1 = Eigen::Vector3d::UnitZ().cross(n).normalized();
  const Eigen::Vector3d e2 = n.cross(e1);
  const double t = in_plane_deg * kDeg;
  const Eigen::Vector3d u = std::cos(t) * e1 + std::sin(t) * e2;
  const Eigen::Vector3d v = -std::sin(t) * e1 + std::cos(t) * e2;
  for (int r = -60; r <= 60; ++r)
    for (int k = -600; k <= 600; ++k) {
      const double a = k * az_deg * kDeg + 0.00123, e = r * el_deg * kDeg + 0.00077;
      const Eigen::Vector3d d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      const double lambda = n.dot(c) / n.dot(d);
      if (lambda <= 0) continue;
      const Eigen::Vector3d p = lambda * d - c;
      if (std::abs(p.dot(u)) <= 1.0 && std::abs(p.dot(v)) <= 1.0) {
        points->push_back(lambda * d);
        rings->push_back(r + 60);
      }
    }
}

TEST(ScanCells, UnionOfCellsRemovesTheShrinkageAtAnyOrientation) {
  struct Case {
    double in_plane, tilt;
  };
  for (const Case& c : {Case{0, 0}, Case{30, 0}, Case{45, 0}, Case{0, 50}, Case{30, 50},
                        Case{45, 50}}) {
    std::vector<Eigen::Vector3d> points;
    std::vector<int> rings;
    SampleSquare(c.in_plane, c.tilt, 0.2, 0.635, &points, &rings);
    MeshingOptions plain;
    plain.correct_outline = false;
    const double uncorrected = MeshFromPoints("square", points, rings, plain).mesh.Area() / 4 - 1;
    const LidarRegion corrected = MeshFromPoints("square", points, rings, {});
    const double error = corrected.mesh.Area() / 4 - 1;
    std::cout << "in-plane " << c.in_plane << " deg, tilt " << c.tilt << " deg: uncorrected "
              << 100 * uncorrected << " %, corrected " << 100 * error << " %\n";
    EXPECT_LT(uncorrected, -0.02);
    EXPECT_LT(std::abs(error), 0.005);
    EXPECT_FALSE(corrected.outline.empty());
  }
}

TEST(ScanCells, OutlineIsClosedAndCounterClockwiseAboutTheNormal) {
  std::vector<Eigen::Vector3d> points;
  std::vector<int> rings;
  SampleSquare(20, 30, 0.2, 0.5, &points, &rings);
  const LidarRegion region = MeshFromPoints("square", points, rings, {});
  // Every vertex of the outline has as many edges in as out.
  std::vector<int> balance(region.mesh.vertices.size(), 0);
  for (const auto& e : region.outline) {
    ++balance[e.first];
    --balance[e.second];
  }
  for (int b : balance) EXPECT_EQ(b, 0);
  // The signed area about the normal equals the mesh area.
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& v : region.mesh.vertices) c += v;
  c /= region.mesh.vertices.size();
  double twice = 0;
  for (const auto& e : region.outline)
    twice += (region.mesh.vertices[e.first] - c)
                 .cross(region.mesh.vertices[e.second] - c)
                 .dot(region.plane.normal);
  // (The faces and the outline split the curved band edges at different
  // azimuths, so they agree to the chords, not exactly.)
  EXPECT_NEAR(0.5 * twice, region.mesh.Area(), 1e-5 * region.mesh.Area());
}

}  // namespace
}  // namespace regcal
