// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/moments/polynomial_moments.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace regcal {
namespace {

// Independent oracle: Gauss-Legendre on the unit square mapped to the
// triangle by the Duffy transform (x = a + s (b - a) + s t (c - b)), exact for
// polynomials of total degree < 2n - 1 in (s, t).
double GaussTriangle(const double* a, const double* b, const double* c, int p, int q) {
  static const double kNodes[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                                   -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                                   0.7966664774136267,  0.9602898564975363};
  static const double kWeights[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                                     0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                                     0.2223810344533745, 0.1012285362903763};
  const double two_area =
      std::abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
  double sum = 0;
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j) {
      const double s = 0.5 * (kNodes[i] + 1), t = 0.5 * (kNodes[j] + 1);
      const double x = a[0] + s * (b[0] - a[0]) + s * t * (c[0] - b[0]);
      const double y = a[1] + s * (b[1] - a[1]) + s * t * (c[1] - b[1]);
      // d(x,y)/d(s,t) = s * 2A; the square's weights carry 1/4.
      sum += 0.25 * kWeights[i] * kWeights[j] * s * two_area * std::pow(x, p) * std::pow(y, q);
    }
  return sum;
}

TEST(PolynomialMoments, TriangleMatchesGaussQuadrature) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 50; ++trial) {
    const double a[2] = {u(rng), u(rng)}, b[2] = {u(rng), u(rng)}, c[2] = {u(rng), u(rng)};
    double m[16];
    TriangleMoments(a, b, c, m);
    for (int p = 0; p < 4; ++p)
      for (int q = 0; q < 4; ++q) {
        const double oracle = GaussTriangle(a, b, c, p, q);
        EXPECT_NEAR(m[MomentIndex(p, q)], oracle, 1e-12 * (1 + std::abs(oracle)))
            << "p=" << p << " q=" << q;
      }
  }
}

TEST(PolynomialMoments, OutlineEdgesEqualTriangleMoments) {
  // Green's theorem: the signed origin triangles of the CCW outline sum to the
  // triangle's moments, wherever the origin lies.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int trial = 0; trial < 50; ++trial) {
    double v[3][2] = {{u(rng), u(rng)}, {u(rng), u(rng)}, {u(rng), u(rng)}};
    const double cross =
        (v[1][0] - v[0][0]) * (v[2][1] - v[0][1]) - (v[1][1] - v[0][1]) * (v[2][0] - v[0][0]);
    if (cross < 0) std::swap(v[1], v[2]);
    double full[16], sum[16] = {}, part[16];
    TriangleMoments(v[0], v[1], v[2], full);
    for (int e = 0; e < 3; ++e) {
      OriginTriangleMoments(v[e], v[(e + 1) % 3], part);
      for (int k = 0; k < 16; ++k) sum[k] += part[k];
    }
    for (int k = 0; k < 16; ++k) EXPECT_NEAR(sum[k], full[k], 1e-11 * (1 + std::abs(full[k])));
  }
}

TEST(PolynomialMoments, ReversedOutlineFlipsSign) {
  const double a[2] = {0.3, 0.1}, b[2] = {0.9, 0.4};
  double ab[16], ba[16];
  OriginTriangleMoments(a, b, ab);
  OriginTriangleMoments(b, a, ba);
  EXPECT_GT(ab[0], 0);
  for (int k = 0; k < 16; ++k) EXPECT_DOUBLE_EQ(ab[k], -ba[k]);
}

TEST(PolynomialMoments, RectangleMatchesClosedFormAndGauss) {
  const double x0 = -0.3, x1 = 0.7, y0 = 0.2, y1 = 1.1;
  const Moments16 m = RectangleMoments(x0, x1, y0, y1);
  // Split the rectangle in two triangles and integrate them independently.
  const double a[2] = {x0, y0}, b[2] = {x1, y0}, c[2] = {x1, y1}, d[2] = {x0, y1};
  for (int p = 0; p < 4; ++p)
    for (int q = 0; q < 4; ++q) {
      const double oracle = GaussTriangle(a, b, c, p, q) + GaussTriangle(a, c, d, p, q);
      EXPECT_NEAR(m[MomentIndex(p, q)], oracle, 1e-13);
    }
  EXPECT_NEAR(m[0], (x1 - x0) * (y1 - y0), 1e-15);
}

}  // namespace
}  // namespace regcal
