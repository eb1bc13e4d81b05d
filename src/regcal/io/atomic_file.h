// Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#pragma once

#include <functional>
#include <string>

namespace regcal {

// Writes `path` through a temporary file in the same folder, renamed into
// place only once `write` returned without throwing; on any error the
// temporary is removed and `path` is left as it was. `write` receives the
// temporary path. Creates missing parent folders.
void WriteFileAtomically(const std::string& path,
                         const std::function<void(const std::string& tmp_path)>& write);
void WriteTextFileAtomically(const std::string& path, const std::string& contents);

// Throws regcal::Error("<what> '<path>' does not exist ...") when missing.
void RequireReadableFile(const std::string& path, const std::string& what);

// Installs SIGINT / SIGTERM / SIGHUP handlers that delete the temporary files
// of writes still in progress, then re-raise the signal with its default
// action (so the process still ends as interrupted). Call once from main().
// Also turns on ProtectInputFiles(): the CLI's guarantees come together.
void InstallInterruptCleanup();

// From now on, every file that passed RequireReadableFile (every reader of
// io/ goes through it) is an input of this process, and WriteFileAtomically
// refuses (regcal::Error) to replace it, whatever path names it: an output
// folder that holds the inputs never loses them. Off by default, so that a
// long-lived process (a test binary) may rewrite files it read.
void ProtectInputFiles();

// The whole contents of a file, as bytes. Throws regcal::Error naming the file
// (and `what` it is) when it is missing or cannot be read.
std::string ReadFileBytes(const std::string& path, const std::string& what);

}  // namespace regcal
