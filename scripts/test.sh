#!/usr/bin/env bash
# Installs what is needed, builds in Release and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
BUILD_DIR="${REGCAL_BUILD_DIR:-build}"
# The report test opens report.html in headless Chromium; it must not skip here.
export REGCAL_REQUIRE_BROWSER=1
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)"
