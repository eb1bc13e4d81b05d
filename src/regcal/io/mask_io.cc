// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/mask_io.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "regcal/core/error.h"
#include "regcal/io/atomic_file.h"

namespace regcal {
namespace {

// Encodes `image` in the format named by `extension` (".png", ".jpg", ...)
// and writes the bytes atomically to `path`.
void EncodeAndWrite(const std::string& path, const std::string& extension, const cv::Mat& image,
                    const std::vector<int>& params = {}) {
  if (image.empty()) throw Error("cannot write image '" + path + "': the image is empty");
  std::vector<uchar> buffer;
  bool ok = false;
  try {
    ok = cv::imencode(extension, image, buffer, params);
  } catch (const cv::Exception& e) {
    throw Error("cannot write image '" + path + "': OpenCV cannot encode '" + extension +
                "' images of this type (" + e.err + "); use .png or .jpg");
  }
  if (!ok) {
    throw Error("cannot write image '" + path + "': encoding as '" + extension + "' failed");
  }
  WriteTextFileAtomically(path, std::string(buffer.begin(), buffer.end()));
}

}  // namespace

cv::Mat1b ReadMask(const std::string& path, int width, int height, int label) {
  RequireReadableFile(path, "mask");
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
  if (cv::countNonZero(inside) == 0) {
    if (label > 0) {
      throw Error("label image '" + path + "' has no pixel of label " + std::to_string(label) +
                  "; check mask_label");
    }
    throw Error("mask '" + path + "' is empty (no nonzero pixel); a mask marks its region " +
                "with nonzero pixels");
  }
  return inside;
}

void WriteMaskPng(const std::string& path, const cv::Mat1b& mask) {
  EncodeAndWrite(path, ".png", mask);
}

void WriteImage(const std::string& path, const cv::Mat& image) {
  const std::string extension = std::filesystem::path(path).extension().string();
  if (extension.empty()) {
    throw Error("cannot write image '" + path + "': give a file extension (.png, .jpg)");
  }
  EncodeAndWrite(path, extension, image);
}

}  // namespace regcal
