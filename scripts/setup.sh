#!/usr/bin/env bash
# Checks what the build and the tests need beyond the Rust toolchain and Python: nothing for
# the build (the HDF5 snapshots are written without the HDF5 library). The Python tests install
# their own packages (h5py, numpy, pytest) into a fresh virtual environment
# (scripts/test-python.sh).
set -euo pipefail
command -v cargo >/dev/null || { echo "setup: install the Rust toolchain (https://rustup.rs)" >&2; exit 1; }
command -v python3 >/dev/null || { echo "setup: install Python 3 (the Python package and its tests)" >&2; exit 1; }
