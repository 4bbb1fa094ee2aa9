#!/usr/bin/env bash
# `make fuzz`: builds the libFuzzer harnesses with clang in BUILD (default build-fuzz) and runs
# each for SECONDS (default 60), up to JOBS at once, from its seed corpus fuzz/corpus/NAME (new
# inputs go to BUILD/corpus/NAME, findings to BUILD/artifacts/NAME). Prints one line a harness:
# name, runs, result. Exits 1 on any crash, leak, sanitizer report, timeout or out-of-memory.
set -euo pipefail
BUILD=${1:-build-fuzz}
SECONDS_EACH=${2:-60}
JOBS=${3:-$(nproc)}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"

if [[ ! -f $BUILD/build.ninja ]]; then
  launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  # -O1: quick to build, and fast enough to fuzz; -g for the sanitizers' stack traces.
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DOMNI_FUZZ=ON -DOMNI_BUILD_TESTS=OFF -DOMNI_BUILD_BENCH=OFF "${launcher[@]}" >/dev/null
fi
cmake --build "$BUILD" --target omni_fuzz -j "$JOBS"

names=()
for dir in fuzz/corpus/*/; do names+=("$(basename "$dir")"); done

run_one() {  # NAME: runs one harness, writes BUILD/logs/NAME.log and BUILD/logs/NAME.result
  local name=$1 bin="$BUILD/fuzz/fuzz_$1"
  mkdir -p "$BUILD/corpus/$name" "$BUILD/artifacts/$name" "$BUILD/logs"
  local rc=0
  # -timeout: one input over 10 s is a hang; -rss_limit_mb: a parser allocating without bound.
  "$bin" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$BUILD/artifacts/$name/" "$BUILD/corpus/$name" "fuzz/corpus/$name" \
    >"$BUILD/logs/$name.log" 2>&1 || rc=$?
  local runs result
  runs=$(grep -ao 'stat::number_of_executed_units: *[0-9]*' "$BUILD/logs/$name.log" | tail -1 |
         grep -o '[0-9]*$' || true)
  local log="$BUILD/logs/$name.log" asan
  asan=$(grep -ao 'ERROR: AddressSanitizer: [a-zA-Z-]*' "$log" | head -1 | awk '{print $3}' || true)
  if [[ $rc -eq 0 ]]; then result=ok
  elif grep -aq 'ERROR: libFuzzer: timeout' "$log"; then result=timeout
  elif grep -aq 'out-of-memory' "$log"; then result=out-of-memory
  elif grep -aq 'LeakSanitizer' "$log"; then result=leak
  elif grep -aq 'runtime error:' "$log"; then result=undefined-behaviour
  elif grep -aq 'terminate called' "$log"; then result=uncaught-exception
  elif [[ -n $asan ]]; then result="address-sanitizer ($asan)"
  else result="crash (exit $rc)"
  fi
  printf '%-20s %12s runs  %s\n' "$name" "${runs:-?}" "$result" >"$BUILD/logs/$name.result"
}
export -f run_one
export BUILD SECONDS_EACH

printf '%s\n' "${names[@]}" | xargs -P "$JOBS" -I{} bash -c 'run_one {}'
status=0
for name in "${names[@]}"; do
  cat "$BUILD/logs/$name.result"
  grep -q ' ok$' "$BUILD/logs/$name.result" || status=1
done
[[ $status -eq 0 ]] || echo "findings: $BUILD/artifacts/NAME/, logs: $BUILD/logs/NAME.log" >&2
exit $status
