// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
//
// Helpers shared by the tools/ tests (not part of the library): the regcal
// binary (REGCAL_CLI) started as a child process.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/types.h>

#include <string>
#include <vector>

extern char** environ;

namespace regcal {
namespace test {

// Starts REGCAL_CLI with `args`, stdout and stderr into stdout.txt and
// stderr.txt of `log_dir`; the child's pid, or -1 (a test failure) when it
// cannot start.
inline pid_t StartCli(const std::vector<std::string>& args, const std::string& log_dir) {
  std::vector<std::string> full = {REGCAL_CLI};
  full.insert(full.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : full) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const std::string out = log_dir + "/stdout.txt", err = log_dir + "/stderr.txt";
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  EXPECT_EQ(rc, 0) << "cannot start " << REGCAL_CLI;
  return rc == 0 ? pid : -1;
}

}  // namespace test
}  // namespace regcal
