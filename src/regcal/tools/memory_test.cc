// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Peak memory of `regcal calibrate` as a whole process (getrusage of the
// child, docs/benchmarks.md, "Whole process"): it grows with the masks'
// extent, not with the image size times their number.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "regcal/io/io_test_util.h"
#include "regcal/tools/cli_test_util.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;

struct Peak {
  int exit_code = -1;
  long max_rss_kb = 0;
};

// Runs REGCAL_CLI with `args` (output into `log_dir`) and returns its exit
// code and peak resident memory (wait4's rusage of the child).
Peak RunMeasured(const std::vector<std::string>& args, const std::string& log_dir) {
  const pid_t pid = test::StartCli(args, log_dir);
  Peak peak;
  if (pid < 0) return peak;
  int status = 0;
  struct rusage usage {};
  if (wait4(pid, &status, 0, &usage) == pid && WIFEXITED(status)) {
    peak.exit_code = WEXITSTATUS(status);
    peak.max_rss_kb = usage.ru_maxrss;
  }
  return peak;
}

// The bundled frame's masks, and `extra` more: ellipses of 20-400 px across
// at seeded random places (of the sizes Segment Anything gives small things).
void WriteMasks(const fs::path& data, const fs::path& folder, int extra) {
  fs::create_directories(folder);
  int n = 0;
  for (const auto& entry : fs::directory_iterator(data / "masks")) {
    fs::copy_file(entry.path(), folder / entry.path().filename());
    ++n;
  }
  std::mt19937 rng(15);
  std::uniform_int_distribution<int> x(0, 1919), y(0, 1199), axis(10, 200), angle(0, 179);
  for (int k = 0; k < extra; ++k) {
    cv::Mat1b mask = cv::Mat1b::zeros(1200, 1920);
    cv::ellipse(mask, cv::Point(x(rng), y(rng)), cv::Size(axis(rng), axis(rng)), angle(rng), 0, 360,
                cv::Scalar(255), cv::FILLED);
    char name[32];
    std::snprintf(name, sizeof(name), "extra_%03d.png", k);
    cv::imwrite((folder / name).string(), mask);
  }
}

TEST(CalibrateMemory, ThreeHundredMasksOfTheBundledFrameStayUnder300MB) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "a sanitizer's shadow memory is not the program's";
#endif
  const fs::path data = fs::path(REGCAL_TEST_DATA_DIR) / "calibanything-ours1";
  const std::string start =
      (fs::path(REGCAL_TEST_DATA_DIR) / "calibanything-ours1-start/initial_3deg_per_axis.json")
          .string();
  test::TempDir dir;
  std::vector<long> peak_kb;
  int masks_68 = 0;
  for (const int extra : {0, 232}) {
    const fs::path masks = dir.path() / ("masks_" + std::to_string(extra));
    WriteMasks(data, masks, extra);
    if (extra == 0) masks_68 = static_cast<int>(std::distance(fs::directory_iterator(masks), {}));
    const fs::path out = dir.path() / ("out_" + std::to_string(extra));
    const Peak peak =
        RunMeasured({"calibrate", "--camera", (data / "calib.txt").string(), "--cloud",
                     (data / "calib.pcd").string(), "--image", (data / "calib.jpg").string(),
                     "--masks", masks.string(), "--initial", start, "-o", out.string()},
                    dir.path().string());
    ASSERT_EQ(peak.exit_code, 0) << "with " << extra << " extra masks";
    EXPECT_TRUE(fs::exists(out / "report.html"));
    peak_kb.push_back(peak.max_rss_kb);
  }
  ASSERT_EQ(masks_68, 68);
  const double mb_68 = peak_kb[0] / 1024.0, mb_300 = peak_kb[1] / 1024.0;
  std::printf("peak memory: %.0f MB with 68 masks, %.0f MB with 300\n", mb_68, mb_300);
  EXPECT_LT(mb_300, 300.0);
  // 232 full-size masks would take 232 x 1920 x 1200 bytes (510 MB); the
  // growth is that of their boxes and pairing grids.
  EXPECT_LT(mb_300 - mb_68, 0.1 * 232 * 1920.0 * 1200.0 / (1024.0 * 1024.0));
}

}  // namespace
}  // namespace regcal
