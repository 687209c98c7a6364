#!/usr/bin/env bash
# Every command of the README's command table once, as a user runs it, on a small synthetic set
# (3 drives x 24 frames): each exit status, and that each writes what the README says it writes.
# The network commands train and score configs/tiny.yaml at its own defaults (fine-tuned, 2
# threads, channels-last), which is how the oneDNN fault of docs/reliability.md was met.
#   usage: commands_test.sh TOI_BINARY SOURCE_DIR
# ctest runs it twice (tests/CMakeLists.txt): as is, and under ONEDNN_MAX_CPU_ISA=AVX2, so that
# the AVX2 kernels run on an AVX-512 machine too (the reverse cannot be forced).
set -euo pipefail
TOI="$1"
SRC="$2"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/toi_smoke.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
TINY="$SRC/configs/tiny.yaml"
SYN="$WORK/synth"
RAW="$SYN/raw"
ANN="$SYN/annotations/toi"
DRIVE="$RAW/2011_09_26/2011_09_26_drive_0003_sync"
PREP=(--set "prep.semantic=png:$SYN/semantic" --set "prep.lanes=culane:$SYN/lanes")
failures=0
passed=0

# step NAME COMMAND...: runs one command, its output to WORK/NAME.log; a failure is reported with
# the log's tail and counted, and the later steps that need its output fail on their own.
step() {
  local name="$1"
  shift
  local t0=$SECONDS
  if "$@" >"$WORK/$name.log" 2>&1; then
    echo "[smoke] ok    $name ($((SECONDS - t0)) s)"
    passed=$((passed + 1))
  else
    echo "[smoke] FAIL  $name (exit $?): $*"
    tail -n 20 "$WORK/$name.log" | sed 's/^/    /'
    failures=$((failures + 1))
  fi
}
# expect NAME PATH...: each path exists and is not empty.
expect() {
  local name="$1"
  shift
  for p in "$@"; do
    if [ ! -s "$p" ]; then
      echo "[smoke] FAIL  $name: missing or empty $p"
      failures=$((failures + 1))
    fi
  done
}
# expect_in NAME FILE TEXT: FILE contains TEXT.
expect_in() {
  if ! grep -qF -- "$3" "$2" 2>/dev/null; then
    echo "[smoke] FAIL  $1: '$3' not in $2"
    failures=$((failures + 1))
  fi
}

echo "[smoke] toi: $TOI; ONEDNN_MAX_CPU_ISA=${ONEDNN_MAX_CPU_ISA:-(unset)}; work: $WORK"

step synth "$TOI" synth --out "$SYN" --drives 3 --frames 24 --seed 2 --preview --stats --quiet
expect synth "$ANN/0001.txt" "$ANN/0003.txt" "$SYN/preview.png" "$SYN/detections/0003.txt" "$DRIVE/image_02/data/0000000000.png"

step dataset_stats "$TOI" dataset stats --annotations "$ANN" --raw "$RAW" --json
expect_in dataset_stats "$WORK/dataset_stats.log" '"drives"'
step dataset_split "$TOI" dataset split --annotations "$ANN" --out "$WORK/split.txt"
expect dataset_split "$WORK/split.txt"

step config "$TOI" config --config "$TINY" --keys
expect_in config "$WORK/config.log" "train.backbone_mode"
step model_info "$TOI" model-info --config "$TINY" --json
expect_in model_info "$WORK/model_info.log" '"params_total"'

step prepare "$TOI" prepare --config "$TINY" --raw "$RAW" --annotations "$ANN" --out "$WORK/cache" \
  --semantic "png:$SYN/semantic" --lanes "culane:$SYN/lanes" --quiet
step prepare_check "$TOI" prepare --config "$TINY" --raw "$RAW" --annotations "$ANN" --check "$WORK/cache" \
  --semantic "png:$SYN/semantic" --lanes "culane:$SYN/lanes"

