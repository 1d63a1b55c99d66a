#!/usr/bin/env bash
# Installs the system packages the build needs when they are missing: HDF5's development files
# and pkg-config (the cargo feature `hdf5` of sph-cli links the system libhdf5). Debian/Ubuntu
# only, through apt-get (as root, or with sudo); elsewhere it says what to install.
set -euo pipefail
if ! command -v dpkg >/dev/null; then
    pkg-config --exists hdf5 2>/dev/null ||
        echo "setup: install HDF5 (≥ 1.10) with its headers, or build with --no-default-features" >&2
    exit 0
fi
missing=()
for p in libhdf5-dev pkg-config; do
    dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
sudo=()
[ "$(id -u)" -eq 0 ] || sudo=(sudo)
echo "setup: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq "${missing[@]}" >/dev/null
