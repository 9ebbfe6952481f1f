#!/usr/bin/env bash
# Installs the Debian 12 packages that building and testing this project need.
# Idempotent: asks dpkg what is missing, runs `apt-get update` at most once,
# and installs only the missing packages. Prints what it does.
set -euo pipefail

# What the project itself uses.
project_packages=(
  build-essential cmake ninja-build pkg-config git
  paraview paraview-dev python3-paraview   # ParaView 5.11 with its VTK 9.2
  libopenmpi-dev openmpi-bin                # MPI for the distributed mapper
  libopenexr-dev                            # OpenEXR image output
  googletest libgtest-dev libgmock-dev      # unit tests
  libbenchmark-dev                          # micro benchmarks
  xvfb xauth                                # an X server for rendering tests
  zfp                                       # decodes the shared Open SciVis volumes
  invesalius-examples                       # the CT of the default scene
  clang-format                              # the formatting test
  python3-numpy python3-matplotlib          # benchmark plots (ParaView's Python)
)

# What ParaView's CMake package configuration looks for when the project
# calls find_package(ParaView): the development files of the libraries
# Debian's ParaView/VTK were built against. Without them the configure fails.
paraview_config_packages=(
  qtbase5-dev qttools5-dev libqt5svg5-dev libqt5x11extras5-dev
  libqt5opengl5-dev qtxmlpatterns5-dev-tools libutfcpp-dev
  libhdf5-openmpi-dev libogg-dev libtheora-dev libtiff-dev libpng-dev
  libjpeg-dev libnetcdf-dev liblzma-dev liblz4-dev libglew-dev libgl2ps-dev
  libgdal-dev libfreetype-dev libavcodec-dev libavformat-dev libavutil-dev
  libswscale-dev libeigen3-dev libexpat1-dev libboost-dev
  libdouble-conversion-dev libxml2-dev zlib1g-dev libx11-dev libgl-dev
  libxt-dev
)

wanted=("${project_packages[@]}" "${paraview_config_packages[@]}")
missing=()
for p in "${wanted[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#wanted[@]} packages are installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${#missing[@]} missing packages: ${missing[*]}"
echo "setup: apt-get update"
$SUDO apt-get update -q
echo "setup: apt-get install"
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "setup: done"
