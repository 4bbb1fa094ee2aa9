#!/usr/bin/env bash
# `make demo`: the most complete job omnistereo can do today, end to end, with a summary.
set -euo pipefail
build_dir="${1:-build}"
bin="$build_dir/bin/omnistereo"
out="${DEMO_OUT:-demo-out}"
rm -rf "$out"
mkdir -p "$out"

echo "== 1. Calibrate a simulated fisheye stereo rig from noisy chessboard corners"
"$bin" calibrate --synthesize "$out/calibration" --views 25 --noise 0.2 --seed 1
"$bin" calibrate --left-corners "$out/calibration/left_corners.yaml" \
  --right-corners "$out/calibration/right_corners.yaml" \
  --object-points "$out/calibration/object_points.yaml" --image-size 1024x1024 \
  --out "$out/calibration/rig.yaml" --report "$out/calibration/report.json" | tail -n 4

echo
echo "== Summary"
echo "calibrated rig: $out/calibration/rig.yaml (report: $out/calibration/report.json)"
