// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/mask_io.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "regcal/core/error.h"
#include "regcal/io/atomic_file.h"

namespace regcal {
namespace {

constexpr uint64_t kMaxMaskSide = 20000;
constexpr uint64_t kMaxMaskPixels = 400000000;  // 4e8

// `image` encoded in the format named by `extension` (".png", ".jpg", ...);
// `path` names the file in messages.
std::string Encode(const std::string& path, const std::string& extension, const cv::Mat& image) {
  if (image.empty()) throw Error("cannot write image '" + path + "': the image is empty");
  std::vector<uchar> buffer;
  bool ok = false;
  try {
    ok = cv::imencode(extension, image, buffer);
  } catch (const cv::Exception& e) {
    throw Error("cannot write image '" + path + "': OpenCV cannot encode '" + extension +
                "' images of this type (" + e.err + "); use .png or .jpg");
  }
  if (!ok) {
    throw Error("cannot write image '" + path + "': encoding as '" + extension + "' failed");
  }
  return std::string(buffer.begin(), buffer.end());
}

uint32_t BigEndian32(const unsigned char* p) {
  return uint32_t{p[0]} << 24 | uint32_t{p[1]} << 16 | uint32_t{p[2]} << 8 | uint32_t{p[3]};
}

// Checks the PNG signature and the IHDR chunk of `path` and refuses, before
// any pixel is decoded, an image larger than kMaxMaskSide on a side or
// kMaxMaskPixels in all.
void CheckPngHeader(const std::string& path) {
  unsigned char head[26] = {0};
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(head), sizeof(head));
  const std::streamsize got = in.gcount();
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (got < 8 || std::memcmp(head, kSignature, 8) != 0) {
    throw Error("mask '" + path + "' is not a PNG file; masks are PNG images (nonzero = inside)");
  }
  if (got < 26 || std::memcmp(head + 12, "IHDR", 4) != 0) {
    throw Error("mask '" + path + "' is a truncated or corrupt PNG (no IHDR chunk); export " +
                "it again");
  }
  const uint64_t width = BigEndian32(head + 16), height = BigEndian32(head + 20);
  if (width == 0 || height == 0 || width > kMaxMaskSide || height > kMaxMaskSide ||
      width * height > kMaxMaskPixels) {
    std::ostringstream s;
    s << "mask '" << path << "' claims " << width << "x" << height
      << " pixels, beyond the limit of " << kMaxMaskSide << " pixels a side and " << kMaxMaskPixels
      << " pixels in all; the file is corrupt or not a camera mask";
    throw Error(s.str());
  }
  // Deflate packs at most 1032 bytes into one: a file too small to hold the
  // rows its header announces is corrupt; refused before OpenCV allocates.
  const int bit_depth = head[24], color_type = head[25];
  const int channels = color_type == 2 ? 3 : color_type == 4 ? 2 : color_type == 6 ? 4 : 1;
  const uint64_t row_bytes = 1 + (width * channels * std::max(bit_depth, 1) + 7) / 8;
  std::error_code ec;
  const uint64_t file_size = std::filesystem::file_size(path, ec);
  if (!ec && static_cast<long double>(row_bytes) * height > 1100.0L * file_size + 65536.0L) {
    std::ostringstream s;
    s << "mask '" << path << "' claims " << width << "x" << height << " pixels, which its "
      << file_size << " bytes cannot hold; the file is truncated or corrupt, export it again";
    throw Error(s.str());
  }
}

}  // namespace

