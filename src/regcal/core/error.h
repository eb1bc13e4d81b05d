// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#pragma once

#include <stdexcept>
#include <string>

namespace regcal {

// The one exception type of the library. Its message is meant for the user:
// it names the file or region concerned and says what to do about it.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A solve that ran but whose answer must not be used (no convergence, a
// degenerate configuration). Distinct so that callers can report it apart.
class SolveError : public Error {
 public:
  explicit SolveError(const std::string& message) : Error(message) {}
};

// Warnings go to stderr with a "regcal: warning:" prefix; tests may silence
// them. Thread-safe enough for a single-threaded CLI.
void Warn(const std::string& message);
void SetWarningsEnabled(bool enabled);

}  // namespace regcal
