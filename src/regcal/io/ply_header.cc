// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/ply_header.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "regcal/core/error.h"
#include "regcal/io/atomic_file.h"

namespace regcal {
namespace internal {
namespace {

constexpr size_t kMaxHeaderBytes = 1 << 20;

bool ParsePlyType(const std::string& name, PlyType* type) {
  if (name == "char" || name == "int8") {
    *type = PlyType::kInt8;
  } else if (name == "uchar" || name == "uint8") {
    *type = PlyType::kUint8;
  } else if (name == "short" || name == "int16") {
    *type = PlyType::kInt16;
  } else if (name == "ushort" || name == "uint16") {
    *type = PlyType::kUint16;
  } else if (name == "int" || name == "int32") {
    *type = PlyType::kInt32;
  } else if (name == "uint" || name == "uint32") {
    *type = PlyType::kUint32;
  } else if (name == "float" || name == "float32") {
    *type = PlyType::kFloat32;
  } else if (name == "double" || name == "float64") {
    *type = PlyType::kFloat64;
  } else {
    return false;
  }
  return true;
}

bool ParseCount(const std::string& text, uint64_t* count) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long value = std::strtoull(text.c_str(), &end, 10);
  if (errno == ERANGE || *end != '\0') return false;
  *count = value;
  return true;
}

}  // namespace

int PlyTypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

uint64_t PlyElement::MinRecordBytes() const {
  uint64_t bytes = 0;
  for (const PlyProperty& p : properties) {
    bytes += static_cast<uint64_t>(PlyTypeSize(p.is_list ? p.count_type : p.type));
  }
  return bytes;
}

bool PlyElement::HasLists() const {
  for (const PlyProperty& p : properties) {
    if (p.is_list) return true;
  }
  return false;
}

int PlyElement::FindProperty(const std::string& property_name) const {
  for (size_t i = 0; i < properties.size(); ++i) {
    if (properties[i].name == property_name) return static_cast<int>(i);
  }
  return -1;
}

const PlyElement* PlyHeader::Find(const std::string& element_name) const {
  for (const PlyElement& e : elements) {
    if (e.name == element_name) return &e;
  }
  return nullptr;
}

bool LooksLikePly(const std::string& prefix) {
  return prefix.compare(0, 4, "ply\n") == 0 || prefix.compare(0, 5, "ply\r\n") == 0;
}

PlyHeader ReadPlyHeader(const std::string& path) {
  RequireReadableFile(path, "PLY file");
  std::ifstream in(path, std::ios::binary);
  PlyHeader header;
  std::error_code ec;
  header.file_size = std::filesystem::file_size(path, ec);

  auto fail = [&](int line_number, const std::string& what) {
    std::ostringstream s;
    s << "PLY file '" << path << "' has a malformed header";
    if (line_number > 0) s << " (line " << line_number << ")";
    s << ": " << what << "; re-export it as a standard PLY file";
    throw Error(s.str());
  };

  std::string line;
  int line_number = 0;
  uint64_t consumed = 0;
  bool have_format = false;
  bool ended = false;
  while (std::getline(in, line)) {
    ++line_number;
    consumed += line.size() + 1;  // getline dropped the '\n'
    if (consumed > kMaxHeaderBytes) fail(0, "no 'end_header' within its first 1 MB");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_number == 1) {
      if (line != "ply") {
        throw Error("'" + path + "' is not a PLY file (it does not start with 'ply'); give a " +
                    "PLY, PCD or KITTI .bin file");
      }
      continue;
    }
    std::istringstream tokens(line);
    std::string keyword;
    tokens >> keyword;
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") {
      ended = true;
      break;
    }
    if (keyword == "format") {
      std::string format, version;
      tokens >> format >> version;
      if (format == "ascii") {
        header.format = PlyFormat::kAscii;
      } else if (format == "binary_little_endian") {
        header.format = PlyFormat::kBinaryLittleEndian;
      } else if (format == "binary_big_endian") {
        header.format = PlyFormat::kBinaryBigEndian;
      } else {
        fail(line_number, "unknown format '" + format + "'");
      }
      have_format = true;
    } else if (keyword == "element") {
      PlyElement element;
      std::string count_text, extra;
      tokens >> element.name >> count_text;
      if (element.name.empty() || !ParseCount(count_text, &element.count) || (tokens >> extra)) {
        fail(line_number, "expected 'element <name> <count>', got '" + line + "'");
      }
      header.elements.push_back(element);
    } else if (keyword == "property") {
      if (header.elements.empty()) fail(line_number, "a property comes before any element");
      PlyProperty property;
      std::string type_name;
      tokens >> type_name;
      if (type_name == "list") {
        std::string count_type, item_type;
        tokens >> count_type >> item_type >> property.name;
        property.is_list = true;
        if (!ParsePlyType(count_type, &property.count_type) ||
            !ParsePlyType(item_type, &property.type) || property.name.empty()) {
          fail(line_number,
               "expected 'property list <count type> <item type> <name>', got '" + line + "'");
        }
        if (property.count_type == PlyType::kFloat32 || property.count_type == PlyType::kFloat64) {
          fail(line_number, "a list count must have an integer type");
        }
      } else {
        tokens >> property.name;
        if (!ParsePlyType(type_name, &property.type) || property.name.empty()) {
          fail(line_number,
               "expected 'property <type> <name>' with a PLY type, got '" + line + "'");
        }
      }
      header.elements.back().properties.push_back(property);
    } else {
      fail(line_number, "unknown keyword '" + keyword + "'");
    }
  }
  if (line_number == 0) {
    throw Error("PLY file '" + path + "' is empty; give a PLY file with vertices");
  }
  if (!ended) fail(0, "the header ends before 'end_header' (the file is truncated)");
  if (!have_format) fail(0, "no 'format' line");
  header.body_offset = consumed;
  return header;
}

