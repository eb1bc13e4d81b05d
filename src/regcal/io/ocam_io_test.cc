// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/ocam_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "regcal/core/error.h"

namespace regcal {
namespace {

// OCamCalib's export (C convention), from the omni_cam README.
const std::string kHeaderPol =
    "#polynomial coefficients for the DIRECT mapping function (ocam_model.ss in MATLAB). These "
    "are used by cam2world\n\n";
const std::string kPol =
    "5 -2.065170e+02 0.000000e+00 2.207161e-03 -4.879622e-06 1.865656e-08 \n\n";
const std::string kHeaderInv =
    "#polynomial coefficients for the inverse mapping function (ocam_model.invpol in MATLAB). "
    "These are used by world2cam\n\n";
const std::string kInv =
    "12 294.182260 152.289570 -12.191217 27.959546 8.241525 -1.970397 10.689256 1.871609 "
    "-6.437684 0.430037 3.215544 0.921484 \n\n";
const std::string kCenter =
    "#center: \"row\" and \"column\", starting from 0 (C convention)\n\n241.800066 394.552874\n\n";
const std::string kAffine =
    "#affine parameters \"c\", \"d\", \"e\"\n\n1.000330 0.000219 0.000257\n\n";
const std::string kSize = "#image size: \"height\" and \"width\"\n\n480 752\n";

std::string WholeFile() {
  return kHeaderPol + kPol + kHeaderInv + kInv + kCenter + kAffine + kSize;
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseOcamCalibResults(text, "calib_results.txt");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(OcamIo, ReadsTheFileAsOcamCalibWritesIt) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("calib_results_" + std::to_string(::getpid()) + ".txt");
  {
    std::ofstream out(path);
    out << WholeFile();
  }
  const Camera camera = ReadOcamCalibResults(path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(camera.model_id, CameraModelId::kOcam);
  EXPECT_EQ(camera.width, 752);
  EXPECT_EQ(camera.height, 480);
  ASSERT_EQ(camera.params.size(), 9u + 5u + 12u);
  EXPECT_EQ(camera.params[OcamModel::kXcIdx], 241.800066);
  EXPECT_EQ(camera.params[OcamModel::kYcIdx], 394.552874);
  EXPECT_EQ(camera.params[OcamModel::kEIdx], 0.000257);
  EXPECT_EQ(camera.params[OcamModel::kHeaderSize + 2], 2.207161e-03);
  EXPECT_EQ(camera.params[OcamModel::kHeaderSize + 5 + 11], 0.921484);
  // Windows line ends and no headers read the same.
  std::string crlf;
  for (const char c : WholeFile()) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  EXPECT_EQ(ParseOcamCalibResults(crlf, "crlf").params, camera.params);
  EXPECT_EQ(ParseOcamCalibResults(kPol + kInv +
                                      "241.800066 394.552874\n1.000330 0.000219 "
                                      "0.000257\n480 752\n",
                                  "bare")
                .params,
            camera.params);
}

TEST(OcamIo, RecognisesTheFileByContent) {
  EXPECT_TRUE(LooksLikeOcamCalibResults(WholeFile()));
  // Headers stripped: the numeric structure alone.
  EXPECT_TRUE(LooksLikeOcamCalibResults(kPol + kInv + "241.8 394.5\n1 0 0\n480 752\n"));
  // The header alone suffices (a truncated file is then reported, not misread).
  EXPECT_TRUE(LooksLikeOcamCalibResults(kHeaderPol + kPol));
  EXPECT_FALSE(LooksLikeOcamCalibResults("{\"model\": \"pinhole\", \"width\": 640}"));
  EXPECT_FALSE(LooksLikeOcamCalibResults("K: 500 0 320 0 500 240 0 0 1\nD: 0 0 0 0\n"));
  EXPECT_FALSE(LooksLikeOcamCalibResults("1 2 3\n4 5 6\n"));
  // Counts that do not match are not the structure.
  EXPECT_FALSE(LooksLikeOcamCalibResults("4 1 2 3 4 5\n" + kInv + "1 2\n1 0 0\n480 752\n"));
}

TEST(OcamIo, TruncationMalformedNumbersAndCountMismatchesAreClearErrors) {
  std::string message = ErrorOf(kHeaderPol + kPol + kHeaderInv + kInv + kCenter);
  EXPECT_NE(message.find("calib_results.txt"), std::string::npos) << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  EXPECT_NE(message.find("affine"), std::string::npos) << message;

  message = ErrorOf(kHeaderPol);
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;

  std::string text = WholeFile();
  text.replace(text.find("2.207161e-03"), 12, "2.2071x1e-03");
  message = ErrorOf(text);
  EXPECT_NE(message.find("line 3"), std::string::npos) << message;
  EXPECT_NE(message.find("'2.2071x1e-03' is not a finite number"), std::string::npos) << message;

  text = WholeFile();
  text.replace(text.find("12 294.182260"), 2, "13");
  message = ErrorOf(text);
  EXPECT_NE(message.find("says 13 coefficients but holds 12"), std::string::npos) << message;
  EXPECT_NE(message.find("world2cam"), std::string::npos) << message;

  text = WholeFile();
  text.replace(text.find("5 -2.065170e+02"), 1, "2.5");
  message = ErrorOf(text);
  EXPECT_NE(message.find("coefficient count"), std::string::npos) << message;

  message = ErrorOf(WholeFile() + "\n1 2 3\n");
  EXPECT_NE(message.find("after the image size"), std::string::npos) << message;

  text = WholeFile();
  text.replace(text.find("480 752"), 7, "480 0");
  message = ErrorOf(text);
  EXPECT_NE(message.find("image size"), std::string::npos) << message;

  text = WholeFile();
  text.replace(text.find("1.000330 0.000219 0.000257"), 26, "1.000330 0.000219");
  message = ErrorOf(text);
  EXPECT_NE(message.find("holds 2 numbers, not 3"), std::string::npos) << message;

  // A poly with a0 > 0 reads but Validate refuses it, naming the file.
  text = WholeFile();
  text.replace(text.find("-2.065170e+02"), 13, "2.065170e+02");
  message = ErrorOf(text);
  EXPECT_NE(message.find("calib_results.txt: ocam poly gives no valid field of view"),
            std::string::npos)
      << message;

  try {
    ReadOcamCalibResults("/nonexistent/calib_results.txt");
    ADD_FAILURE() << "no error for a missing file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/calib_results.txt"), std::string::npos);
  }
}

// Found by fuzz_ocam (a 0.5 s input): a near-singular affine matrix.
TEST(OcamIo, AffineFarFromTheIdentityIsRefused) {
  std::string text = WholeFile();
  text.replace(text.find("1.000330 0.000219"), 8, "0.000330");
  const std::string message = ErrorOf(text);
  EXPECT_NE(message.find("calib_results.txt"), std::string::npos) << message;
  EXPECT_NE(message.find("affine parameters"), std::string::npos) << message;
  EXPECT_NE(message.find("far from the identity"), std::string::npos) << message;
  EXPECT_NO_THROW(ParseOcamCalibResults(WholeFile(), "calib_results.txt"));  // the control
}

}  // namespace
}  // namespace regcal
