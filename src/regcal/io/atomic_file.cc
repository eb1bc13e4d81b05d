// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#include "regcal/io/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <utility>

#include "regcal/core/error.h"

namespace regcal {
namespace {

namespace fs = std::filesystem;

// Registry of the temporary files of writes in progress, read by the signal
// handler. Only lock-free atomics and fixed storage, so that the handler is
// async-signal-safe. A slot is free (0), being filled or emptied by its owner
// (1), or holds a live temporary path (2).
constexpr int kMaxPendingFiles = 64;
constexpr size_t kMaxPathBytes = 4096;
struct PendingSlot {
  std::atomic<int> state{0};
  char path[kMaxPathBytes];
};
PendingSlot g_pending[kMaxPendingFiles];
static_assert(std::atomic<int>::is_always_lock_free, "signal handler needs lock-free atomics");

// Claims a slot for `path`; returns its index or -1 when the registry is full
// or the path too long (the write then goes on, only without signal cleanup).
int RegisterPending(const std::string& path) {
  if (path.size() + 1 > kMaxPathBytes) return -1;
  for (int i = 0; i < kMaxPendingFiles; ++i) {
    int expected = 0;
    if (g_pending[i].state.compare_exchange_strong(expected, 1)) {
      std::memcpy(g_pending[i].path, path.c_str(), path.size() + 1);
      g_pending[i].state.store(2);
      return i;
    }
  }
  return -1;
}

void UnregisterPending(int slot) {
  if (slot < 0) return;
  g_pending[slot].state.store(1);
  g_pending[slot].path[0] = '\0';
  g_pending[slot].state.store(0);
}

extern "C" void CleanupAndReraise(int signal_number) {
  for (int i = 0; i < kMaxPendingFiles; ++i) {
    if (g_pending[i].state.load() == 2) ::unlink(g_pending[i].path);
  }
  // SA_RESETHAND restored the default action; the signal is blocked while we
  // run, so it is delivered (and ends the process) as the handler returns.
  ::signal(signal_number, SIG_DFL);
  ::raise(signal_number);
}

// The input guard: files read by this process (device, inode), which no
// write may replace while the guard is on.
std::atomic<bool> g_protect_inputs{false};
std::mutex g_inputs_mutex;
std::set<std::pair<dev_t, ino_t>> g_inputs;

void RememberInput(const std::string& path) {
  if (!g_protect_inputs.load()) return;
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return;
  std::lock_guard<std::mutex> lock(g_inputs_mutex);
  g_inputs.emplace(st.st_dev, st.st_ino);
}

void RefuseToReplaceAnInput(const std::string& path) {
  if (!g_protect_inputs.load()) return;
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return;
  std::lock_guard<std::mutex> lock(g_inputs_mutex);
  if (g_inputs.count({st.st_dev, st.st_ino}) > 0) {
    throw Error("refusing to overwrite '" + path + "': it is an input of this run; give an " +
                "output folder that does not hold the input files");
  }
}

// A name for the temporary of `path`: ".<basename>.tmp.<pid>.<random>" in the
// same folder, so that the final rename stays within one file system.
std::string TemporaryPathFor(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  std::random_device device;
  std::ostringstream name;
  name << "." << path.filename().string() << ".tmp." << ::getpid() << "." << std::hex
       << ((static_cast<unsigned long long>(device()) << 16) ^ counter.fetch_add(1));
  return (path.parent_path() / name.str()).string();
}

// Flushes a written file to the storage device (best effort on folders).
void SyncPath(const std::string& path, bool required) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) {
    if (required) {
      throw Error("could not reopen '" + path + "' to flush it: " + std::strerror(errno));
    }
    return;
  }
  const int rc = ::fsync(fd);
  const int saved_errno = errno;
  ::close(fd);
  if (rc != 0 && required) {
    throw Error("could not flush '" + path + "' to disk: " + std::strerror(saved_errno) +
                "; check the free space of the output folder");
  }
}

}  // namespace

void WriteFileAtomically(const std::string& path,
                         const std::function<void(const std::string& tmp_path)>& write) {
  if (path.empty()) throw Error("no output file name given");
  const fs::path target(path);
  std::error_code ec;
  if (fs::is_directory(target, ec)) {
    throw Error("cannot write '" + path + "': it is a folder; give a file name");
  }
  const fs::path parent = target.parent_path();
  if (!parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec || !fs::is_directory(parent)) {
      throw Error("cannot create the output folder '" + parent.string() + "' for '" + path +
                  "': " + (ec ? ec.message() : std::string("not a folder")));
    }
  }
  RefuseToReplaceAnInput(path);
  const std::string tmp = TemporaryPathFor(target);
  const int slot = RegisterPending(tmp);
  try {
    write(tmp);
    if (!fs::is_regular_file(tmp, ec)) {
      throw Error("writing '" + path + "' produced no file; check the output folder");
    }
    SyncPath(tmp, true);
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
      throw Error("could not move the new '" + path + "' into place: " + std::strerror(errno));
    }
  } catch (...) {
    ::unlink(tmp.c_str());
    UnregisterPending(slot);
    throw;
  }
  UnregisterPending(slot);
  SyncPath(parent.empty() ? std::string(".") : parent.string(), false);
}

void WriteTextFileAtomically(const std::string& path, const std::string& contents) {
  WriteFileAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw Error("cannot create '" + tmp + "' to write '" + path + "': " + std::strerror(errno) +
                  "; check that the output folder is writable");
    }
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.close();
    if (!out) {
      throw Error("writing '" + path + "' failed; check the free space of the output folder");
    }
  });
}

void RequireReadableFile(const std::string& path, const std::string& what) {
  if (path.empty()) throw Error("no " + what + " given (empty file name)");
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) {
    throw Error(what + " '" + path + "' does not exist; check the path");
  }
  if (fs::is_directory(status)) {
    throw Error(what + " '" + path + "' is a folder, not a file; give the file itself");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw Error(what + " '" + path + "' cannot be opened (" + std::strerror(errno) +
                "); check its permissions");
  }
  RememberInput(path);
}

void ProtectInputFiles() { g_protect_inputs.store(true); }

void InstallInterruptCleanup() {
  ProtectInputFiles();
  for (const int signal_number : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old_action;
    if (::sigaction(signal_number, nullptr, &old_action) == 0 && old_action.sa_handler == SIG_IGN) {
      continue;  // keep signals the caller chose to ignore (nohup) ignored
    }
    struct sigaction action;
    std::memset(&action, 0, sizeof(action));
    action.sa_handler = CleanupAndReraise;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;
    ::sigaction(signal_number, &action, nullptr);
  }
}

std::string ReadFileBytes(const std::string& path, const std::string& what) {
  RequireReadableFile(path, what);
  std::ifstream in(path, std::ios::binary);
  std::ostringstream contents;
  contents << in.rdbuf();
  if (in.bad()) {
    throw Error(what + " '" + path + "' could not be read (I/O error)");
  }
  return contents.str();
}

}  // namespace regcal
