// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/mask_io.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "regcal/io/atomic_file.h"
#include "regcal/io/io_test_util.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;
using test::ErrorMessage;
using test::TempDir;

cv::Mat1b MakeMask() {
  cv::Mat1b mask = cv::Mat1b::zeros(48, 64);
  cv::circle(mask, cv::Point(30, 20), 12, cv::Scalar(255), cv::FILLED);
  mask(5, 60) = 255;
  return mask;
}

TEST(MaskIo, PngRoundTripIsExact) {
  TempDir dir;
  const cv::Mat1b mask = MakeMask();
  WriteMaskPng(dir / "m.png", mask);
  const cv::Mat1b back = ReadMask(dir / "m.png", 64, 48);
  ASSERT_EQ(back.size(), mask.size());
  EXPECT_EQ(cv::countNonZero(back != mask), 0);
}

TEST(MaskIo, AnyNonzeroValueIsInside) {
  TempDir dir;
  cv::Mat1b grey = cv::Mat1b::zeros(10, 10);
  grey(2, 3) = 1;
  grey(7, 7) = 200;
  cv::imwrite(dir / "grey.png", grey);
  const cv::Mat1b mask = ReadMask(dir / "grey.png", 0, 0);  // size not checked
  EXPECT_EQ(cv::countNonZero(mask), 2);
  EXPECT_EQ(mask(2, 3), 255);
  EXPECT_EQ(mask(7, 7), 255);
}

TEST(MaskIo, LabelImageSelectsOneValue) {
  TempDir dir;
  cv::Mat_<uint16_t> labels = cv::Mat_<uint16_t>::zeros(20, 30);
  labels(cv::Rect(0, 0, 10, 10)) = 3;
  labels(cv::Rect(10, 0, 5, 4)) = 300;  // needs 16 bits
  cv::imwrite(dir / "labels.png", labels);
  EXPECT_EQ(cv::countNonZero(ReadMask(dir / "labels.png", 30, 20, 3)), 100);
  EXPECT_EQ(cv::countNonZero(ReadMask(dir / "labels.png", 30, 20, 300)), 20);
  const std::string message = ErrorMessage([&]() { ReadMask(dir / "labels.png", 30, 20, 4); });
  EXPECT_CONTAINS(message, dir / "labels.png");
  EXPECT_CONTAINS(message, "no pixel of label 4");
}

TEST(MaskIo, WrongSizeIsRefused) {
  TempDir dir;
  WriteMaskPng(dir / "m.png", MakeMask());
  const std::string message = ErrorMessage([&]() { ReadMask(dir / "m.png", 640, 480); });
  EXPECT_CONTAINS(message, dir / "m.png");
  EXPECT_CONTAINS(message, "64x48");
  EXPECT_CONTAINS(message, "640x480");
}

TEST(MaskIo, EmptyMaskIsRefused) {
  TempDir dir;
  WriteMaskPng(dir / "empty.png", cv::Mat1b::zeros(8, 8));
  const std::string message = ErrorMessage([&]() { ReadMask(dir / "empty.png", 8, 8); });
  EXPECT_CONTAINS(message, dir / "empty.png");
  EXPECT_CONTAINS(message, "empty (no nonzero pixel)");
}

TEST(MaskIo, MissingAndUnreadableFilesAreRefused) {
  TempDir dir;
  std::string message = ErrorMessage([&]() { ReadMask(dir / "none.png", 8, 8); });
  EXPECT_CONTAINS(message, dir / "none.png");
  EXPECT_CONTAINS(message, "does not exist");
  test::WriteFile(dir / "text.png", "this is not a png");
  message = ErrorMessage([&]() { ReadMask(dir / "text.png", 8, 8); });
  EXPECT_CONTAINS(message, dir / "text.png");
  EXPECT_CONTAINS(message, "not a PNG file");
}

TEST(MaskIo, WriteImageUsesTheExtension) {
  TempDir dir;
  cv::Mat3b image(16, 16, cv::Vec3b(10, 200, 30));
  WriteImage(dir / "a.jpg", image);
  WriteImage(dir / "a.png", image);
  const std::string jpg = test::ReadFile(dir / "a.jpg");
  const std::string png = test::ReadFile(dir / "a.png");
  EXPECT_EQ(jpg.substr(0, 2), "\xFF\xD8");
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_EQ(cv::imread(dir / "a.png").at<cv::Vec3b>(3, 3), cv::Vec3b(10, 200, 30));
  EXPECT_CONTAINS(ErrorMessage([&]() { WriteImage(dir / "a.nope", image); }), "a.nope");
  EXPECT_FALSE(fs::exists(dir / "a.nope"));
  EXPECT_CONTAINS(ErrorMessage([&]() { WriteImage(dir / "noext", image); }), "extension");
}

