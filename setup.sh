#!/usr/bin/env bash
# Installs the Debian 12 packages that twist needs to build, test and simulate.
# Idempotent: when everything is already there it prints nothing and exits 0.
#   ./setup.sh          install what is missing
#   ./setup.sh --list   print the package list, one a line (read by tests/test_setup.sh, which
#                       checks that every file the build and the tests use comes from it)
set -euo pipefail

PKGS=(
  # toolchain: a minimal Debian 12 root has none of it
  g++ cmake make git pkg-config ca-certificates
  # estimator
  libeigen3-dev libceres-dev libyaml-cpp-dev libcli11-dev libhdf5-dev
  libopencv-dev
  # simulator: MuJoCo's CMake config needs Qhull beside it; FindOpenGL's EGL and OpenGL
  # components need libEGL.so and libOpenGL.so (GLVND); Mesa gives the headless llvmpipe driver
  libmujoco-dev libqhull-dev
  libegl-dev libegl1 libopengl-dev libgl-dev libgl1-mesa-dri libegl-mesa0
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # robustness: mutated inputs (zzuf); the readers' libFuzzer targets (clang and its runtimes)
  zzuf clang libclang-rt-14-dev
  # ROS 1 bags in twist-convert (rosbag_storage, the standard messages) and the bag tests (ROS's Python)
  librosbag-storage-dev libsensor-msgs-dev libgeometry-msgs-dev libnav-msgs-dev libtf2-msgs-dev libstd-msgs-dev
  python3-rosbag python3-genmsg python3-genpy python3-sensor-msgs python3-geometry-msgs python3-nav-msgs
  python3-tf2-msgs python3-std-msgs python3-yaml
  # Python: the bindings (python/: pybind11, Debian's interpreter with its headers, numpy), the
  # plots (twist-plot: matplotlib), their tests (pytest; h5py reads events.h5 independently of
  # the C++ reader)
  pybind11-dev python3-dev python3-numpy python3-matplotlib python3-pytest python3-h5py
)

if [ "${1:-}" = "--list" ]; then
  printf '%s\n' "${PKGS[@]}"
  exit 0
fi

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup.sh: done"
