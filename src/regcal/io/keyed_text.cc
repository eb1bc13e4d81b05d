// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/keyed_text.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <utility>

#include "regcal/core/error.h"
#include "regcal/io/atomic_file.h"

namespace regcal {
namespace {

std::string TrimRight(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  return s;
}

// Calls `visit(line_number, line)` for every line that is not blank or a '#'
// comment, with the line's leading blanks and trailing '\r' removed.
template <typename Visit>
void ForEachContentLine(const std::string& text, Visit&& visit) {
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line[start] == '#') continue;
    visit(line_number, line.substr(start));
  }
}

bool IsName(const std::string& word) {
  if (word.empty() || !(std::isalpha(static_cast<unsigned char>(word[0])) || word[0] == '_'))
    return false;
  for (const char c : word) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

// Where the key of `line` ends and where its values start; npos when the line
// has no key under `separator`.
std::pair<size_t, size_t> SplitKey(const std::string& line, KeySeparator separator) {
  const size_t colon = line.find(':');
  if (colon != std::string::npos) return {colon, colon + 1};
  if (separator == KeySeparator::kColonOrBlank) {
    const size_t blank = line.find_first_of(" \t");
    if (blank != std::string::npos && IsName(line.substr(0, blank))) return {blank, blank + 1};
  }
  return {std::string::npos, std::string::npos};
}

}  // namespace

KeyedLines ParseKeyedLines(const std::string& text, const std::string& what,
                           KeySeparator separator) {
  KeyedLines lines;
  ForEachContentLine(text, [&](int line_number, const std::string& line) {
    const auto [key_end, values_start] = SplitKey(line, separator);
    if (key_end == std::string::npos) {
      throw Error(what + ", line " + std::to_string(line_number) +
                  ": expected 'KEY: numbers', got '" + line.substr(0, 40) + "'");
    }
    const std::string key = TrimRight(line.substr(0, key_end));
    if (lines.count(key) > 0) {
      throw Error(what + " has two '" + key + ":' lines; keep one");
    }
    lines[key] = KeyedLine{line_number, line.substr(values_start)};
  });
  return lines;
}

std::vector<double> KeyedNumbers(const KeyedLine& line, const std::string& key,
                                 const std::string& what) {
  std::vector<double> values;
  std::istringstream tokens(line.values);
  for (std::string token; tokens >> token;) {
    double value = 0.0;
    const char* first = token.data() + (token[0] == '+' ? 1 : 0);
    const auto result = std::from_chars(first, token.data() + token.size(), value);
    if (result.ec != std::errc() || result.ptr != token.data() + token.size() ||
        !std::isfinite(value)) {
      throw Error(what + ", line " + std::to_string(line.line_number) + ": '" + token + "' in " +
                  key + ": is not a finite number");
    }
    values.push_back(value);
  }
  return values;
}

std::map<std::string, std::vector<double>> ParseKeyedNumberLines(const std::string& text,
                                                                 const std::string& what) {
  std::map<std::string, std::vector<double>> numbers;
  for (const auto& [key, line] : ParseKeyedLines(text, what)) {
    numbers[key] = KeyedNumbers(line, key, what);
  }
  return numbers;
}

std::set<std::string> KeysOfLines(const std::string& text, KeySeparator separator) {
  std::set<std::string> keys;
  ForEachContentLine(text, [&](int, const std::string& line) {
    const size_t key_end = SplitKey(line, separator).first;
    if (key_end != std::string::npos) keys.insert(TrimRight(line.substr(0, key_end)));
  });
  return keys;
}

std::string ReadSmallTextFile(const std::string& path, const std::string& what,
                              std::uintmax_t max_bytes) {
  RequireReadableFile(path, what);
  std::error_code ec;
  if (std::filesystem::file_size(path, ec) > max_bytes) {
    throw Error(what + " '" + path + "' is larger than " + std::to_string(max_bytes >> 20) +
                " MB; it is not a " + what);
  }
  return ReadFileBytes(path, what);
}

}  // namespace regcal
