// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/image_io.h"

#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "regcal/core/error.h"
#include "regcal/io/atomic_file.h"

namespace regcal {

cv::Mat3b DecodeImage(const std::string& path) {
  RequireReadableFile(path, "image");
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_COLOR);
  } catch (const cv::Exception&) {
    image.release();
  }
  if (image.empty() || image.type() != CV_8UC3) {
    throw Error("image '" + path + "' cannot be decoded (not an image OpenCV reads, or a " +
                "damaged file); give the camera's image as PNG or JPEG");
  }
  return cv::Mat3b(image);
}

void CheckImageSize(const std::string& path, const cv::Mat3b& image, const Camera& camera,
                    const std::string& camera_path) {
  if (image.cols == camera.width && image.rows == camera.height) return;
  std::ostringstream s;
  s << "image '" << path << "' is " << image.cols << "x" << image.rows << " pixels but the camera";
  if (!camera_path.empty()) s << " '" << camera_path << "'";
  s << " is " << camera.width << "x" << camera.height
    << "; give the image this camera was calibrated for (not a resized or cropped copy), or "
       "the camera file that matches this image";
  throw Error(s.str());
}

cv::Mat3b ReadCameraImage(const std::string& path, const Camera& camera,
                          const std::string& camera_path) {
  const cv::Mat3b image = DecodeImage(path);
  CheckImageSize(path, image, camera, camera_path);
  return image;
}

}  // namespace regcal
