// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// CalibAnything calib.txt (K:, D:, T: lines) through ReadCamera with a size hint,
// ReadCalibAnythingReference and ReadCamFromLidar.
// Only regcal::Error (a clear message) may come out; any other exception,
// crash, leak, sanitizer report or hang is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.h"
#include "regcal/io/calibration_io.h"
#include "regcal/io/camera_io.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  regcal::fuzz::QuietLibraries();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const regcal::fuzz::InputFile file("calib.txt");
  const std::string& path = file.Write(data, size);
  try {
    regcal::ReadCamera(path, 1280, 720);
  } catch (const regcal::Error&) {
  }
  try {
    regcal::ReadCalibAnythingReference(path);
  } catch (const regcal::Error&) {
  }
  try {
    regcal::ReadCamFromLidar(path);
  } catch (const regcal::Error&) {
  }
  return 0;
}
