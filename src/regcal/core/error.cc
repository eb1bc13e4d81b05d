// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/core/error.h"

#include <iostream>

namespace regcal {
namespace {
bool g_warnings_enabled = true;
}

void Warn(const std::string& message) {
  if (g_warnings_enabled) std::cerr << "regcal: warning: " << message << "\n";
}

void SetWarningsEnabled(bool enabled) { g_warnings_enabled = enabled; }

}  // namespace regcal
