// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// `regcal_experiments check ...`: `regcal check` (docs/design.md, "Check")
// on many synthetic streets with the calibration perturbed by known amounts,
// on the bundled real frames, and on a synthetic recording with a step.
#pragma once

namespace regcal {

// argv[0] is "check"; returns the process's exit code.
int CheckExperimentMain(int argc, char** argv);

}  // namespace regcal
