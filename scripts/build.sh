#!/usr/bin/env bash
# Configures and builds toi in Release into ./build (ccache when available).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${TOI_BUILD_DIR:-$ROOT/build}"
# ccache keyed on paths relative to the checkout, so fresh clones share the cache. No
# include_file_mtime / include_file_ctime sloppiness: those switch off ccache's guard against a
# header edited while a compile runs, which once cached an object built from a stale header.
export CCACHE_BASEDIR="$ROOT"
export CCACHE_NOHASHDIR=1
export CCACHE_SLOPPINESS="${CCACHE_SLOPPINESS:-pch_defines,time_macros}"
LAUNCHER=()
if command -v ccache >/dev/null 2>&1; then LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
start=$(date +%s)
cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release "${LAUNCHER[@]}" ${TOI_CMAKE_ARGS:-}
cmake --build "$BUILD_DIR" -j "${TOI_JOBS:-$(nproc)}"
echo "[build] $BUILD_DIR: $(( $(date +%s) - start )) s"
