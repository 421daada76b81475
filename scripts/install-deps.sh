#!/usr/bin/env bash
# Installs every build and test dependency from Debian 12's archive, skipping what is present.
# Run as root (or with sudo available). Idempotent: a second run installs nothing.
set -euo pipefail

packages=(
  build-essential cmake ccache pkg-config
  libembree-dev          # Embree 3: ray queries
  libopenmesh-dev        # OpenMesh: mesh files (PLY, OFF, STL, OBJ)
  libcgal-dev            # CGAL: triangulation and isotropic remeshing
  libglm-dev             # GLM: vector maths
  libopenimageio-dev     # OpenImageIO: EXR, PNG, HDR
  openimageio-tools      # its CMake config names /usr/bin/iconvert; without it CMake refuses to configure
  libeigen3-dev          # Eigen: linear algebra
  catch2                 # Catch2 v2: tests
  libtbb-dev             # oneTBB: threads
  libcli11-dev           # CLI11: the command line
  nlohmann-json3-dev     # nlohmann-json: the scene format
  libpcg-cpp-dev         # PCG: random numbers
  libbenchmark-dev       # Google Benchmark
  libboost-dev           # Boost.Math: χ² distribution in the statistical tests (also used by CGAL)
  python3                # scenes/tools scripts
  python3-numpy python3-matplotlib  # compare/report.py: the report's plots and false-colour maps
  python3-dev pybind11-dev python3-pybind11  # the Python module (python/)
  python3-scipy python3-pytest  # the Python package's sparse matrices, and its tests
  libopenmpi-dev openmpi-bin  # MPI: lambert formfactor across ranks (mpirun)
  chromium               # the test that opens the report in a headless browser
  clang libclang-rt-14-dev  # libFuzzer and the fuzz targets (scripts/fuzz.sh)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
