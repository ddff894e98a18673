#!/usr/bin/env bash
# Installs every Debian package lfsim needs to build, test and benchmark.
# Non-interactive and idempotent: packages already present are left alone.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libegl-dev libegl-mesa0 libgl-dev libosmesa6-dev libglm-dev libeigen3-dev libopencv-dev libbox2d-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libspng-dev libdeflate-dev zlib1g-dev libjpeg-dev
  mate-backgrounds ukui-wallpapers
  clang-15 libfuzzer-15-dev
  slurm-wlm munge
  pybind11-dev python3-dev python3-numpy python3-pytest
  python3-torch
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]})); then
  sudo=""
  [[ $(id -u) -eq 0 ]] || sudo="sudo"
  echo "setup: installing ${missing[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
