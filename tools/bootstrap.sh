#!/usr/bin/env bash
# Installs the Debian packages coxa needs to build and test, if any is missing.
# Runs apt-get as root (directly, or through sudo when available). Safe to run repeatedly:
# when everything is present it does nothing and needs no network.
set -euo pipefail

packages=(
  cmake make g++ pkg-config
  libeigen3-dev libhdf5-dev zlib1g-dev libgdcm-dev
  libcli11-dev libtomlplusplus-dev libspdlog-dev libfmt-dev
  libgtest-dev libbenchmark-dev
  libinsighttoolkit5-dev libboost-graph-dev   # the segmentation (docs/dependencies.md)
  chromium fonts-dejavu-core   # the report's browser test (headless screenshot)
  libopenmpi-dev openmpi-bin
  clang libclang-rt-14-dev   # libFuzzer and the sanitizer runtimes of tools/fuzz.sh (docs/dependencies.md)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "bootstrap: all build dependencies are installed"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  sudo_cmd=()
elif command -v sudo >/dev/null 2>&1; then
  sudo_cmd=(sudo)
else
  echo "bootstrap: missing packages: ${missing[*]}; run as root or install them with apt-get" >&2
  exit 1
fi

echo "bootstrap: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
