// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
// The `regcal` command line: parses arguments and calls the library.
#include <CLI/CLI.hpp>

int main(int argc, char** argv) {
  CLI::App app{"regcal: target-less lidar-camera calibration from planar regions"};
  app.require_subcommand(1);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
