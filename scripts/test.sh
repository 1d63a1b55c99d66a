#!/usr/bin/env bash
# Runs every test of the project: the Rust workspace's unit, integration and doc tests.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
