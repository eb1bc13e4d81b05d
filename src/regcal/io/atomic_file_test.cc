// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/atomic_file.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>

#include "regcal/core/error.h"
#include "regcal/io/io_test_util.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;
using test::ErrorMessage;
using test::ReadFile;
using test::TempDir;

int CountEntries(const fs::path& folder) {
  int n = 0;
  for (const auto& entry : fs::directory_iterator(folder)) {
    (void)entry;
    ++n;
  }
  return n;
}

TEST(AtomicFile, WritesContentsAndCreatesParentFolders) {
  TempDir dir;
  const std::string path = dir / "a/b/out.txt";
  WriteTextFileAtomically(path, "hello\n");
  EXPECT_EQ(ReadFile(path), "hello\n");
  // Only the file itself is left in its folder: no temporary.
  EXPECT_EQ(CountEntries(fs::path(path).parent_path()), 1);
}

TEST(AtomicFile, ReplacesAnExistingFile) {
  TempDir dir;
  const std::string path = dir / "out.txt";
  WriteTextFileAtomically(path, "old");
  WriteTextFileAtomically(path, "new contents");
  EXPECT_EQ(ReadFile(path), "new contents");
  EXPECT_EQ(CountEntries(dir.path()), 1);
}

TEST(AtomicFile, WriterThrowingLeavesOldFileIntactAndNoTemporary) {
  TempDir dir;
  const std::string path = dir / "out.txt";
  WriteTextFileAtomically(path, "old");
  std::string seen_tmp;
  const std::string message = ErrorMessage([&]() {
    WriteFileAtomically(path, [&](const std::string& tmp) {
      seen_tmp = tmp;
      std::ofstream(tmp) << "half written";
      throw Error("writer failed");
    });
  });
  EXPECT_EQ(message, "writer failed");
  EXPECT_EQ(ReadFile(path), "old");
  ASSERT_FALSE(seen_tmp.empty());
  EXPECT_FALSE(fs::exists(seen_tmp));
  EXPECT_EQ(CountEntries(dir.path()), 1);
  // The temporary is a hidden sibling named after the target.
  EXPECT_EQ(fs::path(seen_tmp).parent_path(), dir.path());
  EXPECT_EQ(fs::path(seen_tmp).filename().string().rfind(".out.txt.tmp.", 0), 0u) << seen_tmp;
}

TEST(AtomicFile, WriterProducingNoFileIsAnError) {
  TempDir dir;
  const std::string path = dir / "out.txt";
  const std::string message = ErrorMessage([&]() { WriteFileAtomically(path, [](auto&) {}); });
  EXPECT_CONTAINS(message, path);
  EXPECT_FALSE(fs::exists(path));
}

TEST(AtomicFile, RefusesToOverwriteAFolder) {
  TempDir dir;
  fs::create_directories(dir / "sub");
  EXPECT_CONTAINS(ErrorMessage([&]() { WriteTextFileAtomically(dir / "sub", "x"); }), "folder");
}

TEST(AtomicFile, RequireReadableFileNamesTheFile) {
  TempDir dir;
  const std::string missing = dir / "missing.json";
  const std::string message = ErrorMessage([&]() { RequireReadableFile(missing, "camera file"); });
  EXPECT_CONTAINS(message, "camera file");
  EXPECT_CONTAINS(message, missing);
  EXPECT_CONTAINS(message, "does not exist");
  EXPECT_CONTAINS(ErrorMessage([&]() { RequireReadableFile(dir.path().string(), "cloud"); }),
                  "is a folder");
  EXPECT_CONTAINS(ErrorMessage([&]() { RequireReadableFile("", "cloud"); }), "no cloud given");
}

TEST(AtomicFile, ReadFileBytesReturnsExactBytes) {
  TempDir dir;
  const std::string bytes("a\0b\r\n\xff", 6);
  test::WriteFile(dir / "f.bin", bytes);
  EXPECT_EQ(ReadFileBytes(dir / "f.bin", "file"), bytes);
}

// Death tests use the default "fast" style (fork without exec), so that the
// child writes into the folder the parent created and then inspects.

// A SIGTERM arriving while a temporary is being written removes it and still
// ends the process by that signal.
TEST(AtomicFileDeathTest, InterruptRemovesTemporary) {
  TempDir dir;
  const std::string path = dir / "out.txt";
  EXPECT_EXIT(
      {
        InstallInterruptCleanup();
        WriteFileAtomically(path, [](const std::string& tmp) {
          std::ofstream(tmp) << "partial";
          ::raise(SIGTERM);
        });
        std::exit(0);  // not reached
      },
      ::testing::KilledBySignal(SIGTERM), "");
  EXPECT_FALSE(fs::exists(path));
  EXPECT_EQ(CountEntries(dir.path()), 0) << "the temporary file was left behind";
}

// Control for the test above: without the handler the temporary stays, so
// the test above does measure the handler.
TEST(AtomicFileDeathTest, WithoutCleanupTheTemporaryRemains) {
  TempDir dir;
  const std::string path = dir / "out.txt";
  EXPECT_EXIT(
      {
        ::signal(SIGTERM, SIG_DFL);
        WriteFileAtomically(path, [](const std::string& tmp) {
          std::ofstream(tmp) << "partial";
          ::raise(SIGTERM);
        });
        std::exit(0);
      },
      ::testing::KilledBySignal(SIGTERM), "");
  EXPECT_FALSE(fs::exists(path));
  EXPECT_EQ(CountEntries(dir.path()), 1);
}

// With the guard on (as in the CLI), a file that was read is never replaced,
// whatever path names it; other files are written as usual.
TEST(AtomicFileDeathTest, ProtectedInputIsNeverOverwritten) {
  TempDir dir;
  const std::string input = dir / "scene.yaml";
  WriteTextFileAtomically(input, "frames: []\n");
  fs::create_directories(dir / "sub");
  EXPECT_EXIT(
      {
        ProtectInputFiles();
        ReadFileBytes(input, "scene file");
        int failures = 0;
        for (const std::string& alias : {input, dir / "sub/../scene.yaml"}) {
          try {
            WriteTextFileAtomically(alias, "clobbered\n");
            ++failures;
          } catch (const Error& e) {
            if (std::string(e.what()).find("it is an input of this run") == std::string::npos) {
              ++failures;
            }
          }
        }
        WriteTextFileAtomically(dir / "calibration.json", "{}\n");  // not an input: written
        std::exit(failures);
      },
      ::testing::ExitedWithCode(0), "");
  EXPECT_EQ(test::ReadFile(input), "frames: []\n");
  EXPECT_EQ(test::ReadFile(dir / "calibration.json"), "{}\n");
  EXPECT_EQ(CountEntries(dir.path()), 3) << "a temporary was left behind";
}

}  // namespace
}  // namespace regcal
