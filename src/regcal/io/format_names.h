// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// The names regcal's enums have in the files it writes and on the command
// line (docs/design.md, "File formats"): the one place that turns them into
// text and back.
#pragma once

#include <string>

#include "regcal/core/calibration_report.h"
#include "regcal/region/cloud_segments.h"

namespace regcal {

// "auto", "perspective", "sphere".
std::string FormulationName(Formulation formulation);
// The inverse of FormulationName; throws regcal::Error naming the valid names.
Formulation ParseFormulation(const std::string& name);

// "mask", "segment", "frame" (calibration.json's "rejected"[].kind).
std::string RejectionKindName(RejectionKind kind);

// "plane", "reflectivity" (the first word of a segment's name).
std::string SegmentKindName(SegmentKind kind);

}  // namespace regcal
