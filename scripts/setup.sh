#!/usr/bin/env bash
# Installs the Debian 12 packages that building and testing this project need.
# Idempotent: asks dpkg what is missing, runs `apt-get update` at most once,
# and installs only the missing packages. Prints what it does.
#
# The top-level CMakeLists.txt asks ParaView and VTK for the components it
# uses only (find_package(... COMPONENTS ...)); their CMake configs then look
# for the external packages of those modules alone, not for those of every
# ParaView/VTK module (Qt extras, HDF5, NetCDF, GDAL, FFmpeg, ... are no
# longer needed for a build). Packages pulled in as dependencies (Eigen and
# qttools5-dev-tools by paraview-dev, libgl-dev and libglu1-mesa-dev by
# libglew-dev, libimath-dev by libopenexr-dev) are not listed.
set -euo pipefail

# What the project itself uses.
project_packages=(
  build-essential cmake ninja-build pkg-config git   # build tools (git: check-format.sh)
  paraview paraview-dev python3-paraview   # ParaView 5.11 with its VTK 9.2; the GUI, pvserver, pvpython and pvbatch for tests
  libopenmpi-dev openmpi-bin                # MPI for the distributed mapper; mpiexec for tests
  libopenexr-dev                            # OpenEXR image output (OpenEXR::OpenEXR)
  nlohmann-json3-dev libzfp-dev libarchive-dev  # scene files: JSON, zfp volumes, InVesalius projects
  mricron-data                              # the brain MRI scene (ch2better.nii.gz)
  googletest libgtest-dev                   # unit tests (GTest::gtest_main; no gmock is used)
  libbenchmark-dev                          # micro benchmarks (benchmark::benchmark_main)
  xvfb xauth                                # an X server for rendering tests (xvfb-run)
  invesalius-examples                       # the CT of the default scene (Cranium.inv3)
  clang-format                              # the formatting test
  clang-14 libclang-rt-14-dev libomp-14-dev # the fuzzers (scripts/fuzz.sh): clang, libFuzzer, OpenMP for zfp's CMake config
  python3-numpy python3-matplotlib          # benchmark plots (Testing/Bench/bench_frame_time.py)
  valgrind                                  # instruction, branch and cache counts of a frame (scripts/count-frame-instructions.sh)
)

# Needed only because ParaView's/VTK's CMake configuration insists, not by
# our code (which includes no GL, X11, Python or Qt header):
paraview_config_packages=(
  # VTK::RenderingOpenGL2 (apps, tests) has GLEW::GLEW and X11::X11 in its
  # link interface; VTK's config requires find_package(X11) and GLEW.
  libglew-dev libx11-dev
  # ZLIB::ZLIB: find_dependency(ZLIB) of OpenEXR's config, and VTK::zlib.
  zlib1g-dev
  # VTK::Python (in every Debian ParaView) has Python3::Module in its link
  # interface: FindPython3 Development.Module needs Python.h.
  python3-dev
  # Debian's ParaView has PARAVIEW_USE_QT=ON, so paraview_add_plugin builds
  # the plugin's help from its XML: find_package(Qt5 COMPONENTS Help)
  # (Qt5HelpConfig in qttools5-dev, which needs Qt5Core/Gui/Widgets/Sql of
  # qtbase5-dev; qhelpgenerator) and the xmlpatterns tool. Not needed if
  # paraview_plugin_build gets DISABLE_XML_DOCUMENTATION ON.
  qtbase5-dev qttools5-dev qtxmlpatterns5-dev-tools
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
