// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// `regcal check` of one frame (docs/design.md, "Check") on the bundled real
// frame data/calibanything-ours1 at its calib.txt pose, without and with its
// masks (region agreement). Run from the repository's root:
//   build/bench/check_bench --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "regcal/io/calibanything_folder.h"
#include "regcal/io/cloud_io.h"
#include "regcal/pipeline/calibration_check.h"
#include "regcal/tools/fuse_command.h"
#include "regcal/tools/recording_command.h"

namespace {

struct Bundled {
  regcal::CalibAnythingFolder folder;
  regcal::CheckFrame frame;
};

const Bundled& Frame(bool masks) {
  static Bundled* loaded[2] = {nullptr, nullptr};
  if (!loaded[masks]) {
    auto* b = new Bundled;
    b->folder = regcal::ReadCalibAnythingFolder("data/calibanything-ours1");
    const regcal::CalibAnythingFrame& f = b->folder.frames.at(0);
    b->frame.name = f.cloud_path;
    b->frame.cloud = regcal::ReadPointCloud(f.cloud_path);
    b->frame.image = regcal::ReadCameraImage(f.image_path, b->folder.camera, b->folder.calib_path);
    if (masks) {
      std::vector<std::string> skipped;
      std::vector<regcal::CompactMask> compact;
      regcal::ReadMaskFolder(f.mask_folder, b->folder.camera.width, b->folder.camera.height,
                             &b->frame.mask_names, &compact, &skipped);
      for (const regcal::CompactMask& m : compact) b->frame.masks.push_back(m.Full());
    }
    loaded[masks] = b;
  }
  return *loaded[masks];
}

void BM_CheckBundledFrame(benchmark::State& state) {
  const Bundled& b = Frame(state.range(0) != 0);
  for (auto _ : state) {
    const regcal::FrameCheck r = regcal::CheckFrameCalibration(
        b.folder.camera, b.frame, b.folder.initial_cam_from_lidar, regcal::CheckOptions());
    benchmark::DoNotOptimize(r.judgement.correction);
  }
}
BENCHMARK(BM_CheckBundledFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
