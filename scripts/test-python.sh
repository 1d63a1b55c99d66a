#!/usr/bin/env bash
# Tests the Python package: builds and installs crates/sph-py (pip, with maturin as its build
# backend) into a fresh virtual environment at target/python-venv with numpy, h5py and pytest,
# builds the `sph` command (whose snapshots a test reads; SPH_BIN names another binary), then
# runs its pytest suite. Arguments go to pytest (e.g. -k couette). PYTHON picks the interpreter
# (default python3, which must be 3.9 or newer).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
rm -rf "$venv"
"${PYTHON:-python3}" -m venv "$venv"
export PIP_DISABLE_PIP_VERSION_CHECK=1
"$venv/bin/python" -m pip install --progress-bar off ./crates/sph-py numpy h5py msgpack pytest
if [ -z "${SPH_BIN:-}" ]; then
    cargo build -q -p sph-cli
    export SPH_BIN="$PWD/target/debug/sph"
fi
"$venv/bin/python" -m pytest crates/sph-py/tests "$@"
