// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/region/compact_mask.h"

#include <opencv2/imgproc.hpp>

namespace regcal {

CompactMask::CompactMask(const cv::Mat1b& full) : image_size_(full.size()) {
  if (full.empty()) return;
  box_ = cv::boundingRect(full);
  if (box_.area() == 0) return;
  crop_ = cv::Mat1b(box_.size());
  cv::compare(full(box_), 0, crop_, cv::CMP_NE);
  pixels_ = cv::countNonZero(crop_);
}

cv::Mat1b CompactMask::Full() const {
  cv::Mat1b out = cv::Mat1b::zeros(image_size_);
  if (!empty()) crop_.copyTo(out(box_));
  return out;
}

cv::Mat1b CompactMask::Region(const cv::Rect& rect) const {
  cv::Mat1b out = cv::Mat1b::zeros(rect.size());
  const cv::Rect common = rect & box_;
  if (common.area() > 0) crop_(common - box_.tl()).copyTo(out(common - rect.tl()));
  return out;
}

}  // namespace regcal