DATA=(--raw "$RAW" --annotations "$ANN" --cache "$WORK/cache")
# Drive 0003 held out. Fine-tuned is the config's default; frozen is the demo's mode.
SPLIT=(--set data.split=drives --set data.test_drives=0003 --set train.epochs=1)
step train_finetune "$TOI" train --config "$TINY" "${DATA[@]}" --out "$WORK/run_finetune" "${SPLIT[@]}" --quiet
expect train_finetune "$WORK/run_finetune/checkpoint.pt" "$WORK/run_finetune/config.yaml" \
  "$WORK/run_finetune/metrics.jsonl" "$WORK/run_finetune/split.txt"
expect_in train_finetune "$WORK/run_finetune/config.yaml" 'backbone_mode: "finetune"'  # the default
step train_frozen "$TOI" train --config "$TINY" "${DATA[@]}" --out "$WORK/run_frozen" "${SPLIT[@]}" \
  --set train.backbone_mode=frozen --quiet
expect train_frozen "$WORK/run_frozen/checkpoint.pt" "$WORK/run_frozen/metrics.jsonl"

step eval "$TOI" eval --run "$WORK/run_finetune" "${DATA[@]}" --quiet
expect eval "$WORK/run_finetune/eval/report.md" "$WORK/run_finetune/eval/pr_curve.png" \
  "$WORK/run_finetune/eval/scores.csv" "$WORK/run_finetune/eval/metrics.json" \
  "$WORK/run_finetune/eval/reasons.md" "$WORK/run_finetune/eval/reasons.csv"
expect_in eval "$WORK/eval.log" "reasons (guidance_ablation)"

# The image-free default (an ensemble of the box network and trees, calibrated): its reasons are
# cue groups. Without its Ohn-Bar source (real data outside the test's own).
step train_boxes "$TOI" train --config "$SRC/configs/boxes.yaml" --annotations "$ANN" --out "$WORK/run_boxes" \
  --set data.split=drives --set data.test_drives=0003 --set train.epochs=2 --set data.sources= --quiet
expect train_boxes "$WORK/run_boxes/ensemble.json" "$WORK/run_boxes/members/1/cue_reference.json" \
  "$WORK/run_boxes/score_calibration.json"
step eval_boxes "$TOI" eval --run "$WORK/run_boxes" --annotations "$ANN" --quiet
expect_in eval_boxes "$WORK/eval_boxes.log" "reasons (cue_shapley)"
expect eval_boxes "$WORK/run_boxes/eval/reliability.png"
step predict_reasons "$TOI" predict --run "$WORK/run_boxes" --raw "$DRIVE" --boxes "$ANN/0003.txt" \
  --out "$WORK/predict_reasons" --quiet
expect_in predict_reasons "$WORK/predict_reasons/predictions.csv" "contrib_distance"

step calibrate "$TOI" calibrate --run "$WORK/run_frozen" "${DATA[@]}" --frames 8 --check test
expect calibrate "$WORK/run_frozen/int8_calibration.json"

# An image-free baseline for the by-drive CV (3 folds over the 3 drives) and its nested form.
step cv "$TOI" cv --config "$SRC/configs/baselines/xgboost.yaml" --annotations "$ANN" --folds 3 \
  --out "$WORK/cv" --quiet
expect cv "$WORK/cv/cv.md" "$WORK/cv/cv.json" "$WORK/cv/folds.txt"
step cv_select "$TOI" cv --select "$SRC/configs/baselines/xgboost.yaml" "$SRC/configs/baselines/logreg.yaml" \
  --annotations "$ANN" --folds 3 --out "$WORK/cv_select" --quiet
expect cv_select "$WORK/cv_select/cv.md" "$WORK/cv_select/cv.json" "$WORK/cv_select/reliability.png"
expect_in cv_select "$WORK/cv_select/cv.md" "## Calibration (out of fold)"
# A training-only source (the same drives again, as toi-0001..): folds still over the 3 scored
# drives; a source folder that does not exist is a clear error.
step cv_sources "$TOI" cv --config "$SRC/configs/baselines/xgboost.yaml" --annotations "$ANN" --folds 3 \
  --set "data.sources[0].dir=$ANN" --set data.sources[0].weight=0.5 --out "$WORK/cv_sources" --quiet
