#!/usr/bin/env bash
# ASan + UBSan build of the test suite (-DTOI_SANITIZE=ON) in its own folder, then ctest.
#   scripts/sanitize.sh [CTEST ARGS ...]
# By default: every test binary that does not link LibTorch (core, data, eval, synth, prep,
# reliability, ...: found from the build files, so new binaries join by themselves). LibTorch is
# not instrumented, and its binaries under ASan are slow and report the library's own leaks;
# TOI_SANITIZE_ALL=1 builds and runs every test binary. A sanitizer report fails the test
# (halt_on_error), so a passing run means no report. Build folder: $TOI_SANITIZE_BUILD_DIR
# (default build-asan).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${TOI_SANITIZE_BUILD_DIR:-$ROOT/build-asan}"
JOBS="${TOI_JOBS:-2}"
export CCACHE_BASEDIR="$ROOT" CCACHE_NOHASHDIR=1
export CCACHE_SLOPPINESS="${CCACHE_SLOPPINESS:-pch_defines,time_macros}"
LAUNCHER=()
if command -v ccache >/dev/null 2>&1; then LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
start=$(date +%s)
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${LAUNCHER[@]}" \
  -DTOI_SANITIZE=ON -DTOI_BUILD_TESTS=ON -DTOI_BUILD_BENCH=OFF >/dev/null

# Test binaries and whether each links LibTorch, from the link statements of build.ninja.
mapfile -t rows < <(awk '
  /^build tests\/[^ ]*\/test_[A-Za-z0-9_]*: CXX_EXECUTABLE_LINKER/ {
    name = $2; sub(/:$/, "", name); sub(/.*\//, "", name); cur = name; next }
  cur != "" && /^  LINK_LIBRARIES = / { print cur, ($0 ~ /libtorch/ ? "torch" : "plain"); cur = "" }
' "$BUILD/build.ninja")
targets=() modules=() skipped=()
for row in "${rows[@]}"; do
  read -r name kind <<<"$row"
  if [ "$kind" = plain ] || [ "${TOI_SANITIZE_ALL:-0}" = 1 ]; then
    targets+=("$name"); modules+=("${name#test_}")
  else
    skipped+=("$name")
  fi
done
[ ${#targets[@]} -gt 0 ] || { echo "sanitize: no test binaries found in $BUILD/build.ninja" >&2; exit 1; }
echo "[sanitize] building ${targets[*]}"
[ ${#skipped[@]} -eq 0 ] || echo "[sanitize] not in the subset (link LibTorch; TOI_SANITIZE_ALL=1 adds them): ${skipped[*]}"
cmake --build "$BUILD" --target "${targets[@]}" -j "$JOBS"
built=$(date +%s)

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:abort_on_error=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/tests/reliability/lsan.supp:print_suppressions=0}"
regex="^($(IFS='|'; echo "${modules[*]}"))_(unit|realdata)\$"
rc=0
(cd "$BUILD" && ctest --output-on-failure -j "$JOBS" -R "$regex" "$@") || rc=$?
end=$(date +%s)
echo "[sanitize] build $((built - start)) s, tests $((end - built)) s, total $((end - start)) s; ${#targets[@]} binaries; exit $rc"
exit $rc
