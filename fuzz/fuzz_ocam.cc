// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// OCamCalib calib_results.txt through LooksLikeOcamCalibResults and
// ParseOcamCalibResults (from memory).
// Only regcal::Error (a clear message) may come out; any other exception,
// crash, leak, sanitizer report or hang is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.h"
#include "regcal/io/ocam_io.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  regcal::fuzz::QuietLibraries();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  regcal::LooksLikeOcamCalibResults(text);
  try {
    regcal::ParseOcamCalibResults(text, "fuzz input");
  } catch (const regcal::Error&) {
  }
  return 0;
}