// A PNG whose IHDR claims width x height (the rest of a small valid file).
std::string PngClaiming(uint32_t width, uint32_t height) {
  std::vector<uchar> bytes;
  cv::imencode(".png", cv::Mat1b(8, 8, uchar{255}), bytes);
  std::string png(bytes.begin(), bytes.end());
  for (int i = 0; i < 4; ++i) {
    png[16 + i] = static_cast<char>(width >> (24 - 8 * i));
    png[20 + i] = static_cast<char>(height >> (24 - 8 * i));
  }
  return png;
}

TEST(MaskIo, HugePngHeaderIsRefusedBeforeDecoding) {
  TempDir dir;
  const std::string path = dir / "huge.png";
  test::WriteFile(path, PngClaiming(100000, 100000));
  std::string message = ErrorMessage([&]() { ReadMask(path, 0, 0); });
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "claims 100000x100000 pixels, beyond the limit");
  test::WriteFile(path, PngClaiming(20000, 20001));
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadMask(path, 0, 0); }), "beyond the limit");
  // Within the per-side limit but not in all (4e8 pixels).
  // 20000 x 20000 = 4e8 is within the limits, but a 100-byte file cannot
  // hold 4e8 pixels (deflate packs at most 1032:1).
  test::WriteFile(path, PngClaiming(20000, 20000));
  message = ErrorMessage([&]() { ReadMask(path, 0, 0); });
  EXPECT_CONTAINS(message, "which its");
  EXPECT_CONTAINS(message, "cannot hold");
  test::WriteFile(path, PngClaiming(0, 10));
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadMask(path, 0, 0); }), "claims 0x10");
  test::WriteFile(path, PngClaiming(8, 8).substr(0, 20));
  EXPECT_CONTAINS(ErrorMessage([&]() { ReadMask(path, 0, 0); }), "no IHDR chunk");
  // The control: the same file with its true size reads.
  test::WriteFile(path, PngClaiming(8, 8));
  EXPECT_EQ(cv::countNonZero(ReadMask(path, 8, 8)), 64);
}

TEST(MaskFolder, ReadsEveryPngInNameOrderCroppedToItsBox) {
  TempDir dir;
  std::vector<cv::Mat1b> written;
  for (int k = 0; k < 5; ++k) {
    cv::Mat1b mask = cv::Mat1b::zeros(48, 64);
    cv::rectangle(mask, cv::Rect(3 + 9 * k, 2 + 5 * k, 6 + k, 4 + 2 * k), cv::Scalar(255),
                  cv::FILLED);
    written.push_back(mask);
    WriteMaskPng(dir / ("m" + std::to_string(4 - k) + ".png"), mask);  // names reverse the order
  }
  cv::imwrite(dir / "empty.png", cv::Mat1b::zeros(48, 64));
  WriteTextFileAtomically(dir / "notes.txt", "not a mask");
  std::vector<std::string> names, skipped;
  std::vector<CompactMask> masks;
  ReadMaskFolder(dir.path().string(), 64, 48, &names, &masks, &skipped);
  ASSERT_EQ(names, (std::vector<std::string>{"m0", "m1", "m2", "m3", "m4"}));
  ASSERT_EQ(masks.size(), 5u);
  ASSERT_EQ(skipped.size(), 1u);
  EXPECT_CONTAINS(skipped[0], "empty.png");
  for (int k = 0; k < 5; ++k) {
    const cv::Mat1b& truth = written[4 - k];
    EXPECT_EQ(masks[k].box(), cv::boundingRect(truth)) << names[k];
    EXPECT_EQ(masks[k].bytes(), static_cast<size_t>(cv::boundingRect(truth).area()));
    EXPECT_EQ(cv::countNonZero(masks[k].Full() != truth), 0) << names[k];
  }
}

TEST(MaskFolder, NamesTheFolderOrTheFirstBadFile) {
  TempDir dir;
  std::vector<std::string> names;
  std::vector<CompactMask> masks;
  EXPECT_CONTAINS(
      ErrorMessage([&]() { ReadMaskFolder(dir / "missing", 64, 48, &names, &masks, nullptr); }),
      "does not exist");
  std::filesystem::create_directories(dir / "none");
  EXPECT_CONTAINS(
      ErrorMessage([&]() { ReadMaskFolder(dir / "none", 64, 48, &names, &masks, nullptr); }),
      "holds no PNG file");
  std::filesystem::create_directories(dir / "bad");
  WriteMaskPng(dir / "bad/a.png", MakeMask());
  cv::imwrite(dir / "bad/b.png", cv::Mat1b(24, 32, uchar{255}));  // another size
  WriteTextFileAtomically(dir / "bad/c.png", "not a png");
  const std::string message =
      ErrorMessage([&]() { ReadMaskFolder(dir / "bad", 64, 48, &names, &masks, nullptr); });
  EXPECT_CONTAINS(message, "b.png");
  EXPECT_CONTAINS(message, "32x24");
  EXPECT_CONTAINS(message, "64x48");
}

}  // namespace
}  // namespace regcal
