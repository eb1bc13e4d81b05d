#!/usr/bin/env bash
# Whole-process wall time and peak memory (GNU time's "Elapsed" and "Maximum
# resident set size") of `regcal calibrate` on the bundled frame, on the two
# bundled frames jointly (CalibAnything's multi-frame folder), and of
# `regcal fuse`, RUNS times each, with the medians (docs/benchmarks.md,
# "Whole process"). Needs GNU time at /usr/bin/time (Debian package `time`).
#   scripts/whole_process_bench.sh [RUNS]     (REGCAL_BIN: the binary to time)
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS="${1:-3}"
BIN="${REGCAL_BIN:-${REGCAL_BUILD_DIR:-build}/bin/regcal}"
[ -x /usr/bin/time ] || { echo "needs GNU time: apt-get install time" >&2; exit 1; }
D1="$PWD/data/calibanything-ours1"
D2="$PWD/data/calibanything-ours2"
START=data/calibanything-ours1-start/initial_3deg_per_axis.json
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT

# The two frames as CalibAnything's multi-frame folder (calib.json), the
# start the producers' reference rotated by 3 deg about each axis.
J="$WORK/joint"
mkdir -p "$J/pc" "$J/images" "$J/masks"
for n in 1 2; do
  src="$PWD/data/calibanything-ours$n"
  ln -s "$src/calib.pcd" "$J/pc/00000$n.pcd"
  ln -s "$src/calib.jpg" "$J/images/00000$n.jpg"
  ln -s "$src/masks" "$J/masks/00000$n"
done
T=$(python3 -c 'import json,sys; print(json.dumps(json.load(open(sys.argv[1]))["cam_from_lidar"]))' "$START")
cat > "$J/calib.json" <<JSON
{"cam_K": {"rows": 3, "cols": 3, "data": [[2152.8, 0, 971.3], [0, 2155.5, 605.9], [0, 0, 1]]},
 "cam_dist": {"cols": 4, "data": [-0.1192, 0.162, 0.00073985, 0.0014]},
 "T_lidar_to_cam": {"rows": 4, "cols": 4, "data": $T},
 "img_folder": "images", "pc_folder": "pc", "mask_folder": "masks",
 "img_format": ".jpg", "pc_format": ".pcd", "file_name": ["000001", "000002"]}
JSON

# Runs "$@" RUNS times; prints each run's seconds and MB, then the medians.
measure() {
  local name="$1"; shift
  local secs=() mbs=()
  for ((r = 0; r < RUNS; ++r)); do
    /usr/bin/time -v -o "$WORK/time.txt" "$@" > /dev/null 2> "$WORK/err.txt" ||
      { cat "$WORK/err.txt" >&2; exit 1; }
    local wall kb
    wall=$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$WORK/time.txt" |
           awk -F: '{ s = 0; for (i = 1; i <= NF; ++i) s = s * 60 + $i; print s }')
    kb=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$WORK/time.txt")
    secs+=("$wall"); mbs+=("$(awk -v k="$kb" 'BEGIN { printf "%.0f", k / 1024 }')")
  done
  local ms mm
  ms=$(printf '%s\n' "${secs[@]}" | sort -g | awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] }')
  mm=$(printf '%s\n' "${mbs[@]}" | sort -g | awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] }')
  echo "$name: runs ${secs[*]} s, ${mbs[*]} MB; median $ms s, $mm MB"
}

echo "binary: $BIN; $(nproc) cores ($(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)); load: $(cut -d' ' -f1-3 /proc/loadavg)"
measure "calibrate, bundled frame" "$BIN" calibrate --camera "$D1/calib.txt" --cloud "$D1/calib.pcd" \
  --image "$D1/calib.jpg" --masks "$D1/masks" --initial "$START" -o "$WORK/one"
measure "calibrate, two frames jointly" "$BIN" calibrate "$J" -o "$WORK/two"
measure "fuse, bundled frame" "$BIN" fuse --camera "$D1/calib.txt" --cloud "$D1/calib.pcd" \
  --image "$D1/calib.jpg" --calibration "$WORK/one/calibration.json" -o "$WORK/fused"
