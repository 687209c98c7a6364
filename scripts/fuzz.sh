#!/usr/bin/env bash
# Runs every libFuzzer target (fuzz/) for a given time, one after the other, at low priority.
# Builds them first with clang in $TOI_FUZZ_BUILD_DIR (default build-fuzz) and seeds each corpus
# from ../shared/data (fuzz/build_corpus.sh). Prints, per target: executions, libFuzzer coverage
# (edges, features), the edges covered in the project's own functions, and the findings.
# Crash inputs are kept in BUILD/fuzz/crashes/<target>/ (add each as a test in tests/reliability).
#   scripts/fuzz.sh [-t SECONDS_PER_TARGET] [TARGET ...]     (default 300 s, every target)
# Exit status 1 when any target found something.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${TOI_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
SECONDS_PER_TARGET=300
if [ "${1:-}" = "-t" ]; then SECONDS_PER_TARGET="$2"; shift 2; fi
# Every target in fuzz/ (fuzz/fuzz_NAME.cpp), so that a new one is never left out.
ALL_TARGETS=()
for f in "$ROOT"/fuzz/fuzz_*.cpp; do n="$(basename "$f" .cpp)"; ALL_TARGETS+=("${n#fuzz_}"); done
# Entry function of each target (its own coverage is reported separately; none: not reported).
declare -A ENTRY=([toi]=parse_toi [ohnbar]=parse_ohnbar [oxts]=parse_oxts
  [timestamps]=parse_timestamps [kitti_tracking]=parse_kitti_tracking
  [culane]=parse_culane_lines [mot]=parse_mot [calibration]=parse_kitti_calibration
  [yaw_csv]=parse_yaw_csv [rule_labels]=parse_rule_labels [detections]=parse_detections
  [config]=apply_yaml [manifest]=PreparedCache::open [checkpoint]=read_checkpoint_header)
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=("${ALL_TARGETS[@]}")
for t in "${TARGETS[@]}"; do
  [ -f "$ROOT/fuzz/fuzz_$t.cpp" ] || { echo "fuzz.sh: no target '$t' (fuzz/fuzz_$t.cpp); targets: ${ALL_TARGETS[*]}" >&2; exit 2; }
done

CXX="${TOI_FUZZ_CXX:-$(command -v clang++ || command -v clang++-14)}"
export CCACHE_BASEDIR="$ROOT" CCACHE_NOHASHDIR=1
export CCACHE_SLOPPINESS="${CCACHE_SLOPPINESS:-pch_defines,time_macros}"
LAUNCHER=()
if command -v ccache >/dev/null 2>&1; then LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
# The compiler is chosen once: changing it later makes CMake drop the whole cache.
COMPILER=()
[ -f "$BUILD/CMakeCache.txt" ] || COMPILER=(-DCMAKE_CXX_COMPILER="$CXX")
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release "${LAUNCHER[@]}" "${COMPILER[@]}" \
  -DTOI_FUZZ=ON -DTOI_BUILD_TESTS=OFF -DTOI_BUILD_BENCH=OFF >/dev/null
cmake --build "$BUILD" --target fuzz -j "${TOI_JOBS:-2}"

SEEDS="$BUILD/fuzz/seeds"
bash "$ROOT/fuzz/build_corpus.sh" "$SEEDS"
# Symbolized reports; leaks are findings too; a finding aborts (libFuzzer stores the input).
export PATH="/usr/lib/llvm-14/bin:$PATH"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

SUMMARY="$BUILD/fuzz/summary.txt"
printf '%-15s %8s %12s %9s %7s %7s %9s %-22s %s\n' target seconds executions exec/s cov ft corpus \
  "entry edges" "edges in reached src/ functions; findings" >"$SUMMARY"
status=0
for t in "${TARGETS[@]}"; do
  exe="$BUILD/fuzz/fuzz_$t"
  work="$BUILD/fuzz/work/$t"
  crashes="$BUILD/fuzz/crashes/$t"
  mkdir -p "$work/corpus" "$crashes"
  log="$work/run.log"
  echo "[fuzz] $t: ${SECONDS_PER_TARGET}s (log $log)"
  rc=0
  (cd "$work" && nice -n 10 "$exe" -max_total_time="$SECONDS_PER_TARGET" -max_len=4096 -timeout=10 \
      -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$crashes/" \
      "$work/corpus" "$SEEDS/$t") >"$log" 2>&1 || rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | awk '{print $2}' | tail -1 || true)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | awk '{print $2}' | tail -1 || true)
  last=$(grep -E '^#[0-9]+[[:space:]].*cov: ' "$log" | tail -1 || true)
  cov=$(echo "$last" | grep -o 'cov: [0-9]*' | awk '{print $2}')
  ft=$(echo "$last" | grep -o 'ft: [0-9]*' | awk '{print $2}')
  corpus=$(ls "$work/corpus" | wc -l)
  # Per-function coverage of the final corpus (a replay, no mutation).
  covlog="$work/coverage.log"
  (cd "$work" && "$exe" -runs=0 -print_coverage=1 "$work/corpus" "$SEEDS/$t") >"$covlog" 2>&1 || true
  entry=$({ grep -E '^(UN)?COVERED_FUNC: ' "$covlog" || true; } | { grep " toi::[A-Za-z_:]*${ENTRY[$t]:-no_entry}(" || true; } |
    awk '{split($5, e, "/"); a += e[1]; b += e[2]} END {printf "%s %d/%d", "'"${ENTRY[$t]:-?}"'", a, b}')
  reached=$({ grep -E '^COVERED_FUNC: ' "$covlog" || true; } | { grep ' /[^ ]*/src/[^ ]*$' || true; } |
    awk '{split($5, e, "/"); a += e[1]; b += e[2]; n++} END {printf "%d/%d (%.0f%%) in %d functions", a, b, b ? 100 * a / b : 0, n}')
  found=$(ls "$crashes" | wc -l)
  if [ "$rc" -ne 0 ] || [ "$found" -gt 0 ]; then
    status=1
    grep -E '==toi-fuzz==|ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error' "$log" | head -5 || true
  fi
  printf '%-15s %8s %12s %9s %7s %7s %9s %-22s %s; %s findings\n' "$t" "$SECONDS_PER_TARGET" \
    "${execs:-?}" "${rate:-?}" "${cov:-?}" "${ft:-?}" "$corpus" "$entry" "$reached" "$found" | tee -a "$SUMMARY"
done
echo "[fuzz] summary in $SUMMARY; crash inputs in $BUILD/fuzz/crashes/"
cat "$SUMMARY"
exit $status
