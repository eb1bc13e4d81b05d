// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// regcal_experiments: the accuracy figures of docs/benchmarks.md, measured
// on synthetic scenes whose pose we chose. Prints Markdown.
//
//   regcal_experiments accuracy --camera pinhole --seeds 50 [--scan] [--no-outline-correction]
//   regcal_experiments basin --seeds 20
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "regcal/core/error.h"
#include "regcal/solver/calibrate.h"
#include "regcal/synth/synth_frames.h"
#include "regcal/synth/synth_scene.h"

namespace regcal {
namespace {

struct Outcome {
  bool solved = false;
  double rotation_deg = 1e9, translation_m = 1e9, time_ms = 0;
};

Outcome RunOne(const SynthOptions& synth, const MeshingOptions& meshing) {
  Outcome o;
  const SynthScene scene = GenerateSynthScene(synth);
  const auto frames = FramesFromSynthScene(scene, meshing);
  SolveOptions solve;
  solve.compute_delta = false;
  try {
    const CalibrationReport r = Calibrate(scene.camera, frames, scene.initial_cam_from_lidar, solve);
    o.solved = true;
    o.rotation_deg = RotationErrorDeg(r.cam_from_lidar, scene.cam_from_lidar);
    o.translation_m = TranslationError(r.cam_from_lidar, scene.cam_from_lidar);
    o.time_ms = r.solver.time_ms;
  } catch (const Error& e) {
    std::cerr << "seed " << synth.seed << ": " << e.what() << "\n";
  }
  return o;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace
}  // namespace regcal

int main(int argc, char** argv) {
  using namespace regcal;
  SetWarningsEnabled(false);
  CLI::App app{"regcal accuracy experiments on synthetic scenes"};
  app.require_subcommand(1);
  SynthOptions synth;
  synth.initial_angle_deg = 5.0;
  synth.initial_distance_m = 0.3;
  int seeds = 50;
  bool no_correction = false;
  auto* acc = app.add_subcommand("accuracy", "error statistics over seeds");
  acc->add_option("--camera", synth.camera);
  acc->add_option("--seeds", seeds);
  acc->add_option("--regions", synth.num_regions);
  acc->add_flag("--scan", synth.scan, "simulated 64-ring lidar instead of exact meshes");
  acc->add_option("--min-distance", synth.min_distance_m);
  acc->add_option("--max-distance", synth.max_distance_m);
  acc->add_option("--range-noise", synth.lidar.range_noise_m);
  acc->add_option("--min-radius", synth.min_region_radius_deg, "deg, angular radius of regions");
  acc->add_option("--max-radius", synth.max_region_radius_deg, "deg");
  acc->add_option("--mask-flip-percent", synth.mask_noise.flip_percent);
  acc->add_option("--init-angle", synth.initial_angle_deg);
  acc->add_option("--init-distance", synth.initial_distance_m);
  acc->add_flag("--no-outline-correction", no_correction);
  auto* basin = app.add_subcommand("basin", "success rate against the start error");
  basin->add_option("--seeds", seeds);
  basin->add_option("--camera", synth.camera);
  CLI11_PARSE(app, argc, argv);

  MeshingOptions meshing;
  meshing.correct_outline = !no_correction;
  if (acc->parsed()) {
    std::vector<double> rot, tra, ms;
    int failed = 0;
    for (int s = 1; s <= seeds; ++s) {
      synth.seed = s;
      const Outcome o = RunOne(synth, meshing);
      if (!o.solved) ++failed;
      rot.push_back(o.rotation_deg);
      tra.push_back(o.translation_m);
      ms.push_back(o.time_ms);
    }
    std::printf("| %s | %s | %d | %.4f | %.4f | %.4f | %.4f | %.1f | %d |\n", synth.camera.c_str(),
                synth.scan ? (no_correction ? "scan, no outline correction" : "scan") : "exact mesh",
                seeds, Median(rot), *std::max_element(rot.begin(), rot.end()), 1000 * Median(tra),
                1000 * *std::max_element(tra.begin(), tra.end()), Median(ms), failed);
  } else {
    const double angles[] = {2, 5, 10, 20};
    const double distances[] = {0.1, 0.3, 1.0};
    std::printf("| start angle \\ distance | 0.1 m | 0.3 m | 1 m |\n|---|---|---|---|\n");
    for (double a : angles) {
      std::printf("| %g deg |", a);
      for (double d : distances) {
        int ok = 0;
        for (int s = 1; s <= seeds; ++s) {
          synth.seed = s;
          synth.initial_angle_deg = a;
          synth.initial_distance_m = d;
          const Outcome o = RunOne(synth, meshing);
          if (o.solved && o.rotation_deg <= 0.1 && o.translation_m <= 0.02) ++ok;
        }
        std::printf(" %.0f%% |", 100.0 * ok / seeds);
        std::fflush(stdout);
      }
      std::printf("\n");
    }
  }
  return 0;
}
