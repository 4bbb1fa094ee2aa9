#!/usr/bin/env bash
# `make demo`: the most complete job omnistereo can do today, end to end, with a summary:
# calibrate a simulated rig, simulate a warehouse clip, run the perception pipeline on it with
# pictures and video, and evaluate the result against the simulator's ground truth.
set -euo pipefail
build_dir="${1:-build}"
bin="$build_dir/bin/omnistereo"
out="${DEMO_OUT:-demo-out}"
frames="${DEMO_FRAMES:-20}"
rm -rf "$out"
mkdir -p "$out"

echo "== 1/4 Calibrate a simulated fisheye stereo rig from noisy chessboard corners"
"$bin" --quiet calibrate --synthesize "$out/calibration" --views 25 --noise 0.2 --seed 1 > /dev/null
"$bin" calibrate --left-corners "$out/calibration/left_corners.yaml" \
  --right-corners "$out/calibration/right_corners.yaml" \
  --object-points "$out/calibration/object_points.yaml" --image-size 1024x1024 \
  --out "$out/calibration/rig.yaml" --report "$out/calibration/report.json" | tail -n 6

echo
echo "== 2/4 Simulate $frames frames of the warehouse-basic scenario (1024x1024 fisheye pair)"
"$bin" simulate --scenario warehouse-basic --frames "$frames" --out "$out/sequence"

echo
echo "== 3/4 Run the pipeline: rectify -> SGM -> DEM -> obstacles (DEM, sliding window) -> classify -> fuse -> track -> vote"
"$bin" run --input "$out/sequence" --out "$out/run" --viz

echo
echo "== 4/4 Evaluate against the ground truth (Table II: detection; Table I: classification)"
"$bin" evaluate --gt "$out/sequence" --pred "$out/run/obstacles.jsonl" --report "$out/run/report.json"

echo
echo "== Summary"
echo "calibrated rig:   $out/calibration/rig.yaml (report: $out/calibration/report.json)"
echo "simulated clip:   $out/sequence (left/, right/, gt/)"
echo "obstacles:        $out/run/obstacles.jsonl, virtual scan: $out/run/scan.jsonl"
echo "timings:          $out/run/timing.json"
echo "pictures:         $out/run/viz/ (left fisheye with cuboids | DEM top view)"
[ -f "$out/run/overlay.mp4" ] && echo "video:            $out/run/overlay.mp4"
echo "evaluation:       $out/run/report.json"
