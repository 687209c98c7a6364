#!/usr/bin/env bash
# The test command: installs dependencies, builds, runs the whole test suite with ctest; with
# TOI_TEST_SANITIZERS=1 also the ASan + UBSan subset (scripts/sanitize.sh: the test binaries that
# do not link LibTorch, in build-asan). Tests labelled `realdata` read ../shared/data and skip
# (with a message) where it is absent. Extra arguments go to the first ctest.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/install_deps.sh"
bash "$ROOT/scripts/build.sh"
(cd "${TOI_BUILD_DIR:-$ROOT/build}" && ctest --output-on-failure -j "$(nproc)" "$@")
if [ "${TOI_TEST_SANITIZERS:-0}" = 1 ]; then bash "$ROOT/scripts/sanitize.sh"; fi
