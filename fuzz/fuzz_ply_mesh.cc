// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// PLY triangle meshes (ascii, binary) through PlyHasFaces and ReadPlyMesh.
// Only regcal::Error (a clear message) may come out; any other exception,
// crash, leak, sanitizer report or hang is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.h"
#include "regcal/io/mesh_io.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  regcal::fuzz::QuietLibraries();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const regcal::fuzz::InputFile file("input.ply");
  const std::string& path = file.Write(data, size);
  try {
    regcal::PlyHasFaces(path);
  } catch (const regcal::Error&) {
  }
  try {
    const regcal::TriangleMesh mesh = regcal::ReadPlyMesh(path);
    const int n = static_cast<int>(mesh.vertices.size());
    for (const auto& face : mesh.faces) {
      for (int k = 0; k < 3; ++k) {
        if (face[k] < 0 || face[k] >= n) __builtin_trap();  // the reader promised
      }
    }
  } catch (const regcal::Error&) {
  }
  return 0;
}
