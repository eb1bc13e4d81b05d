// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
// Internal to io/: JSON parsing with regcal's error messages.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "regcal/core/error.h"

namespace regcal {

// Parses `text`; `what` names the document for messages, e.g. "camera file
// 'cam.json'". nlohmann refuses numbers like 1e400 with out_of_range (found
// by the robustness tests: it escaped as a non-regcal exception).
inline nlohmann::json ParseJsonDocument(const std::string& text, const std::string& what) {
  auto strip = [](std::string message) {
    const size_t bracket = message.find("] ");
    if (message.rfind("[json.exception", 0) == 0 && bracket != std::string::npos) {
      message = message.substr(bracket + 2);
    }
    return message;
  };
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::out_of_range& e) {
    throw Error(what + " holds a number that no double can hold (" + strip(e.what()) +
                "); give its real value");
  } catch (const nlohmann::json::exception& e) {
    throw Error(what + " is not valid JSON (" + strip(e.what()) + "); fix the syntax");
  }
}

}  // namespace regcal
