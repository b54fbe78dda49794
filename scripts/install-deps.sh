#!/usr/bin/env bash
# Installs every Debian package ShakeArray builds, tests or plots with.
# Safe to run again: packages already present are skipped without touching the network.
set -euo pipefail
packages=(
  build-essential cmake ccache
  libeigen3-dev            # Eigen 3.4: linear algebra, state space
  libhwy-dev               # Highway: SIMD with run-time dispatch for the tick (core/dense_kernel.hpp)
  libkissfft-dev           # KISS FFT (BSD-3-Clause): every FFT (core/fft.hpp)
  libhdf5-dev              # HDF5 records (.h5) for identify (identify/lab_data)
  libceres-dev             # Ceres 2.1: identification (identify/)
  libmatio-dev pkg-config  # MATLAB .mat records (identify/lab_data)
  libnlopt-cxx-dev         # NLopt 2.7 C++ API: gain tuning
  libgtest-dev             # GoogleTest: tests/
  catch2                   # Catch2 v2: speed benchmarks (bench/)
  libtomlplusplus-dev      # toml++ 3: configuration files
  libssl-dev               # OpenSSL: the SHA-256 of a compensator plugin (experiments/runs/plugins)
  nlohmann-json3-dev       # JSON output (config.json, state-space export)
  liblapacke-dev           # LAPACK balancing and eigenvalues (dgebal, dgeev)
  python3 python3-matplotlib python3-numpy   # figures (tools/*.py)
  pybind11-dev python3-dev python3-pybind11 python3-pytest   # the Python module (python/) and its tests
  clang libclang-rt-14-dev                   # libFuzzer targets (fuzz/, scripts/fuzz.sh)
  slurm-wlm munge          # a one-node Slurm for the suite's cluster test (tests/slurm_test.sh)
  doxygen                  # the API reference from the headers (docs/Doxyfile)
  octave octave-control    # the Octave client of --format mat (tests/octave/) and example 11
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
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
