// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#pragma once

namespace regcal {

// Keeps freed image-size buffers (a few MB each: masks, footprints, clipped
// masks, made and dropped in every round of a calibration) in the process's
// heap instead of returning them to the system, so that the next buffer of
// that size does not fault in fresh pages. glibc only (mallopt's mmap and trim
// thresholds); elsewhere it does nothing. Called once by the programs'
// main(), not by the library.
void KeepImageBuffersInHeap();

}  // namespace regcal
