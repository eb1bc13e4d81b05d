// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// KITTI .bin scans (float32 x y z intensity) through ReadPointCloud.
// Only regcal::Error (a clear message) may come out; any other exception,
// crash, leak, sanitizer report or hang is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.h"
#include "regcal/io/cloud_io.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  regcal::fuzz::QuietLibraries();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const regcal::fuzz::InputFile file("input.bin");
  try {
    const regcal::PointCloud cloud = regcal::ReadPointCloud(file.Write(data, size));
    if (cloud.size() == 0 || cloud.intensity.size() != cloud.size()) __builtin_trap();
  } catch (const regcal::Error&) {
  }
  return 0;
}
