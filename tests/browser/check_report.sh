#!/usr/bin/env bash
# Copyright 2026 The regcal Authors. SPDX-License-Identifier: Apache-2.0
#
# Opens a regcal report.html in headless Chromium (Debian's `chromium`) and
# checks that every figure decoded and the region table has rows; writes the
# DOM after load and a full-page screenshot next to the report (or into
# OUT_DIR). The automated version of this check is the gtest
# ReportInBrowser.EveryImageLoadsAndTheTablesAreFilled (fusion_test).
#
#   tests/browser/check_report.sh out/synth_calibration/report.html [OUT_DIR]
set -euo pipefail
report="${1:?usage: $0 REPORT.html [OUT_DIR]}"
out="${2:-$(dirname "$report")}"
chromium="${CHROMIUM:-/usr/bin/chromium}"
[ -x "$chromium" ] || { echo "check_report: $chromium not found (apt-get install chromium)" >&2; exit 2; }
[ -f "$report" ] || { echo "check_report: '$report' does not exist" >&2; exit 2; }
mkdir -p "$out"
url="file://$(cd "$(dirname "$report")" && pwd)/$(basename "$report")"
profile="$(mktemp -d)"
trap 'rm -rf "$profile"' EXIT
flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run
       --disable-background-networking --disable-component-update --disable-sync
       --disable-extensions --hide-scrollbars --virtual-time-budget=10000
       --user-data-dir="$profile")
timeout 180 "$chromium" "${flags[@]}" --dump-dom "$url" > "$out/report_dom.html" 2> /dev/null
timeout 180 "$chromium" "${flags[@]}" --window-size=1280,4200 \
  --screenshot="$out/report_screenshot.png" "$url" > /dev/null 2>&1
loaded=$(grep -o 'data-images-loaded="[0-9]*"' "$out/report_dom.html" | grep -o '[0-9]*' || true)
total=$(grep -o 'data-images-total="[0-9]*"' "$out/report_dom.html" | grep -o '[0-9]*' || true)
rows=$(grep -o '<tr class="region-row">' "$out/report_dom.html" | wc -l)
echo "check_report: $loaded of $total figures loaded, $rows region rows;" \
     "screenshot $out/report_screenshot.png"
[ -n "$loaded" ] && [ "$loaded" = "$total" ] && [ "$total" -gt 0 ] && [ "$rows" -gt 0 ] \
  && [ -s "$out/report_screenshot.png" ]
