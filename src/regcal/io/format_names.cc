// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/format_names.h"

#include "regcal/core/error.h"

namespace regcal {

std::string FormulationName(Formulation formulation) {
  switch (formulation) {
    case Formulation::kAuto:
      return "auto";
    case Formulation::kPerspective:
      return "perspective";
    case Formulation::kSphere:
      return "sphere";
  }
  return "auto";
}

Formulation ParseFormulation(const std::string& name) {
  for (const Formulation f : {Formulation::kAuto, Formulation::kPerspective, Formulation::kSphere})
    if (name == FormulationName(f)) return f;
  throw Error("unknown formulation '" + name + "'; use auto, perspective or sphere");
}

std::string RejectionKindName(RejectionKind kind) {
  switch (kind) {
    case RejectionKind::kMask:
      return "mask";
    case RejectionKind::kSegment:
      return "segment";
    case RejectionKind::kFrame:
      return "frame";
  }
  return "mask";
}

std::string SegmentKindName(SegmentKind kind) {
  switch (kind) {
    case SegmentKind::kPlane:
      return "plane";
    case SegmentKind::kReflectivity:
      return "reflectivity";
  }
  return "plane";
}

}  // namespace regcal
