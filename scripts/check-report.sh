#!/usr/bin/env bash
# Opens an `omnistereo report` page in a real browser engine (headless Chromium) and checks that
# it renders and that every image on it decoded (issue 19). The page's own script writes
# <body data-images="ok N/N"> once loaded; --dump-dom shows it after the page ran.
#
#   scripts/check-report.sh BIN_DIR [SCREENSHOT.png]
#
# Exits 77 (ctest: skipped) when no Chromium is installed: `scripts/install-deps.sh browser`
# installs it (CI does).
set -euo pipefail

bin=$(cd "${1:?usage: check-report.sh BIN_DIR [SCREENSHOT.png]}" && pwd)/omnistereo
shot=${2:-}
browser=$(command -v chromium || command -v chromium-browser || command -v google-chrome || true)
if [[ -z $browser ]]; then
  echo "check-report: no Chromium found (scripts/install-deps.sh browser installs it); skipped"
  exit 77
fi
work=$(mktemp -d "${TMPDIR:-/tmp}/omnistereo-report.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"

"$bin" --quiet simulate --scenario warehouse-basic --frames 4 --out seq > /dev/null
"$bin" --quiet run --input seq --out out --viz > /dev/null
"$bin" report --run out --gt seq --out report.html

# Chromium wants a writable home and no sandbox as root in a container.
export HOME="$work"
flags=(--headless --no-sandbox --disable-gpu --disable-dev-shm-usage --hide-scrollbars
       --virtual-time-budget=10000)
dom=$(timeout 120 "$browser" "${flags[@]}" --dump-dom "file://$work/report.html" 2> "$work/browser.log")
state=$(grep -o 'data-images="[^"]*"' <<< "$dom" | head -1 | sed 's/data-images="\(.*\)"/\1/')
echo "check-report: the browser says the images are: ${state:-unknown}"
if [[ ! $state =~ ^ok\ ([0-9]+)/([0-9]+)$ ]] || (( BASH_REMATCH[1] < 5 )); then
  echo "check-report: FAILED: expected 'ok N/N' with N >= 5 (3 plots, 2+ frames)" >&2
  tail -n 20 "$work/browser.log" >&2
  exit 1
fi
for section in "Tables" "Time per stage" "Recall by distance and by class" "Frames" "Video"; do
  grep -q "<h2>$section</h2>" <<< "$dom" || { echo "check-report: FAILED: no section '$section'" >&2; exit 1; }
done
grep -q "<video" <<< "$dom" || { echo "check-report: FAILED: no video element" >&2; exit 1; }

png="$work/shot.png"
timeout 120 "$browser" "${flags[@]}" --window-size=1280,2400 --screenshot="$png" \
  "file://$work/report.html" >> "$work/browser.log" 2>&1
size=$(stat -c %s "$png" 2> /dev/null || echo 0)
(( size > 20000 )) || { echo "check-report: FAILED: screenshot of $size bytes" >&2; exit 1; }
[[ -n $shot ]] && cp "$png" "$shot"
echo "check-report: the report renders ($size-byte screenshot)"
