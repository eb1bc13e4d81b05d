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

}  // namespace regcal
