#!/usr/bin/env bash
# ASan + UBSan build of the test suite (-DTOI_SANITIZE=ON, -O1 -g1) in its own folder, then the
# sanitizer subset; part of scripts/test.sh (and so of CI) unless TOI_TEST_SANITIZERS=0.
#   scripts/sanitize.sh [CTEST ARGS ...]
# The subset:
#   - every test binary that does not link LibTorch (core, data, eval, baselines, synth, prep
#     readers, the config, reliability's fuzz regressions ...: found from the build files, so new
#     binaries join by themselves), through ctest;
#   - of the LibTorch ones (LibTorch itself is not instrumented): test_reliability_torch whole
#     (the checkpoint container, corrupt weights, kills and full disks mid-train/predict), the
#     streaming estimator's tests of test_infer, and the trainer's fault paths of test_train
#     (NaN loss, divergence, a resume of another config), each with its --gtest_filter below.
# TOI_SANITIZE_ALL=1 builds and runs every test binary whole. A sanitizer report fails the test
# (halt_on_error), so a passing run means no report. Build folder: $TOI_SANITIZE_BUILD_DIR
# (default build-asan).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${TOI_SANITIZE_BUILD_DIR:-$ROOT/build-asan}"
JOBS="${TOI_JOBS:-$(nproc)}"
# LibTorch binaries in the subset, and the tests of each (gtest filters).
declare -A TORCH_FILTER=(
  [test_reliability_torch]='*'
  [test_infer]='StreamingEstimator.*:*StreamingEqualsClip*'
  [test_train]='Trainer.NanLoss*:Trainer.Diverging*:Trainer.ResumeRefuses*:Schedule.*'
)
export CCACHE_BASEDIR="$ROOT" CCACHE_NOHASHDIR=1
export CCACHE_SLOPPINESS="${CCACHE_SLOPPINESS:-pch_defines,time_macros}"
LAUNCHER=()
if command -v ccache >/dev/null 2>&1; then LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
start=$(date +%s)
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  "${LAUNCHER[@]}" -DTOI_SANITIZE=ON -DTOI_BUILD_TESTS=ON -DTOI_BUILD_BENCH=OFF -DTOI_BUILD_PYTHON=OFF >/dev/null

# Test binaries and whether each links LibTorch, from the link statements of build.ninja.
mapfile -t rows < <(awk '
  /^build tests\/[^ ]*\/test_[A-Za-z0-9_]*: CXX_EXECUTABLE_LINKER/ {
    name = $2; sub(/:$/, "", name); sub(/.*\//, "", name); cur = name; next }
  cur != "" && /^  LINK_LIBRARIES = / { print cur, ($0 ~ /libtorch/ ? "torch" : "plain"); cur = "" }
' "$BUILD/build.ninja")
plain=() modules=() torch=() skipped=()
for row in "${rows[@]}"; do
  read -r name kind <<<"$row"
  if [ "$kind" = plain ] || [ "${TOI_SANITIZE_ALL:-0}" = 1 ]; then
    plain+=("$name"); modules+=("${name#test_}")
  elif [ -n "${TORCH_FILTER[$name]:-}" ]; then
    torch+=("$name")
  else
    skipped+=("$name")
  fi
done
[ ${#plain[@]} -gt 0 ] || { echo "sanitize: no test binaries found in $BUILD/build.ninja" >&2; exit 1; }
echo "[sanitize] building ${plain[*]} ${torch[*]}"
[ ${#skipped[@]} -eq 0 ] || echo "[sanitize] not in the subset (TOI_SANITIZE_ALL=1 adds them): ${skipped[*]}"
extra=()
[ "${TOI_SANITIZE_ALL:-0}" != 1 ] || extra=(toi)  # test_train's process tests run the toi binary
cmake --build "$BUILD" --target "${plain[@]}" "${torch[@]}" "${extra[@]}" -j "$JOBS"
built=$(date +%s)

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:abort_on_error=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
# OpenCV's gPhoto2 backend autodetects cameras on every VideoCapture::open and leaks inside
# libgphoto2 / libusb doing it; toi never opens a camera, so that backend is switched off here.
export OPENCV_VIDEOIO_PRIORITY_GPHOTO2="${OPENCV_VIDEOIO_PRIORITY_GPHOTO2:-0}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/tests/reliability/lsan.supp:print_suppressions=0}"
regex="^($(IFS='|'; echo "${modules[*]}"))_(unit|realdata)\$"
rc=0
(cd "$BUILD" && ctest --output-on-failure -j "$JOBS" -R "$regex" "$@") || rc=$?
for name in "${torch[@]}"; do
  exe=$(find "$BUILD/tests" -type f -name "$name" -perm -u+x | head -1)
  echo "[sanitize] $name --gtest_filter='${TORCH_FILTER[$name]}'"
  (cd "$BUILD" && "$exe" --gtest_filter="${TORCH_FILTER[$name]}" --gtest_brief=1) || rc=1
done
end=$(date +%s)
echo "[sanitize] build $((built - start)) s, tests $((end - built)) s, total $((end - start)) s;" \
  "${#plain[@]} binaries whole, ${#torch[@]} LibTorch binaries filtered; exit $rc"
exit $rc
