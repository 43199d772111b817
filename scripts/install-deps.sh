#!/usr/bin/env bash
# Installs exactly the Debian 12 packages jamkit needs that this machine lacks.
# Idempotent: when everything is present it only checks, in well under a second.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libsuitesparse-dev coinor-libipopt-dev libgsl-dev libhdf5-dev libblas-dev liblapack-dev
  libopenblas0-openmp
  catch2 libcli11-dev libtomlplusplus-dev libfmt-dev nlohmann-json3-dev
  python3 python3-numpy python3-h5py python3-matplotlib
  pybind11-dev python3-dev python3-pytest
  lammps openmpi-bin
)
# libopenblas0-openmp: an optimized BLAS under CHOLMOD/SPQR/MUMPS (Debian alternatives pick it
# over the reference BLAS); its OpenMP build runs serially inside our own parallel regions.
# pybind11-dev, python3-dev: the Python module `jamkit` (python/, docs/python.md); python3-pytest:
# its tests.
# lammps + openmpi-bin: `jamkit export lammps` runs are tested end to end (docs/lammps.md);
# the test is skipped only where they are missing.
# Optional peers for benchmarks (not needed to build or test): hyperfine.
# Optional for fuzzing (scripts/fuzz.sh; not needed to build or test — the test suite replays the
# fuzz corpora with the normal compiler): clang-14 and libFuzzer.
for flag in "$@"; do
  case "$flag" in
    --with-bench) packages+=(hyperfine) ;;
    --with-fuzz) packages+=(clang-14 libfuzzer-14-dev libomp-14-dev) ;;
    *) echo "install-deps: unknown flag $flag (--with-bench, --with-fuzz)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
