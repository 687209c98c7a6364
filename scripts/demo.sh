#!/usr/bin/env bash
# The main job on the embedded default data, from nothing to an annotated video:
#   install packages -> build -> toi synth (small KITTI-like set) -> toi prepare (flow, semantic
#   maps, lanes) -> toi train (configs/demo.yaml, by-drive split) -> toi eval (metrics table, PR curve,
#   report) -> toi predict (JSONL/CSV + annotated MP4 of a held-out drive) -> the same drive from a
#   detector's boxes without ids (toi synth's simulated detector): tracked, then scored, and
#   matched to the ground truth by box (toi predict --detections --truth).
# Everything is written under $TOI_DEMO_DIR (default ./demo). Re-running starts afresh.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${TOI_DEMO_DIR:-$ROOT/demo}"
DRIVES="${TOI_DEMO_DRIVES:-12}"    # synthetic drives (the last two are the test drives)
FRAMES="${TOI_DEMO_FRAMES:-150}"   # frames per drive, 10 FPS
EPOCHS="${TOI_DEMO_EPOCHS:-10}"
read -r -a EXTRA_SET <<< "${TOI_DEMO_SET:-}"  # extra KEY=VALUE overrides of the training, e.g. train.threads=1
# configs/demo.yaml: the testbed model (128 x 128 inputs, frozen 1/8-width backbones whose maps
# are computed once per frame, AdamW at 1e-3) plus the box-geometry stream (beyond the paper).

bash "$ROOT/scripts/install_deps.sh"
bash "$ROOT/scripts/build.sh"
TOI="${TOI_BUILD_DIR:-$ROOT/build}/apps/toi/toi"
CONFIG="$ROOT/configs/demo.yaml"
rm -rf "$OUT"
mkdir -p "$OUT"
SYN="$OUT/synth"
RAW="$SYN/raw"
ANN="$SYN/annotations/toi"
last=$(printf '%04d' "$DRIVES")
prev=$(printf '%04d' $((DRIVES - 1)))
start=$(date +%s)

echo "== 1/6 toi synth: $DRIVES drives x $FRAMES frames =="
"$TOI" synth --out "$SYN" --drives "$DRIVES" --frames "$FRAMES" --seed 1 --preview --stats
"$TOI" dataset stats --annotations "$ANN" --raw "$RAW"

echo "== 2/6 toi prepare: optical flow (DIS), semantic maps and lanes from the synthetic ground truth =="
"$TOI" prepare --config "$CONFIG" --raw "$RAW" --annotations "$ANN" --out "$OUT/cache" \
  --semantic "png:$SYN/semantic" --lanes "culane:$SYN/lanes"

echo "== 3/6 toi train: configs/demo.yaml, drives $prev and $last held out =="
"$TOI" train --config "$CONFIG" --raw "$RAW" --annotations "$ANN" --cache "$OUT/cache" \
  --out "$OUT/run" --set data.split=drives --set "data.test_drives=$prev,$last" --set "train.epochs=$EPOCHS" \
  "${EXTRA_SET[@]/#/--set=}"

echo "== 4/6 toi eval: held-out drives =="
"$TOI" eval --run "$OUT/run" --raw "$RAW" --annotations "$ANN" --cache "$OUT/cache"

echo "== 5/6 toi predict: annotated video of drive $last =="
"$TOI" predict --run "$OUT/run" --raw "$RAW/2011_09_26/2011_09_26_drive_${last}_sync" \
  --boxes "$ANN/$last.txt" --out "$OUT/predict" --video-out "$OUT/predict/drive_$last.mp4" \
  --set "prep.semantic=png:$SYN/semantic" --set "prep.lanes=culane:$SYN/lanes"

echo "== 6/6 toi predict --detections: drive $last from a detector's boxes (no ids): tracked, scored, matched to the truth =="
"$TOI" predict --run "$OUT/run" --raw "$RAW/2011_09_26/2011_09_26_drive_${last}_sync" \
  --detections "$SYN/detections/$last.txt" --truth "$ANN/$last.txt" --out "$OUT/predict_detections" \
  --video-out "$OUT/predict_detections/drive_$last.mp4" \
  --set "prep.semantic=png:$SYN/semantic" --set "prep.lanes=culane:$SYN/lanes"

echo
echo "done in $(( $(date +%s) - start )) s. Look at:"
echo "  $SYN/preview.png            contact sheet of the synthetic world"
echo "  $OUT/run/eval/report.md      metrics beside the paper's Table 2"
echo "  $OUT/run/eval/pr_curve.png   precision-recall curve"
echo "  $OUT/predict/drive_$last.mp4 annotated video (box colour: predicted, red important; corner tag: ground truth)"
echo "  $OUT/predict_detections/      the same drive from detections: tracks.txt, truth_scores.csv, drive_$last.mp4"
