// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/ply_header.h"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "regcal/core/error.h"
#include "regcal/io/io_test_util.h"

namespace regcal {
namespace internal {
namespace {

using test::ErrorMessage;
using test::TempDir;
using test::WriteFile;

TEST(PlyHeader, BinaryHeaderGivesElementsPropertiesAndTheBodyOffset) {
  TempDir dir;
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment made by hand\nobj_info none\n"
      "element vertex 2\nproperty float x\nproperty float32 y\nproperty double z\n"
      "property uchar intensity\nelement face 1\nproperty list uchar int vertex_indices\n"
      "end_header\n";
  const std::string body(2 * (4 + 4 + 8 + 1) + 1 + 3 * 4, '\0');
  WriteFile(dir / "a.ply", header + body);
  const PlyHeader h = ReadPlyHeader(dir / "a.ply");
  EXPECT_EQ(h.format, PlyFormat::kBinaryLittleEndian);
  EXPECT_EQ(h.body_offset, header.size());
  EXPECT_EQ(h.file_size, header.size() + body.size());
  ASSERT_EQ(h.elements.size(), 2u);
  const PlyElement* vertex = h.Find("vertex");
  ASSERT_NE(vertex, nullptr);
  EXPECT_EQ(vertex->count, 2u);
  ASSERT_EQ(vertex->properties.size(), 4u);
  EXPECT_EQ(vertex->properties[2].type, PlyType::kFloat64);
  EXPECT_EQ(vertex->properties[3].type, PlyType::kUint8);
  EXPECT_EQ(vertex->FindProperty("z"), 2);
  EXPECT_EQ(vertex->FindProperty("w"), -1);
  EXPECT_EQ(vertex->MinRecordBytes(), 4u + 4u + 8u + 1u);
  EXPECT_FALSE(vertex->HasLists());
  const PlyElement* face = h.Find("face");
  ASSERT_NE(face, nullptr);
  ASSERT_TRUE(face->HasLists());
  EXPECT_TRUE(face->properties[0].is_list);
  EXPECT_EQ(face->properties[0].count_type, PlyType::kUint8);
  EXPECT_EQ(face->properties[0].type, PlyType::kInt32);
  EXPECT_EQ(face->MinRecordBytes(), 1u);  // an empty list
  EXPECT_EQ(h.Find("edge"), nullptr);
  EXPECT_NO_THROW(CheckPlyBodySize(h, dir / "a.ply"));
}

TEST(PlyHeader, AsciiAndCrlfHeadersAreRead) {
  TempDir dir;
  const std::string header =
      "ply\r\nformat ascii 1.0\r\nelement vertex 1\r\nproperty float x\r\nend_header\r\n";
  WriteFile(dir / "a.ply", header + "1.5\r\n");
  const PlyHeader h = ReadPlyHeader(dir / "a.ply");
  EXPECT_EQ(h.format, PlyFormat::kAscii);
  EXPECT_EQ(h.body_offset, header.size());
  ASSERT_EQ(h.elements.size(), 1u);
  EXPECT_EQ(h.elements[0].properties[0].name, "x");
  EXPECT_TRUE(LooksLikePly(header));
  EXPECT_TRUE(LooksLikePly("ply\nformat"));
  EXPECT_FALSE(LooksLikePly("VERSION 0.7\n"));
  EXPECT_FALSE(LooksLikePly("pl"));
}

// Each malformed header: one error naming the file and what is wrong.
TEST(PlyHeader, MalformedHeadersGiveOneClearErrorEach) {
  TempDir dir;
  const std::string end = "end_header\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "is empty"},
      {"VERSION 0.7\n", "is not a PLY file"},
      {"ply\nformat binary_middle_endian 1.0\n" + end, "unknown format 'binary_middle_endian'"},
      {"ply\nformat ascii 1.0\nproperty float x\n" + end, "a property comes before any element"},
      {"ply\nformat ascii 1.0\nelement vertex\n" + end, "expected 'element <name> <count>'"},
      {"ply\nformat ascii 1.0\nelement vertex -3\n" + end, "expected 'element <name> <count>'"},
      {"ply\nformat ascii 1.0\nelement vertex 99999999999999999999999\n" + end,
       "expected 'element <name> <count>'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\n" + end,
       "expected 'property <type> <name>' with a PLY type"},
      {"ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\n" + end,
       "a list count must have an integer type"},
      {"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int\n" + end,
       "expected 'property list <count type> <item type> <name>'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nvertex_count 3\n" + end,
       "unknown keyword 'vertex_count'"},
      {"ply\nelement vertex 1\nproperty float x\n" + end, "no 'format' line"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n",
       "the header ends before 'end_header'"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string path = dir / ("bad" + std::to_string(i) + ".ply");
    WriteFile(path, cases[i].first);
    const std::string message = ErrorMessage([&]() { ReadPlyHeader(path); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find(cases[i].second), std::string::npos)
        << "case " << i << ": expected \"" << cases[i].second << "\" in: " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
  }
  // A header line that names its line number.
  const std::string path = dir / "line.ply";
  WriteFile(path, "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\n" + end);
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadPlyHeader(path); }), "(line 4)");
  // A header without end_header in its first megabyte.
  WriteFile(path, "ply\nformat ascii 1.0\n" + std::string(1 << 20, 'c') + "\n");
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadPlyHeader(path); }), "no 'end_header' within");
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadPlyHeader(dir / "missing.ply"); }), "missing.ply");
}

