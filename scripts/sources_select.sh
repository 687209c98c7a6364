#!/usr/bin/env bash
# Nested by-drive cross-validation of the image-free candidates with and without Ohn-Bar's 8
# drives as a training-only source, and with and without synthetic pre-training of the network
# (docs/training.md "More sources"). Folds are drawn from the 14 shared TOI drives only; the
# Ohn-Bar drives are in every training set and never scored.
#   OUT/pretrain    with --synth: configs/image_free/net.yaml trained on a `toi synth` output's
#                   drives (held-out synthetic drives by data.split=drives); the candidates
#                   marked "+ pre-trained" start their network member from it (train.init_from)
# For each training seed S:
#   OUT/nested-sS   toi cv --select over the candidates below (7 outer folds, 4 inner)
#   OUT/xgb-sS      plain CV of XGBoost alone (configs/baselines/xgboost.yaml), TOI drives only,
#                   paired with the nested run
#   OUT/xgb-ob-sS   the same with the Ohn-Bar source, paired with the nested run
# With --final: OUT/all/c<I>, each candidate's plain 4-fold CV over all 14 drives (seed 0; as the
# inner folds), the ranking that picks the default once the nested runs measured the procedure.
# Every run is resumed by `toi cv` itself: rerunning with the same OUT trains only what is
# missing. Seeds run side by side (one thread each).
#
#   scripts/sources_select.sh [--toi BUILD/apps/toi/toi] [--data ../shared/data] [--out DIR]
#                             [--seeds "0 1"] (default 0) [--synth SYNTH_DIR] [--final]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TOI="$ROOT/build/apps/toi/toi"
DATA="$ROOT/../shared/data"
OUT="${TMPDIR:-/tmp}/toi_sources_select"
SEEDS="0"
SYNTH=""
FINAL=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --toi) TOI="$2"; shift 2 ;;
    --data) DATA="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --seeds) SEEDS="$2"; shift 2 ;;
    --synth) SYNTH="$2"; shift 2 ;;
    --final) FINAL=1; shift ;;
    *) echo "sources_select.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
DATA="$(cd "$DATA" && pwd)"
TOI_DRIVES="$DATA/toi/annotation"
OB="data.sources[0].dir=$DATA/ohnbar/annontations,data.sources[0].format=ohnbar"
# The current default (network + trees, rank mean, smoothed), depth-6 trees smoothed (the best
# single candidate of the last selection), each without and with Ohn-Bar (rank <= 2, weight 1);
# with --synth, the default without and with Ohn-Bar, its network pre-trained.
ENSEMBLE="$ROOT/configs/image_free/net_xgb.yaml:model.combine=rank_mean"
CANDIDATES=(
  "$ENSEMBLE"
  "$ENSEMBLE,$OB"
  "$ROOT/configs/image_free/xgb.yaml:model.smooth=0.8"
  "$ROOT/configs/image_free/xgb.yaml:model.smooth=0.8,$OB"
)
mkdir -p "$OUT"
if [[ -n "$SYNTH" ]]; then
  PRE="$OUT/pretrain"
  resume=(); [[ -f "$PRE/checkpoint.pt" ]] && resume=(--resume)
  "$TOI" train --config "$ROOT/configs/image_free/net.yaml" --annotations "$SYNTH/annotations/toi" \
    --raw "$SYNTH/raw" --set data.split=drives "${resume[@]}" --out "$PRE" >"$OUT/pretrain.log" 2>&1
  CANDIDATES+=("$ENSEMBLE,train.init_from=$PRE" "$ENSEMBLE,$OB,train.init_from=$PRE")
fi

one_seed() {
  local s="$1"
  "$TOI" cv --annotations "$TOI_DRIVES" --folds 7 --inner-folds 4 --set train.threads=1 \
    --set train.seed="$s" --out "$OUT/nested-s$s" --select "${CANDIDATES[@]}" >"$OUT/nested-s$s.log" 2>&1
  "$TOI" cv --config "$ROOT/configs/baselines/xgboost.yaml" --annotations "$TOI_DRIVES" --folds 7 \
    --set train.threads=1 --set train.seed="$s" --out "$OUT/xgb-s$s" \
    --paired-with "$OUT/nested-s$s" >"$OUT/xgb-s$s.log" 2>&1
  "$TOI" cv --config "$ROOT/configs/baselines/xgboost.yaml" --annotations "$TOI_DRIVES" --folds 7 \
    --set train.threads=1 --set train.seed="$s" --set "data.sources[0].dir=$DATA/ohnbar/annontations" \
    --set "data.sources[0].format=ohnbar" --out "$OUT/xgb-ob-s$s" \
    --paired-with "$OUT/nested-s$s" >"$OUT/xgb-ob-s$s.log" 2>&1
  echo "seed $s done: $OUT/nested-s$s/cv.md"
}

# Candidate I's plain CV over all the drives: "FILE:k=v,k=v" -> --config FILE --set k=v ...
final_choice() {
  for i in "${!CANDIDATES[@]}"; do
    local spec="${CANDIDATES[$i]}" sets=()
    IFS=',' read -r -a kv <<<"${spec#*:}"
    for a in "${kv[@]}"; do sets+=(--set "$a"); done
    "$TOI" cv --config "${spec%%:*}" --annotations "$TOI_DRIVES" --folds 4 --set train.threads=1 \
      --set train.seed=0 "${sets[@]}" --out "$OUT/all/c$i" >"$OUT/all-c$i.log" 2>&1
    echo "c$i $(grep -E '^- pooled' "$OUT/all/c$i/cv.md" | grep -oE 'AP [0-9.]+' | head -1): $spec"
  done
}

if [[ "$FINAL" == 1 ]]; then final_choice; exit 0; fi
for s in $SEEDS; do one_seed "$s" & done
wait
for s in $SEEDS; do
  echo "== seed $s"
  grep -E "^- (pooled|mean per-drive|fold AP)" "$OUT/nested-s$s/cv.md" || true
  for x in xgb xgb-ob; do
    echo "-- $x"
    grep -E "^- (pooled|mean per-drive|paired)" "$OUT/$x-s$s/cv.md" || true
  done
done
