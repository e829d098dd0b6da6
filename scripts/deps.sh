#!/usr/bin/env bash
# Installs the Debian packages marey needs to build, test and render, when they are
# missing. As root it installs them; otherwise it prints the apt-get line and fails.
set -euo pipefail

# build tools, libraries (PNG, GIF, JPEG, sparse Cholesky, EGL/OpenGL ES through Mesa),
# the test framework, clang for the fuzzers, and the tools the tests and demo use
# (rsvg-convert turns plots into PNG), and what the Python package builds and tests with.
PACKAGES=(
  build-essential cmake pkg-config clang libclang-rt-dev
  libpng-dev libgif-dev libjpeg62-turbo-dev libsuitesparse-dev
  libmeshoptimizer-dev libdraco-dev libwebp-dev
  libegl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri
  libcmocka-dev python3 librsvg2-bin
  python3-dev python3-numpy python3-pytest python3-venv python3-setuptools python3-wheel
  libglfw3-dev xvfb xdotool
  parallel slurm-wlm munge python3-jsonschema
  emscripten chromium  # make web (docs/web.md) and the page tested in headless Chromium
)
OPTIONAL=(ffmpeg)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
want_optional=()
if [ "${MAREY_WITH_FFMPEG:-1}" = 1 ]; then
  for p in "${OPTIONAL[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || want_optional+=("$p")
  done
fi

if [ ${#missing[@]} -eq 0 ] && [ ${#want_optional[@]} -eq 0 ]; then
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  if [ ${#missing[@]} -eq 0 ]; then
    echo "deps: optional ${want_optional[*]} not installed (MP4 output falls back to GIF);" \
         "to add it: sudo apt-get install -y ${want_optional[*]}" >&2
    exit 0
  fi
  echo "deps: marey needs these Debian packages: ${missing[*]}" >&2
  echo "deps: run as root:  sudo apt-get update && sudo apt-get install -y ${missing[*]} ${want_optional[*]}" >&2
  exit 1
fi

echo "deps: installing ${missing[*]} ${want_optional[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -q >/dev/null
apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
if [ ${#want_optional[@]} -gt 0 ]; then
  apt-get install -y -q --no-install-recommends "${want_optional[@]}" >/dev/null ||
    echo "deps: optional ${want_optional[*]} could not be installed; MP4 output will fall back to GIF" >&2
fi
