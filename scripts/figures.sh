#!/usr/bin/env bash
# Regenerates the figures the docs quote as "current" (docs/dem.md, docs/tracking.md,
# docs/classification.md, docs/fusion.md, README "Status and limitations"), with the commands
# those tables name, and writes their outputs to OUT:
#   OUT/heldout/     bench scenes on the held-out random seeds 500-509 (generator 2, 60 frames)
#   OUT/builtin/     bench scenes on warehouse-basic and occlusion (60 frames)
#   OUT/busy.txt     run + evaluate on warehouse-busy, 200 frames: Tables I and II, tracking
#   OUT/summary.txt  the lines the docs quote, gathered
# Sequences are cached (~/.cache/omnistereo/scenes), so a rerun only runs and evaluates again.
# Takes about 10-15 minutes on 2 cores the first time.
#
#   scripts/figures.sh BIN_DIR OUT
set -euo pipefail
bin=$(cd "${1:?usage: figures.sh BIN_DIR OUT}" && pwd)/omnistereo
out=${2:?usage: figures.sh BIN_DIR OUT}
mkdir -p "$out"
out=$(cd "$out" && pwd)

"$bin" bench scenes --seeds 500:510 --frames 60 --out "$out/heldout" > "$out/heldout.txt"
"$bin" bench scenes --seeds '' --scenarios warehouse-basic,occlusion --frames 60 \
  --out "$out/builtin" > "$out/builtin.txt"

cache=${XDG_CACHE_HOME:-$HOME/.cache}/omnistereo/scenes
busy=$(ls -d "$cache"/warehouse-busy-* 2> /dev/null | head -1 || true)
if [[ -z $busy || $(($(wc -l < "$busy/frames.csv") - 1)) -lt 200 ]]; then
  busy="$out/busy-seq"
  [[ -d $busy ]] || "$bin" --quiet simulate --scenario warehouse-busy --frames 200 --out "$busy"
fi
rm -rf "$out/busy-run"
"$bin" --quiet run --input "$busy" --out "$out/busy-run" > "$out/busy-run.txt"
"$bin" evaluate --gt "$busy" --pred "$out/busy-run/obstacles.jsonl" > "$out/busy.txt"

{
  echo "== held-out seeds 500-509 (bench scenes): mean and worst"
  grep -E "^(scene|mean|worst) " "$out/heldout.txt"
  echo "== warehouse-basic, occlusion (bench scenes)"
  grep -E "^(scene|warehouse-basic|occlusion) " "$out/builtin.txt"
  echo "== warehouse-busy, 200 frames: Table II (pedestrians)"
  sed -n '/^Pedestrians/,/^(paper/p' "$out/busy.txt"
  echo "== warehouse-busy: Table I"
  sed -n '/^Classification/,/^accuracy/p' "$out/busy.txt"
  echo "== warehouse-busy: tracking, final list"
  grep -E "^Final list \(tracked\)" "$out/busy.txt"
  echo "== warehouse-busy: frames/s"
  grep -E "frames/s" "$out/busy-run.txt" || true
} > "$out/summary.txt"
cat "$out/summary.txt"
