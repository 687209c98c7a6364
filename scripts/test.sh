#!/usr/bin/env bash
# The test command: installs dependencies, builds, runs the whole test suite with ctest.
# Tests labelled `realdata` read ../shared/data and skip (with a message) where it is absent.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/install_deps.sh"
bash "$ROOT/scripts/build.sh"
cd "${TOI_BUILD_DIR:-$ROOT/build}"
ctest --output-on-failure -j "$(nproc)" "$@"