void CheckPlyBodySize(const PlyHeader& header, const std::string& path) {
  const uint64_t available =
      header.file_size > header.body_offset ? header.file_size - header.body_offset : 0;
  // Long double: counts up to 2^64 times record sizes must not overflow.
  long double needed = 0.0L;
  std::ostringstream claims;
  for (const PlyElement& e : header.elements) {
    if (e.count > 0 && e.properties.empty()) {
      // Records of no bytes: any count "fits", and reading them would loop
      // `count` times over nothing.
      std::ostringstream s;
      s << "PLY file '" << path << "' has a malformed header: element '" << e.name << "' has "
        << e.count << " records but no properties; re-export it as a standard PLY file";
      throw Error(s.str());
    }
    const long double per_record =
        header.format == PlyFormat::kAscii ? 2.0L : static_cast<long double>(e.MinRecordBytes());
    needed += per_record * static_cast<long double>(e.count);
    if (e.count > 0) claims << (claims.tellp() > 0 ? ", " : "") << e.count << " " << e.name;
  }
  if (needed <= static_cast<long double>(available)) return;
  std::ostringstream s;
  s << "PLY file '" << path << "': its header announces " << claims.str();
  if (needed > 2.0L * static_cast<long double>(available) + 1024.0L) {
    s << ", which cannot fit in the " << available << " bytes that follow the header; the "
      << "header is corrupt, re-export the file";
  } else {
    s << " (at least " << static_cast<unsigned long long>(needed) << " bytes) but only "
      << available << " bytes follow the header; the file is truncated, copy it again";
  }
  throw Error(s.str());
}

PlyBodyReader::PlyBodyReader(const std::string& bytes, const PlyHeader& header,
                             const std::string& path)
    : bytes_(bytes), pos_(header.body_offset), format_(header.format), path_(path) {}

void PlyBodyReader::SetContext(const std::string& element, uint64_t record) {
  element_ = element;
  record_ = record;
}

double PlyBodyReader::Read(PlyType type) {
  return format_ == PlyFormat::kAscii ? ReadAscii(type) : ReadBinary(type);
}

uint64_t PlyBodyReader::ReadListLength(const PlyProperty& property) {
  const double value = Read(property.count_type);
  if (!(value >= 0.0)) Fail("has a negative list length");
  const double item_bytes = format_ == PlyFormat::kAscii ? 2.0 : PlyTypeSize(property.type);
  const double remaining = static_cast<double>(bytes_.size() - std::min(pos_, bytes_.size()));
  if (value * item_bytes > remaining + item_bytes) {
    if (value * item_bytes <= 2.0 * remaining + 1024.0) Truncated();
    std::ostringstream s;
    s << "has a list of " << std::fixed << std::setprecision(0) << value
      << " items, more than the rest of the file can hold (corrupt)";
    Fail(s.str());
  }
  return static_cast<uint64_t>(value);
}

void PlyBodyReader::Fail(const std::string& what) const {
  std::ostringstream s;
  s << "PLY file '" << path_ << "': " << element_ << " " << record_ << " " << what
    << "; re-export the file";
  throw Error(s.str());
}

void PlyBodyReader::Truncated() const {
  std::ostringstream s;
  s << "PLY file '" << path_ << "' ends inside " << element_ << " " << record_
    << "; the file is truncated, copy it again";
  throw Error(s.str());
}

double PlyBodyReader::ReadAscii(PlyType type) {
  while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_]))) ++pos_;
  if (pos_ >= bytes_.size()) Truncated();
  size_t end = pos_;
  while (end < bytes_.size() && !std::isspace(static_cast<unsigned char>(bytes_[end]))) ++end;
  const char* first = bytes_.data() + pos_;
  if (*first == '+') ++first;
  double value = 0.0;
  const auto result = std::from_chars(first, bytes_.data() + end, value);
  const std::string token = bytes_.substr(pos_, std::min<size_t>(end - pos_, 30));
  pos_ = end;
  if (result.ec != std::errc() || result.ptr != bytes_.data() + end) {
    Fail("holds '" + token + "' where a number is expected");
  }
  if (type != PlyType::kFloat32 && type != PlyType::kFloat64 && value != std::floor(value)) {
    Fail("holds '" + token + "' where an integer is expected");
  }
  return value;
}

template <typename T>
double PlyBodyReader::Decode() {
  char raw[sizeof(T)];
  std::memcpy(raw, bytes_.data() + pos_, sizeof(T));
  pos_ += sizeof(T);
  const bool file_little = format_ == PlyFormat::kBinaryLittleEndian;
  if (file_little != kHostIsLittleEndian) {
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
  }
  T value;
  std::memcpy(&value, raw, sizeof(T));
  return static_cast<double>(value);
}

double PlyBodyReader::ReadBinary(PlyType type) {
  const size_t size = static_cast<size_t>(PlyTypeSize(type));
  if (pos_ + size > bytes_.size()) Truncated();
  switch (type) {
    case PlyType::kInt8:
      return Decode<int8_t>();
    case PlyType::kUint8:
      return Decode<uint8_t>();
    case PlyType::kInt16:
      return Decode<int16_t>();
    case PlyType::kUint16:
      return Decode<uint16_t>();
    case PlyType::kInt32:
      return Decode<int32_t>();
    case PlyType::kUint32:
      return Decode<uint32_t>();
    case PlyType::kFloat32:
      return Decode<float>();
    case PlyType::kFloat64:
      return Decode<double>();
  }
  return 0.0;
}

}  // namespace internal
}  // namespace regcal
