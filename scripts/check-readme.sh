#!/usr/bin/env bash
# Runs every example of a Markdown file's ```sh blocks, in order, in an empty folder, and fails on
# the first command that fails (issue 19: the README's examples run as written).
#
#   scripts/check-readme.sh BIN_DIR [FILE.md]    (default: README.md beside this script's folder)
#
# BIN_DIR holds the built `omnistereo`; it goes first on PATH. Lines starting with `make ` (the
# newcomer's commands, which would build again) are skipped; `\`-continued lines are joined; a
# `#` comment after a command is dropped. So that the whole file runs in a minute or two on a
# short clip, every `--frames N` above CLIP_FRAMES (default 6) becomes CLIP_FRAMES and
# `bench scenes --seeds A:B` takes the seed A alone. Each rewrite is printed. HOME is the
# empty folder too, so scene caches start empty and nothing of the user's is touched.
set -euo pipefail

bin_dir=$(cd "${1:?usage: check-readme.sh BIN_DIR [FILE.md]}" && pwd)
doc=$(cd "$(dirname "$0")/.." && pwd)/README.md
[[ $# -ge 2 ]] && doc=$(cd "$(dirname "$2")" && pwd)/$(basename "$2")
clip=${CLIP_FRAMES:-6}
[[ -x "$bin_dir/omnistereo" ]] || { echo "check-readme: no omnistereo in $bin_dir" >&2; exit 2; }
[[ -f "$doc" ]] || { echo "check-readme: no such file: $doc" >&2; exit 2; }

work=$(mktemp -d "${TMPDIR:-/tmp}/omnistereo-readme.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
export PATH="$bin_dir:$PATH" HOME="$work"

# The commands of the ```sh blocks, one a line, continuations joined, comments dropped.
mapfile -t commands < <(awk -v q="'" '
  BEGIN { comment = "[[:space:]]+#[^" q "\"]*$" }
  /^```sh[[:space:]]*$/ { inside = 1; next }
  /^```/ { inside = 0; next }
  !inside { next }
  {
    line = $0
    if (pending != "") { line = pending " " line; pending = "" }
    if (line ~ /\\[[:space:]]*$/) { sub(/\\[[:space:]]*$/, "", line); pending = line; next }
    sub(comment, "", line)   # a trailing comment (no quote after the #)
    gsub(/[[:space:]]+/, " ", line); sub(/^ /, "", line); sub(/ $/, "", line)
    if (line == "" || line ~ /^#/ || line ~ /^make /) next
    print line
  }' "$doc")
[[ ${#commands[@]} -gt 0 ]] || { echo "check-readme: no \`\`\`sh commands in $doc" >&2; exit 2; }

shorten() {
  local c=$1 n
  while [[ $c =~ --frames\ ([0-9]+)([^0-9:]|$) ]]; do
    n=${BASH_REMATCH[1]}
    (( n <= clip )) && break
    c=${c/--frames $n/--frames $clip}
  done
  if [[ $c =~ bench\ scenes.*--seeds\ ([0-9]+):([0-9]+) ]]; then
    c=${c/--seeds ${BASH_REMATCH[1]}:${BASH_REMATCH[2]}/--seeds ${BASH_REMATCH[1]}:$(( BASH_REMATCH[1] + 1 ))}
  fi
  printf '%s' "$c"
}

start=$(date +%s)
i=0
for c in "${commands[@]}"; do
  i=$((i + 1))
  run=$(shorten "$c")
  if [[ $run != "$c" ]]; then
    echo "[$i/${#commands[@]}] $c"
    echo "        (short clip: $run)"
  else
    echo "[$i/${#commands[@]}] $c"
  fi
  t0=$(date +%s)
  if ! bash -c "$run" > "$work/.out" 2>&1; then
    echo "check-readme: FAILED in $doc: $c" >&2
    tail -n 30 "$work/.out" >&2
    exit 1
  fi
  echo "        ok ($(( $(date +%s) - t0 )) s)"
done
echo "check-readme: ${#commands[@]} commands of $doc ran in $(( $(date +%s) - start )) s"
