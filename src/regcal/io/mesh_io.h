// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#pragma once

#include <string>

#include "regcal/region/triangle_mesh.h"

namespace regcal {

// PLY (ascii or binary) with vertices and triangular faces. Throws
// regcal::Error naming the file on a missing / malformed file, a face that
// indexes a missing vertex, a non-finite vertex, or no faces.
TriangleMesh ReadPlyMesh(const std::string& path);
bool PlyHasFaces(const std::string& path);
// Binary PLY, written atomically.
void WritePlyMesh(const std::string& path, const TriangleMesh& mesh);

}  // namespace regcal
