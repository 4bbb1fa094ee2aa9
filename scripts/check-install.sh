#!/usr/bin/env bash
# `make check-install`, and the suite's test install.package (so `make test` and CI): installs a built tree into a temporary prefix and proves
# the package works for someone who has only the install (docs/api.md):
#   1. `cmake --install BUILD --prefix P`, and the files a user needs are there;
#   2. the installed binary, run from an empty folder, renders a tiny clip (the installed
#      scenarios) and runs the pipeline on it with the installed models;
#   3. examples/stream_obstacles, copied out of the source tree, is configured with only
#      -DCMAKE_PREFIX_PATH=P (find_package(omnistereo)), built, and streams the clip, printing
#      obstacles.
# Usage: scripts/check-install.sh [BUILD_DIR]   (default build; the tree must be built)
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:-build}" && pwd)"
start=$(date +%s)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/omnistereo-install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
fail() { echo "check-install: FAILED: $*" >&2; exit 1; }

echo "check-install: cmake --install $build --prefix $prefix"
cmake --install "$build" --prefix "$prefix" > "$tmp/install.log"
for f in bin/omnistereo lib/cmake/omnistereo/omnistereoConfig.cmake \
         lib/cmake/omnistereo/omnistereoConfigVersion.cmake lib/libomni_pipeline.a \
         include/omni/core/error.hpp include/omni/pipeline/pipeline.hpp \
         share/omnistereo/models/pedestrian-acf.json share/omnistereo/models/obstacle-classifier.json \
         share/omnistereo/scenarios/warehouse-basic.yaml share/omnistereo/data/README.md; do
  [ -e "$prefix/$f" ] || fail "$f not installed"
done
[ ! -e "$prefix/include/omni/core/testing.hpp" ] || fail "a test helper header was installed"

# The installed binary from an empty folder: 3 frames of warehouse-basic at 384 x 384 px.
mkdir "$tmp/run"
cd "$tmp/run"
bin="$prefix/bin/omnistereo"
"$bin" simulate --scenario warehouse-basic --dump-config | sed 's/image_size: 1024 /image_size: 384 /' > small.yaml
grep -q 'image_size: 384' small.yaml || fail "the scenario dump has no 'image_size: 1024'"
"$bin" --quiet simulate --scenario small.yaml --frames 3 --out clip
"$bin" run --input clip --out out > run.log 2>&1 || { cat run.log; fail "omnistereo run"; }
for model in pedestrian-acf.json obstacle-classifier.json; do
  grep -q "$prefix/share/omnistereo/models/$model" run.log ||
    { cat run.log; fail "the installed binary did not use the installed models/$model"; }
done
[ "$(wc -l < out/obstacles.jsonl)" -eq 3 ] || fail "run wrote $(wc -l < out/obstacles.jsonl) obstacle lines, expected 3"

# The example, outside the source tree, against the installed package only.
cp -r "$src/examples/stream_obstacles" "$tmp/example-src"
generator=()
if command -v ninja > /dev/null; then generator=(-G Ninja); fi
cmake -S "$tmp/example-src" -B "$tmp/example" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" > "$tmp/example-configure.log" ||
  { cat "$tmp/example-configure.log"; fail "configuring examples/stream_obstacles"; }
grep -q "$src" "$tmp/example/CMakeCache.txt" && fail "the example's build names the source tree"
cmake --build "$tmp/example" > "$tmp/example-build.log" ||
  { cat "$tmp/example-build.log"; fail "building examples/stream_obstacles"; }
"$tmp/example/stream_obstacles" clip > stream.log 2> stream.err || { cat stream.log stream.err; fail "stream_obstacles"; }
[ "$(grep -c '^frame ' stream.log)" -eq 3 ] || { cat stream.log; fail "stream_obstacles printed no line for each of the 3 frames"; }
grep -q '^  id ' stream.log || { cat stream.log; fail "stream_obstacles printed no obstacle"; }
grep -q "window detector: $prefix/share/omnistereo/models/pedestrian-acf.json" stream.log ||
  { cat stream.log; fail "stream_obstacles did not load the installed models"; }
head -n 6 stream.log | sed 's/^/  | /'
echo "check-install: passed in $(( $(date +%s) - start )) s"