expect_in cv_sources "$WORK/cv_sources/cv.md" "3-fold by drive over 3 drives"
if "$TOI" train --config "$SRC/configs/baselines/xgboost.yaml" --annotations "$ANN" --out "$WORK/no_source" \
  --set "data.sources[0].dir=$WORK/nowhere" --quiet > "$WORK/no_source.log" 2>&1; then
  echo "[smoke] FAIL  no_source: a missing source folder was accepted"
  failures=$((failures + 1))
fi
expect_in no_source "$WORK/no_source.log" "data.sources[0]: expected an annotation folder"

# One row of Table 3 over the tiny config.
step ablate "$TOI" ablate --table 3 --rows 1 --ablation-dir "$SRC/configs/ablation" --base-config "$TINY" "${DATA[@]}" \
  --set train.epochs=1 --set train.backbone_mode=frozen --set data.split=drives --set data.test_drives=0003 \
  --out "$WORK/ablate" --quiet
expect ablate "$WORK/ablate/table3.md"

step predict_boxes "$TOI" predict --run "$WORK/run_finetune" --raw "$DRIVE" --boxes "$ANN/0003.txt" \
  --out "$WORK/predict_boxes" --video-out "$WORK/predict_boxes/drive.mp4" "${PREP[@]}" --quiet
expect predict_boxes "$WORK/predict_boxes/predictions.jsonl" "$WORK/predict_boxes/predictions.csv" \
  "$WORK/predict_boxes/drive.mp4"
expect_in predict_boxes "$WORK/predict_boxes/predictions.csv" "contrib_traffic_rule"
step predict_detections "$TOI" predict --run "$WORK/run_finetune" --raw "$DRIVE" \
  --detections "$SYN/detections/0003.txt" --truth "$ANN/0003.txt" --out "$WORK/predict_detections" "${PREP[@]}" --quiet
expect predict_detections "$WORK/predict_detections/predictions.jsonl" "$WORK/predict_detections/tracks.txt"
step predict_detector "$TOI" predict --run "$WORK/run_finetune" --raw "$DRIVE" \
  --detector "$SRC/tests/detect/fixtures/yolov5_tiny.onnx" --set detect.layout=yolov5 \
  --out "$WORK/predict_detector" "${PREP[@]}" --quiet
expect predict_detector "$WORK/predict_detector/predictions.jsonl"

# The test fixtures' 10 candidates fit no real export's count, so their layout is named.
step detect "$TOI" detect --detector "$SRC/tests/detect/fixtures/yolov8_tiny.onnx" --set detect.layout=yolov8 \
  --raw "$DRIVE" --out "$WORK/det.txt" --quiet
expect detect "$WORK/det.txt"
# A run that finds nothing says so, with the likely causes.
step detect_nothing "$TOI" detect --detector "$SRC/tests/detect/fixtures/yolov8_tiny.onnx" --set detect.layout=yolov8 \
  --set detect.score_threshold=1 --raw "$DRIVE" --out "$WORK/det_none.txt" --quiet
expect_in detect_nothing "$WORK/detect_nothing.log" "found no road user in any of the 24 frames"
step track "$TOI" track --detections "$SYN/detections/0003.txt" --out "$WORK/tracks.txt"
expect track "$WORK/tracks.txt"
for motion in frames yaw; do  # camera-motion compensation from the drive's frames / its OXTS yaw rate
  step "track_$motion" "$TOI" track --detections "$SYN/detections/0003.txt" --raw "$DRIVE" \
    --set "track.camera_motion=$motion" --out "$WORK/tracks_$motion.txt"
  expect "track_$motion" "$WORK/tracks_$motion.txt"
  expect_in "track_$motion" "$WORK/track_$motion.log" "frame rate 10 (the frames of $DRIVE)"  # the frames' own rate
done
step track_eval "$TOI" track-eval --gt "$ANN/0003.txt" --gt-format toi --tracks "$WORK/tracks.txt" --json
expect_in track_eval "$WORK/track_eval.log" '"MOTA"'

step bench "$TOI" bench --config "$TINY" --objects 3 --frames 3 --warmup 1 --repetitions 1 \
  --out "$WORK/bench.json" --quiet
expect bench "$WORK/bench.json"

echo "$passed passed, $failures failed"
[ "$failures" -eq 0 ]