cv::Mat1b ReadMask(const std::string& path, int width, int height, int label, bool allow_empty) {
  RequireReadableFile(path, "mask");
  CheckPngHeader(path);
  cv::Mat image;
  try {
    // Unchanged: a label image may be 16-bit.
    image = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error("mask '" + path + "' cannot be decoded (" + e.err + "); give a PNG image");
  }
  if (image.empty()) {
    throw Error("mask '" + path + "' is not a readable image (unknown format or corrupt " +
                "file); give a PNG image, nonzero = inside");
  }
  if (width > 0 && height > 0 && (image.cols != width || image.rows != height)) {
    std::ostringstream s;
    s << "mask '" << path << "' is " << image.cols << "x" << image.rows
      << " pixels but the camera image is " << width << "x" << height
      << "; masks must have the camera's image size (do not crop or rescale them)";
    throw Error(s.str());
  }
  const int channels = image.channels();
  if (label <= 0 && channels == 1 && image.depth() == CV_8U) {
    // One pass, in place: nonzero = inside.
    cv::Mat1b inside(image);
    cv::compare(inside, 0, inside, cv::CMP_NE);
    if (!allow_empty && cv::countNonZero(inside) == 0) {
      throw Error("mask '" + path + "' is empty (no nonzero pixel); a mask marks its region " +
                  "with nonzero pixels");
    }
    return inside;
  }
  std::vector<cv::Mat> planes;
  cv::split(image, planes);
  if (channels == 4) planes.pop_back();  // alpha is not a region
  cv::Mat1b inside = cv::Mat1b::zeros(image.rows, image.cols);
  if (label > 0) {
    for (size_t c = 1; c < planes.size(); ++c) {
      if (cv::countNonZero(planes[c] != planes[0]) > 0) {
        throw Error("label image '" + path + "' has colour pixels; a label image holds one " +
                    "value per pixel (a grey PNG, 8 or 16 bit)");
      }
    }
    inside = planes[0] == label;
  } else {
    for (const cv::Mat& plane : planes) inside |= (plane != 0);
  }
  if (cv::countNonZero(inside) == 0 && !allow_empty) {
    if (label > 0) {
      throw Error("label image '" + path + "' has no pixel of label " + std::to_string(label) +
                  "; check mask_label");
    }
    throw Error("mask '" + path + "' is empty (no nonzero pixel); a mask marks its region " +
                "with nonzero pixels");
  }
  return inside;
}

void ReadMaskFolder(const std::string& folder, int width, int height,
                    std::vector<std::string>* names, std::vector<CompactMask>* masks,
                    std::vector<std::string>* skipped) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw Error("masks folder '" + folder + "' does not exist or is not a folder; give the " +
                "folder of PNG masks (nonzero = inside) made from the image");
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".png") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    throw Error("masks folder '" + folder + "' holds no PNG file; give one PNG mask per " +
                "segment (e.g. Segment Anything's output), nonzero = inside");
  }
  // PNG decoding is most of a folder's reading time: in parallel, each full
  // image dropped once cropped to its box.
  std::vector<CompactMask> decoded(files.size());
  std::vector<std::string> failed(files.size());
  cv::parallel_for_(cv::Range(0, static_cast<int>(files.size())), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      try {
        const cv::Mat1b full = ReadMask(files[i].string(), 0, 0, 0, /*allow_empty=*/true);
        if (full.cols != width || full.rows != height) {
          failed[i] = "mask '" + files[i].string() + "' is " + std::to_string(full.cols) + "x" +
                      std::to_string(full.rows) + " pixels but the image is " +
                      std::to_string(width) + "x" + std::to_string(height) +
                      "; give masks made from this image at its full resolution";
          continue;
        }
        decoded[i] = CompactMask(full);
      } catch (const std::exception& e) {
        failed[i] = e.what();
        if (failed[i].empty()) failed[i] = "mask '" + files[i].string() + "' cannot be read";
      }
    }
  });
  for (size_t i = 0; i < files.size(); ++i) {
    if (!failed[i].empty()) throw Error(failed[i]);
    if (decoded[i].empty()) {
      if (skipped) skipped->push_back(files[i].filename().string() + ": empty mask");
      continue;
    }
    names->push_back(files[i].stem().string());
    masks->push_back(std::move(decoded[i]));
  }
}

void WriteMaskPng(const std::string& path, const cv::Mat1b& mask) {
  WriteTextFileAtomically(path, Encode(path, ".png", mask));
}

std::string EncodeImage(const std::string& path, const cv::Mat& image) {
  const std::string extension = std::filesystem::path(path).extension().string();
  if (extension.empty()) {
    throw Error("cannot write image '" + path + "': give a file extension (.png, .jpg)");
  }
  return Encode(path, extension, image);
}

void WriteImage(const std::string& path, const cv::Mat& image) {
  WriteTextFileAtomically(path, EncodeImage(path, image));
}

}  // namespace regcal
