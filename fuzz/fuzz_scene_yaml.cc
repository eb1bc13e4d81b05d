// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// The scene YAML through ReadSceneYaml (paths are only resolved, not opened).
// Only regcal::Error (a clear message) may come out; any other exception,
// crash, leak, sanitizer report or hang is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.h"
#include "regcal/io/scene_io.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  regcal::fuzz::QuietLibraries();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const regcal::fuzz::InputFile file("scene.yaml");
  try {
    regcal::ReadSceneYaml(file.Write(data, size), 100);
  } catch (const regcal::Error&) {
  }
  return 0;
}
