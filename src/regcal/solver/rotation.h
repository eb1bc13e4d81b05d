// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cmath>

namespace regcal {

// exp([w]x) as a row-major 3x3 matrix by Rodrigues' formula
//   R = cos(theta) I + (1 - cos(theta)) / theta^2 w w^T + sin(theta) / theta [w]x,
// with the first-order form I + [w]x near zero so that derivatives at
// w = 0 are exact for automatic differentiation.
template <typename T>
void RotationVectorToMatrix(const T* w, T* r) {
  const T theta2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  if (theta2 > T(1e-16)) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T theta = sqrt(theta2);
    const T c = cos(theta), s = sin(theta), k = (T(1) - c) / theta2;
    const T sx = s / theta;
    r[0] = c + k * w[0] * w[0];
    r[1] = k * w[0] * w[1] - sx * w[2];
    r[2] = k * w[0] * w[2] + sx * w[1];
    r[3] = k * w[1] * w[0] + sx * w[2];
    r[4] = c + k * w[1] * w[1];
    r[5] = k * w[1] * w[2] - sx * w[0];
    r[6] = k * w[2] * w[0] - sx * w[1];
    r[7] = k * w[2] * w[1] + sx * w[0];
    r[8] = c + k * w[2] * w[2];
  } else {
    r[0] = T(1), r[1] = -w[2], r[2] = w[1];
    r[3] = w[2], r[4] = T(1), r[5] = -w[0];
    r[6] = -w[1], r[7] = w[0], r[8] = T(1);
  }
}

}  // namespace regcal
