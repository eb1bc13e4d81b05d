// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Wall time of a process's named stages (docs/benchmarks.md, "Whole
// process"), for a verbose log; never asserted on.
#pragma once

#include <chrono>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace regcal {

class StageTimer {
 public:
  StageTimer() : since_(std::chrono::steady_clock::now()) {}

  // Adds the wall time since the last Lap (or the construction) to `stage`;
  // a stage met again accumulates.
  void Lap(const std::string& stage) {
    const auto now = std::chrono::steady_clock::now();
    Add(stage, std::chrono::duration<double, std::milli>(now - since_).count());
    since_ = now;
  }

  // The next Lap counts from here (the time in between was added by Add).
  void Restart() { since_ = std::chrono::steady_clock::now(); }

  // Adds `ms` to `stage` (a stage timed elsewhere), without moving the lap.
  void Add(const std::string& stage, double ms) {
    for (auto& [name, total] : stages_ms_)
      if (name == stage) {
        total += ms;
        return;
      }
    stages_ms_.emplace_back(stage, ms);
  }

  // The stages in the order first met, with their milliseconds.
  const std::vector<std::pair<std::string, double>>& stages_ms() const { return stages_ms_; }

  double total_ms() const {
    double sum = 0.0;
    for (const auto& [name, ms] : stages_ms_) sum += ms;
    return sum;
  }

  // One line per stage: "  time: <stage> <ms> ms (<share> %)".
  void Print(std::ostream& log) const {
    const double total = total_ms();
    for (const auto& [name, ms] : stages_ms_) {
      log << "  time: " << name << " " << static_cast<long long>(ms + 0.5) << " ms ("
          << static_cast<int>(total > 0 ? 100.0 * ms / total + 0.5 : 0) << " %)\n";
    }
  }

 private:
  std::chrono::steady_clock::time_point since_;
  std::vector<std::pair<std::string, double>> stages_ms_;
};

}  // namespace regcal
