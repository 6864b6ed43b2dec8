#!/usr/bin/env bash
# Installs every Debian package vpod's build, tests, fuzzers and PCL oracle need.
# Idempotent: packages already present are left alone, so CI can call it on every run.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git python3
  libeigen3-dev libtbb-dev libembree-dev libnanoflann-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  liblzf-dev libtinyobjloader-dev nlohmann-json3-dev libcli11-dev
  libcairo2-dev fonts-dejavu-core
  clang-14 libclang-rt-14-dev
  libpcl-dev libopenmpi-dev
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
