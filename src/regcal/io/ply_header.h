// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Internal to io/: the header of a PLY file, parsed without reading the body,
// so that clouds and meshes can be checked against the file size before any
// allocation that the header's counts would drive.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace regcal {
namespace internal {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };
enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

// Bytes of one value of `type` in a binary body.
int PlyTypeSize(PlyType type);

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  // of the value, or of the list items
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;  // lists only
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
  // Bytes of one record in a binary body, counting each list as empty.
  uint64_t MinRecordBytes() const;
  bool HasLists() const;
  // Index of the property called `name`, or -1.
  int FindProperty(const std::string& name) const;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  uint64_t body_offset = 0;  // first byte after "end_header\n"
  uint64_t file_size = 0;
  // The element called `name`, or nullptr.
  const PlyElement* Find(const std::string& name) const;
};

// True when `prefix` (the first bytes of a file) starts with the PLY magic.
bool LooksLikePly(const std::string& prefix);

// Reads and parses the header of `path` (at most 1 MB of it). Throws
// regcal::Error naming the file when it is not a PLY file or the header is
// malformed (unknown format or type, property before any element, no
// end_header, ...).
PlyHeader ReadPlyHeader(const std::string& path);

// Refuses a header whose element counts cannot fit in the file: binary bodies
// must hold at least count * MinRecordBytes() bytes, ascii bodies at least two
// bytes per record. Distinguishes an absurd count (a corrupt header) from a
// body that is merely too short (a truncated file).
void CheckPlyBodySize(const PlyHeader& header, const std::string& path);

// Sequential reader of the values of a PLY body (ascii tokens or binary
// values of either byte order), bounds-checked: running past the end throws
// a "truncated" error naming the element and record. Used for meshes and
// clouds alike, so that PCL's PLY parser never sees a file (it asserts, i.e.
// aborts, on records it did not expect; found by fuzz_ply_cloud).
class PlyBodyReader {
 public:
  // `bytes` is the whole file; reading starts at header.body_offset. The
  // reader keeps references to `bytes` and `path`, which must outlive it
  // (temporaries are refused at compile time).
  PlyBodyReader(const std::string& bytes, const PlyHeader& header, const std::string& path);
  PlyBodyReader(std::string&& bytes, const PlyHeader& header, const std::string& path) = delete;
  PlyBodyReader(const std::string& bytes, const PlyHeader& header, std::string&& path) = delete;

  // Names the element and record in messages.
  void SetContext(const std::string& element, uint64_t record);

  double Read(PlyType type);

  // A list length; refuses lengths that cannot fit in the rest of the file.
  uint64_t ReadListLength(const PlyProperty& property);

  [[noreturn]] void Fail(const std::string& what) const;

 private:
  [[noreturn]] void Truncated() const;
  double ReadAscii(PlyType type);
  template <typename T>
  double Decode();
  double ReadBinary(PlyType type);

  const std::string& bytes_;
  size_t pos_;
  PlyFormat format_;
  const std::string& path_;
  std::string element_ = "header";
  uint64_t record_ = 0;
};

constexpr bool kHostIsLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

// Appends the bytes of `value` to `out` in little-endian order.
template <typename T>
void AppendLittleEndian(T value, std::string* out) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (!kHostIsLittleEndian) {
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  }
  out->append(bytes, sizeof(T));
}

}  // namespace internal
}  // namespace regcal
