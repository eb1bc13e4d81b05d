// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/region/compact_mask.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace regcal {
namespace {

cv::Mat1b Blob() {
  cv::Mat1b mask = cv::Mat1b::zeros(120, 200);
  cv::circle(mask, cv::Point(150, 40), 17, cv::Scalar(7), cv::FILLED);  // nonzero, not 255
  mask(100, 20) = 1;
  return mask;
}

TEST(CompactMask, KeepsTheBoundingBoxAndRestoresTheMaskExactly) {
  const cv::Mat1b full = Blob();
  const CompactMask compact(full);
  EXPECT_EQ(compact.image_size(), full.size());
  EXPECT_EQ(compact.box(), cv::boundingRect(full));
  EXPECT_EQ(compact.pixels(), cv::countNonZero(full));
  EXPECT_EQ(compact.bytes(), static_cast<size_t>(compact.box().area()));
  const cv::Mat1b back = compact.Full();
  EXPECT_EQ(cv::countNonZero(back != cv::Mat1b(full != 0)), 0);
}

TEST(CompactMask, HoldsOnlyTheBoxOfASmallMask) {
  cv::Mat1b full = cv::Mat1b::zeros(1200, 1920);
  cv::rectangle(full, cv::Rect(500, 300, 40, 30), cv::Scalar(255), cv::FILLED);
  const CompactMask compact(full);
  EXPECT_EQ(compact.bytes(), 40u * 30u);
  EXPECT_EQ(compact.pixels(), 40 * 30);
}

cv::Mat1b Cv255(const cv::Mat1b& mask) { return mask != 0; }

TEST(CompactMask, RegionMatchesTheFullMask) {
  const cv::Mat1b full = Cv255(Blob());
  const CompactMask compact(full);
  for (const cv::Rect& r : {cv::Rect(120, 10, 50, 50), cv::Rect(0, 0, 200, 120),
                            cv::Rect(10, 90, 20, 20), cv::Rect(60, 60, 10, 10)}) {
    EXPECT_EQ(cv::countNonZero(compact.Region(r) != full(r)), 0) << r;
  }
}

TEST(CompactMask, EmptyMask) {
  const CompactMask compact(cv::Mat1b::zeros(30, 40));
  EXPECT_TRUE(compact.empty());
  EXPECT_EQ(compact.pixels(), 0);
  EXPECT_EQ(compact.bytes(), 0u);
  EXPECT_EQ(compact.Full().size(), cv::Size(40, 30));
  EXPECT_EQ(cv::countNonZero(compact.Full()), 0);
}

}  // namespace
}  // namespace regcal
