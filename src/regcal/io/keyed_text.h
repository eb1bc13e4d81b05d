// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Internal to io/: text files of "KEY: values" lines (CalibAnything's
// calib.txt, KITTI's calibration files). They are simple key / number text,
// so a hand parser reads them (no Debian package is needed for this).
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace regcal {

struct KeyedLine {
  int line_number = 0;
  std::string values;  // the text after the first ':'
};
using KeyedLines = std::map<std::string, KeyedLine>;

// How a line's key ends: at its first ':' only, or also at the first blank
// of a line without ':' whose first word is a name (KITTI's tracking
// benchmark writes "R_rect v..." and "Tr_velo_cam v..." beside "P2: v...").
enum class KeySeparator { kColon, kColonOrBlank };

// The "KEY: values" lines of `text`, by key; blank lines and '#' comments are
// skipped. `what` names the document in messages ("KITTI calibration file
// 'x'"). Throws regcal::Error on a line without a key and on a key given twice.
KeyedLines ParseKeyedLines(const std::string& text, const std::string& what,
                           KeySeparator separator = KeySeparator::kColon);

// The numbers of `line` (key `key`), every one finite; throws naming the line
// and the token otherwise.
std::vector<double> KeyedNumbers(const KeyedLine& line, const std::string& key,
                                 const std::string& what);

// Every line of `text` as numbers, by key (a file whose values are all numbers).
std::map<std::string, std::vector<double>> ParseKeyedNumberLines(const std::string& text,
                                                                 const std::string& what);

// The keys of the lines of `text` that have one (never throws): enough to
// recognise a format.
std::set<std::string> KeysOfLines(const std::string& text,
                                  KeySeparator separator = KeySeparator::kColon);

// The whole file; throws regcal::Error naming it (as `what`) when it is
// missing, unreadable or larger than `max_bytes`.
std::string ReadSmallTextFile(const std::string& path, const std::string& what,
                              std::uintmax_t max_bytes);

}  // namespace regcal
