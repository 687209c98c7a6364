#!/usr/bin/env bash
# The main job on the embedded default data, from nothing to an annotated video:
#   install packages -> build -> toi synth (small KITTI-like set) -> toi prepare (flow, semantic
#   maps, lanes) -> toi train (tiny config, by-drive split) -> toi eval (metrics table, PR curve,
#   report) -> toi predict (JSONL/CSV + annotated MP4 of a held-out drive).
# Everything is written under $TOI_DEMO_DIR (default ./demo). Re-running starts afresh.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${TOI_DEMO_DIR:-$ROOT/demo}"
DRIVES="${TOI_DEMO_DRIVES:-5}"     # synthetic drives (the last ones are the test drives)
FRAMES="${TOI_DEMO_FRAMES:-100}"   # frames per drive, 10 FPS
EPOCHS="${TOI_DEMO_EPOCHS:-10}"
# The paper trains with SGD at lr 1e-4; from random weights the tiny model barely moves at that
# rate in a few epochs (test AP stays at the base rate; SGD at 1e-2 reaches about 0.2-0.3), so
# the demo trains with AdamW at lr 1e-3, weight decay 0.05 (docs/training.md: test AP about 0.6
# on an 8-drive synthetic set).
LR="${TOI_DEMO_LR:-0.001}"

bash "$ROOT/scripts/install_deps.sh"
bash "$ROOT/scripts/build.sh"
TOI="${TOI_BUILD_DIR:-$ROOT/build}/apps/toi/toi"
CONFIG="$ROOT/configs/tiny.yaml"
rm -rf "$OUT"
mkdir -p "$OUT"
SYN="$OUT/synth"
RAW="$SYN/raw"
ANN="$SYN/annotations/toi"
last=$(printf '%04d' "$DRIVES")
prev=$(printf '%04d' $((DRIVES - 1)))
start=$(date +%s)

echo "== 1/5 toi synth: $DRIVES drives x $FRAMES frames =="
"$TOI" synth --out "$SYN" --drives "$DRIVES" --frames "$FRAMES" --seed 1 --preview --stats
"$TOI" dataset stats --annotations "$ANN" --raw "$RAW"

echo "== 2/5 toi prepare: optical flow (DIS), semantic maps and lanes from the synthetic ground truth =="
"$TOI" prepare --config "$CONFIG" --raw "$RAW" --annotations "$ANN" --out "$OUT/cache" \
  --semantic "png:$SYN/semantic" --lanes "culane:$SYN/lanes"

echo "== 3/5 toi train: tiny config, drives $prev and $last held out =="
"$TOI" train --config "$CONFIG" --raw "$RAW" --annotations "$ANN" --cache "$OUT/cache" \
  --out "$OUT/run" --set data.split=drives --set "data.test_drives=$prev,$last" \
  --set "train.epochs=$EPOCHS" --set train.optimizer=adamw --set "train.lr=$LR" --set train.weight_decay=0.05

echo "== 4/5 toi eval: held-out drives =="
"$TOI" eval --run "$OUT/run" --raw "$RAW" --annotations "$ANN" --cache "$OUT/cache"

echo "== 5/5 toi predict: annotated video of drive $last =="
"$TOI" predict --run "$OUT/run" --raw "$RAW/2011_09_26/2011_09_26_drive_${last}_sync" \
  --boxes "$ANN/$last.txt" --out "$OUT/predict" --video-out "$OUT/predict/drive_$last.mp4" \
  --set "prep.semantic=png:$SYN/semantic" --set "prep.lanes=culane:$SYN/lanes"

echo
echo "done in $(( $(date +%s) - start )) s. Look at:"
echo "  $SYN/preview.png            contact sheet of the synthetic world"
echo "  $OUT/run/eval/report.md      metrics beside the paper's Table 2"
echo "  $OUT/run/eval/pr_curve.png   precision-recall curve"
echo "  $OUT/predict/drive_$last.mp4 annotated video (red important, green not)"
