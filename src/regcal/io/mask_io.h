// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "regcal/region/compact_mask.h"

namespace regcal {

// A mask PNG (nonzero = inside) as 0/255. When `label` > 0 the file is a
// label image and pixels equal to `label` are inside. Throws regcal::Error
// naming the file when it is missing or unreadable, when its size differs
// from `width` x `height` (when those are > 0), or when it is empty (unless
// `allow_empty`: a folder of masks skips those and records them). The PNG
// header is checked before any pixel is decoded: not a PNG, more than 20000
// pixels a side or 4e8 in all, or more rows than the file can hold (deflate
// packs at most 1032:1) are refused without allocating the image.
cv::Mat1b ReadMask(const std::string& path, int width, int height, int label = 0,
                   bool allow_empty = false);
// The PNG files of a folder (sorted by name), read as masks of width x height
// (ReadMask), each kept as the crop of its bounding box; empty masks are left
// out and named in `skipped` (when given). Decoded in parallel, each file
// once; at most one full-size image per thread is held at a time. Throws
// regcal::Error naming the folder or the first bad file (in name order).
void ReadMaskFolder(const std::string& folder, int width, int height,
                    std::vector<std::string>* names, std::vector<CompactMask>* masks,
                    std::vector<std::string>* skipped);

// 8-bit PNG, written atomically.
void WriteMaskPng(const std::string& path, const cv::Mat1b& mask);
// Any image (8-bit, 1 or 3 channels), written atomically; format by extension.
void WriteImage(const std::string& path, const cv::Mat& image);
// The bytes WriteImage(path, image) writes (format by the extension of
// `path`, which also names the file in messages).
std::string EncodeImage(const std::string& path, const cv::Mat& image);

}  // namespace regcal
