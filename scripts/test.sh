#!/usr/bin/env bash
# The test command: installs dependencies, builds, runs the whole test suite with ctest, then the
# ASan + UBSan subset (scripts/sanitize.sh, in build-asan; TOI_TEST_SANITIZERS=0 skips it).
# Tests labelled `realdata` read ../shared/data and skip (with a message) where it is absent;
# `install` ones install the build into a folder and build examples/cpp against it, and make
# and unpack the Debian package. Extra arguments go to the first ctest.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/install_deps.sh"
bash "$ROOT/scripts/build.sh"
(cd "${TOI_BUILD_DIR:-$ROOT/build}" && ctest --output-on-failure -j "$(nproc)" "$@")
if [ "${TOI_TEST_SANITIZERS:-1}" = 1 ]; then bash "$ROOT/scripts/sanitize.sh"; fi
