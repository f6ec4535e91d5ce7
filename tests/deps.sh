#!/usr/bin/env bash
# Installs the Debian packages the build and the tests need, if any is missing.
# Sourced by tests/run.sh and pipelines/*.sh; safe to run again.
wf_packages=(meson ninja-build pkg-config gcc g++ clang libclang-rt-14-dev python3
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev libgstreamer-plugins-bad1.0-dev
  libgstrtspserver-1.0-dev gstreamer1.0-tools gstreamer1.0-plugins-base
  gstreamer1.0-plugins-good gstreamer1.0-plugins-bad
  check libopenmesh-dev libglm-dev valgrind
  gobject-introspection libgirepository1.0-dev python3-gi python3-gst-1.0
  libmeshoptimizer-dev libzstd-dev draco libdraco-dev python3-matplotlib)
# glTF 2.0, FBX and Collada in (meshio/assimp_io.cpp)
wf_packages+=(libassimp-dev)
# .ci/format and meson compile -C build clang-format
wf_packages+=(clang-format-14)
# the peers of tools/bench_rd.py besides meshoptimizer and Draco (optional)
wf_packages+=(liblzma-dev libeigen3-dev)

wf_install_deps() {
  local missing=() p
  for p in "${wf_packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "Installing missing packages: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq || return 1
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null || return 1
}
