// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/ocam_io.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "regcal/core/error.h"

namespace regcal {
namespace {

constexpr size_t kMaxFileBytes = 1u << 20;

struct NumberLine {
  int line_number = 0;
  std::vector<double> values;
};

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool ParseNumber(const std::string& token, double* value) {
  const char* first = token.data() + (!token.empty() && token[0] == '+' ? 1 : 0);
  const char* last = token.data() + token.size();
  const auto result = std::from_chars(first, last, *value);
  return result.ec == std::errc() && result.ptr == last && std::isfinite(*value);
}

// The non-blank, non-comment lines as numbers. With `source` empty, returns
// false on a malformed number instead of throwing.
bool SplitNumberLines(const std::string& text, const std::string& source,
                      std::vector<NumberLine>* lines) {
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line_number == 1 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
    const size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    NumberLine numbers;
    numbers.line_number = line_number;
    std::istringstream tokens(line);
    for (std::string token; tokens >> token;) {
      double value = 0.0;
      if (!ParseNumber(token, &value)) {
        if (source.empty()) return false;
        throw Error("OCamCalib file '" + source + "', line " + std::to_string(line_number) + ": '" +
                    token.substr(0, 40) + "' is not a finite number");
      }
      numbers.values.push_back(value);
    }
    lines->push_back(numbers);
  }
  return true;
}

constexpr const char* kLineName[5] = {"cam2world polynomial (count, then a0 a1 ...)",
                                      "world2cam polynomial (count, then its coefficients)",
                                      "centre (row column)", "affine parameters (c d e)",
                                      "image size (height width)"};

bool IsWholeNumber(double v, double lo, double hi) {
  return v == std::floor(v) && v >= lo && v <= hi;
}

// Why `lines` is not a calib_results.txt, or "" when it is one.
std::string StructureProblem(const std::vector<NumberLine>& lines) {
  for (size_t i = 0; i < 5; ++i) {
    if (i >= lines.size()) {
      return std::string("it is truncated: it ends before the line of the ") + kLineName[i] +
             "; a calib_results.txt holds five lines of numbers after its '#' headers";
    }
    const NumberLine& l = lines[i];
    const std::string where =
        "line " + std::to_string(l.line_number) + ", the " + kLineName[i] + ",";
    const std::vector<double>& v = l.values;
    if (i < 2) {
      if (v.empty() || !IsWholeNumber(v[0], 1, OcamModel::kMaxCoefficients)) {
        return where + " must start with its coefficient count, a whole number 1.." +
               std::to_string(OcamModel::kMaxCoefficients);
      }
      const size_t count = static_cast<size_t>(v[0]);
      if (v.size() - 1 != count) {
        return where + " says " + std::to_string(count) + " coefficients but holds " +
               std::to_string(v.size() - 1);
      }
    } else {
      const size_t expected = i == 3 ? 3 : 2;
      if (v.size() != expected) {
        return where + " holds " + std::to_string(v.size()) + " numbers, not " +
               std::to_string(expected);
      }
      if (i == 4 && !(IsWholeNumber(v[0], 1, 100000) && IsWholeNumber(v[1], 1, 100000))) {
        return where + " must hold two whole numbers of pixels (1..100000)";
      }
    }
  }
  if (lines.size() > 5) {
    return "line " + std::to_string(lines[5].line_number) +
           " holds numbers after the image size line; a calib_results.txt has five lines of "
           "numbers";
  }
  return "";
}

}  // namespace

bool LooksLikeOcamCalibResults(const std::string& text) {
  if (Lower(text).find("polynomial coefficients for the direct mapping function") !=
      std::string::npos) {
    return true;
  }
  std::vector<NumberLine> lines;
  if (!SplitNumberLines(text, "", &lines)) return false;
  return StructureProblem(lines).empty();
}

Camera ParseOcamCalibResults(const std::string& text, const std::string& source) {
  std::vector<NumberLine> lines;
  SplitNumberLines(text, source, &lines);
  const std::string problem = StructureProblem(lines);
  if (!problem.empty()) throw Error("OCamCalib file '" + source + "': " + problem);
  const std::vector<double> pol(lines[0].values.begin() + 1, lines[0].values.end());
  const std::vector<double> invpol(lines[1].values.begin() + 1, lines[1].values.end());
  const double xc = lines[2].values[0], yc = lines[2].values[1];
  const double c = lines[3].values[0], d = lines[3].values[1], e = lines[3].values[2];
  const int height = static_cast<int>(lines[4].values[0]);
  const int width = static_cast<int>(lines[4].values[1]);
  CheckOcamAffine(c, d, e, "OCamCalib file '" + source + "'");
  Camera camera;
  try {
    camera = Camera::Ocam(width, height, pol, invpol, xc, yc, c, d, e);
  } catch (const Error& error) {
    throw Error("OCamCalib file '" + source + "': " + error.what());
  }
  camera.Validate(source);
  const double invpol_error = OcamModel::InversePolyMaxErrorPx(camera.params.data());
  if (!(invpol_error <= 1.0)) {
    std::ostringstream s;
    s.precision(3);
    s << "OCamCalib file '" << source << "': its inverse polynomial (world2cam) disagrees with "
      << "the cam2world polynomial by up to " << invpol_error << " px; regcal projects with the "
      << "exact inverse of the cam2world polynomial, so the pixels differ from OCamCalib's "
      << "world2cam by that much";
    Warn(s.str());
  }
  return camera;
}

Camera ReadOcamCalibResults(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw Error("OCamCalib file '" + path + "' does not exist or cannot be read; check the path");
  }
  std::string text;
  char buffer[4096];
  while (in.read(buffer, sizeof(buffer)) || in.gcount() > 0) {
    text.append(buffer, static_cast<size_t>(in.gcount()));
    if (text.size() > kMaxFileBytes) {
      throw Error("OCamCalib file '" + path + "' is larger than 1 MB; it is not a " +
                  "calib_results.txt");
    }
  }
  if (in.bad()) throw Error("OCamCalib file '" + path + "' could not be read");
  return ParseOcamCalibResults(text, path);
}

void CheckOcamAffine(double c, double d, double e, const std::string& source) {
  const double det = c - d * e;
  if (!(det >= 0.5 && det <= 2.0) || !(std::abs(d) <= 1.0 && std::abs(e) <= 1.0)) {
    std::ostringstream s;
    s << source << ": the affine parameters c d e = " << c << " " << d << " " << e
      << " are far from the identity (c - d e = " << det << ", expected near 1, and |d|, |e| "
      << "<= 1); check the file";
    throw Error(s.str());
  }
}

}  // namespace regcal
