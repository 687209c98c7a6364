#!/usr/bin/env bash
# How reproducible the demo's held-out AP is (README "Status", docs/training.md): runs the main
# job (scripts/demo.sh) several times on this machine, as is and with what differs between
# machines forced (oneDNN's ISA, ATen's vector kernels, OpenCV's dispatch, the thread count), and
# prints, per run, the test AP and whether the prepared inputs (flow, semantic maps) and the
# test scores are byte-identical to the first run's. Resumable: a variant whose folder has its eval is not rerun.
#   scripts/demo_spread.sh [OUT_DIR]      (default ./demo_spread; about 3.5 minutes a run)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${1:-$ROOT/demo_spread}"
mkdir -p "$OUT"
# name | environment | TOI_DEMO_SET
VARIANTS=(
  "same1||"
  "same2||"
  "onednn_avx2|ONEDNN_MAX_CPU_ISA=AVX2|"
  "threads1||train.threads=1"
  "all_avx2|ONEDNN_MAX_CPU_ISA=AVX2 ATEN_CPU_CAPABILITY=avx2 OPENCV_CPU_DISABLE=AVX512_SKX,AVX512_COMMON,AVX512_KNL,AVX512_KNM,AVX512_CNL,AVX512_CLX,AVX512_ICL|"
  "same3||"
)
ap_of() {  # the pooled test AP of a demo folder, in %
  /usr/bin/python3 -c 'import json,sys; print("%.2f" % (100 * json.load(open(sys.argv[1]))["ap"]))' \
    "$1/run/eval/metrics.json"
}
hash_of() { md5sum "$1" | cut -c1-12; }
inputs_of() {  # the content hashes of the prepared flow and semantic maps the manifest records
  /usr/bin/python3 - "$1" <<'PY' | md5sum | cut -c1-12
import json, sys
def walk(x, path):  # lanes.json records its source folder's path, which differs between runs
    if isinstance(x, dict):
        if isinstance(x.get("hash"), str) and not path.endswith("lanes.json"):
            print(path, x["hash"])
        for k, v in sorted(x.items()):
            walk(v, path + "/" + k)
walk(json.load(open(sys.argv[1]))["files"], "")
PY
}
printf '%-12s %-8s %-14s %-14s %s\n' run "test AP" "inputs" "test scores" environment
first=""
for v in "${VARIANTS[@]}"; do
  IFS='|' read -r name env set <<< "$v"
  dir="$OUT/$name"
  if [ ! -s "$dir/run/eval/metrics.json" ]; then
    # shellcheck disable=SC2086
    env $env TOI_DEMO_DIR="$dir" TOI_DEMO_SET="$set" bash "$ROOT/scripts/demo.sh" > "$OUT/$name.log" 2>&1
  fi
  inputs=$(inputs_of "$dir/cache/manifest.json")
  weights=$(hash_of "$dir/run/eval/scores.csv")  # every test object's score (the checkpoint holds wall times)
  if [ -z "$first" ]; then first="$inputs $weights"; fi
  read -r fi fw <<< "$first"
  [ "$inputs" = "$fi" ] && inputs="$inputs ="
  [ "$weights" = "$fw" ] && weights="$weights ="
  printf '%-12s %-8s %-14s %-14s %s\n' "$name" "$(ap_of "$dir")" "$inputs" "$weights" "${env:-}${set:+ $set}"
done
echo "('=': byte-identical to the first run's)"
