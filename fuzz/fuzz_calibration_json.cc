// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// calibration.json / truth.json / hand-written cam_from_lidar through
// ReadCamFromLidar.
// Only regcal::Error (a clear message) may come out; any other exception,
// crash, leak, sanitizer report or hang is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.h"
#include "regcal/io/calibration_io.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  regcal::fuzz::QuietLibraries();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const regcal::fuzz::InputFile file("calibration.json");
  try {
    regcal::ReadCamFromLidar(file.Write(data, size));
  } catch (const regcal::Error&) {
  }
  return 0;
}
