// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Mask PNGs through ReadMask: as a binary mask, with a required size, and as a
// label image (label from the last byte).
// Only regcal::Error (a clear message) may come out; any other exception,
// crash, leak, sanitizer report or hang is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.h"
#include "regcal/io/mask_io.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  regcal::fuzz::QuietLibraries();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const regcal::fuzz::InputFile file("mask.png");
  const std::string& path = file.Write(data, size);
  try {
    regcal::ReadMask(path, 0, 0);
  } catch (const regcal::Error&) {
  }
  try {
    regcal::ReadMask(path, 16, 16, size > 0 ? 1 + data[size - 1] % 4 : 1);
  } catch (const regcal::Error&) {
  }
  return 0;
}
