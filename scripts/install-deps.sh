#!/usr/bin/env bash
# Installs every Debian package omnistereo's build, tests and demo need.
# Idempotent; runs as root (no sudo), or with sudo when run by a normal user.
# `install-deps.sh fuzz` adds clang and libFuzzer for `make fuzz` (docs/reliability.md);
# `install-deps.sh browser` adds Chromium, which the HTML report's test opens the page in (CI
# installs it; without it that one test is skipped). `make test` needs neither.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libopencv-dev libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  libfmt-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
)
if [[ ${1:-} == fuzz ]]; then packages+=(clang libclang-rt-dev); fi
# A browser engine for the HTML report's test (scripts/check-report.sh; skipped without it).
if [[ ${1:-} == browser ]]; then packages+=(chromium); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