// A body too short for the counts: truncated when it could be a cut copy,
// corrupt when the counts are far beyond the file.
TEST(PlyHeader, BodySizeCheckTellsATruncatedFileFromACorruptHeader) {
  TempDir dir;
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  const std::string path = dir / "a.ply";
  WriteFile(path, header + std::string(10 * 12 - 1, '\0'));
  std::string message = ErrorMessage([&]() { CheckPlyBodySize(ReadPlyHeader(path), path); });
  EXPECT_CONTAINS(message, "10 vertex");
  EXPECT_CONTAINS(message, "the file is truncated");
  const std::string huge =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1000000\n"
      "property float x\nend_header\n";
  WriteFile(path, huge + std::string(12, '\0'));
  message = ErrorMessage([&]() { CheckPlyBodySize(ReadPlyHeader(path), path); });
  EXPECT_CONTAINS(message, "1000000 vertex");
  EXPECT_CONTAINS(message, "header is corrupt");
  // Records of no bytes cannot be checked against the size: refused.
  WriteFile(path, "ply\nformat ascii 1.0\nelement junk 5\nend_header\n");
  EXPECT_CONTAINS(ErrorMessage([&]() { CheckPlyBodySize(ReadPlyHeader(path), path); }),
                  "element 'junk' has 5 records but no properties");
}

// The body reader decodes either byte order and names the element and
// record where a file ends early. (It keeps references to the bytes and the
// path: both outlive it here.)
TEST(PlyHeader, BodyReaderDecodesBothByteOrdersAndNamesWhereItEnds) {
  PlyHeader h;
  h.format = PlyFormat::kBinaryBigEndian;
  h.body_offset = 0;
  const std::string big("\x3f\xc0\x00\x00\x01\x02", 6);  // 1.5f, then int16 0x0102
  const std::string big_path = "big.ply", little_path = "little.ply", ascii_path = "a.ply";
  PlyBodyReader reader(big, h, big_path);
  EXPECT_EQ(reader.Read(PlyType::kFloat32), 1.5);
  EXPECT_EQ(reader.Read(PlyType::kInt16), 258.0);
  reader.SetContext("vertex", 7);
  const std::string message = ErrorMessage([&]() { reader.Read(PlyType::kUint8); });
  EXPECT_CONTAINS(message, "big.ply");
  EXPECT_CONTAINS(message, "ends inside vertex 7");
  h.format = PlyFormat::kBinaryLittleEndian;
  const std::string little("\x00\x00\xc0\x3f", 4);
  EXPECT_EQ(PlyBodyReader(little, h, little_path).Read(PlyType::kFloat32), 1.5);
  h.format = PlyFormat::kAscii;
  const std::string ascii = " 2 -3.25 x";
  PlyBodyReader text(ascii, h, ascii_path);
  EXPECT_EQ(text.Read(PlyType::kInt32), 2.0);
  EXPECT_EQ(text.Read(PlyType::kFloat64), -3.25);
  EXPECT_CONTAINS(ErrorMessage([&]() { text.Read(PlyType::kFloat32); }),
                  "holds 'x' where a number is expected");
}

}  // namespace
}  // namespace internal
}  // namespace regcal
