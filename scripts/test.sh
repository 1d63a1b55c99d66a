#!/usr/bin/env bash
# Runs every test of the project: the Rust workspace's unit, integration and doc tests, then
# the Python package's pytest suite in a fresh virtual environment (scripts/test-python.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
scripts/test-python.sh
