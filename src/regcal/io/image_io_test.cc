// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/image_io.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <string>

#include "regcal/io/atomic_file.h"
#include "regcal/io/io_test_util.h"

namespace regcal {
namespace {

using test::ErrorMessage;
using test::TempDir;

Camera SizedCamera(int width, int height) {
  Camera camera;
  camera.width = width;
  camera.height = height;
  return camera;
}

TEST(ImageIo, DecodesColourAndGreyAsBgr) {
  TempDir dir;
  cv::Mat3b colour(20, 30, cv::Vec3b(10, 20, 30));
  cv::imwrite(dir / "c.png", colour);
  cv::imwrite(dir / "g.png", cv::Mat1b(20, 30, uchar{77}));
  const cv::Mat3b c = DecodeImage(dir / "c.png");
  ASSERT_EQ(c.size(), cv::Size(30, 20));
  EXPECT_EQ(c(5, 5), cv::Vec3b(10, 20, 30));
  const cv::Mat3b g = DecodeImage(dir / "g.png");
  EXPECT_EQ(g(5, 5), cv::Vec3b(77, 77, 77));
}

TEST(ImageIo, NamesAMissingOrUndecodableFile) {
  TempDir dir;
  EXPECT_CONTAINS(ErrorMessage([&]() { DecodeImage(dir / "missing.jpg"); }), "missing.jpg");
  WriteTextFileAtomically(dir / "bad.jpg", "not an image");
  const std::string message = ErrorMessage([&]() { DecodeImage(dir / "bad.jpg"); });
  EXPECT_CONTAINS(message, "bad.jpg");
  EXPECT_CONTAINS(message, "cannot be decoded");
}

TEST(ImageIo, CameraImageOfAnotherSizeIsRefusedNamingBoth) {
  TempDir dir;
  cv::imwrite(dir / "i.png", cv::Mat3b(20, 30, cv::Vec3b(1, 2, 3)));
  EXPECT_EQ(ReadCameraImage(dir / "i.png", SizedCamera(30, 20), "cam.json").size(),
            cv::Size(30, 20));
  const std::string message =
      ErrorMessage([&]() { ReadCameraImage(dir / "i.png", SizedCamera(64, 48), "cam.json"); });
  EXPECT_CONTAINS(message, "i.png");
  EXPECT_CONTAINS(message, "cam.json");
  EXPECT_CONTAINS(message, "30x20");
  EXPECT_CONTAINS(message, "64x48");
}

}  // namespace
}  // namespace regcal
