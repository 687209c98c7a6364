#!/usr/bin/env bash
# The reasons of docs/reasons.md, measured:
#   1. the demo's synthetic set (toi synth --drives 12 --frames 150 --seed 1, prepared as the demo
#      prepares it), drives 0011-0012 held out: configs/boxes.yaml, its two members alone,
#      configs/demo.yaml and configs/testbed.yaml trained and evaluated (`toi eval` checks the
#      reasons against the rules), and the three box models again on the cue features
#      (baseline.cue_features); a table of the agreement per rule;
#   2. the 14 shared TOI drives (../shared/data/toi), two by-drive folds of configs/boxes.yaml: the
#      reasons of the objects scored important on the drives each fold holds out, pooled; and the
#      six real KITTI frames of drive 0001 (497 x 150, the TOI boxes scaled to them) annotated
#      with their tags by the fold that held drive 0001 out.
#   usage: scripts/reasons_demo.sh [OUT_DIR]        (default ./reasons_demo; resumable: a step
#                                                    whose output exists is skipped)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TOI="${TOI_BIN:-$ROOT/build/apps/toi/toi}"
OUT="$(mkdir -p "${1:-$ROOT/reasons_demo}" && cd "${1:-$ROOT/reasons_demo}" && pwd)"
SHARED="${TOI_SHARED_DATA:-$ROOT/../shared/data}"
SYN="$OUT/synth"
ANN="$SYN/annotations/toi"
HELD=(--set data.split=drives --set data.test_drives=0011,0012)

if [ ! -f "$SYN/.done" ]; then
  "$TOI" synth --out "$SYN" --drives 12 --frames 150 --seed 1 --quiet
  touch "$SYN/.done"
fi
if [ ! -f "$OUT/cache/.done" ]; then
  "$TOI" prepare --config "$ROOT/configs/demo.yaml" --raw "$SYN/raw" --annotations "$ANN" --out "$OUT/cache" \
    --semantic "png:$SYN/semantic" --lanes "culane:$SYN/lanes" --quiet
  touch "$OUT/cache/.done"
fi

# run NAME CONFIG [ARGS...]: trains (unless trained) and evaluates the held-out drives, on the
# synthetic drives alone (configs/boxes.yaml's Ohn-Bar source left out).
SYNTH_ONLY=(--set data.sources=)
run() {
  local name="$1" config="$2"
  shift 2
  if [ ! -f "$OUT/$name/.trained" ]; then
    rm -rf "${OUT:?}/$name"
    "$TOI" train --config "$config" --raw "$SYN/raw" --annotations "$ANN" "$@" "${SYNTH_ONLY[@]}" --out "$OUT/$name" \
      "${HELD[@]}" --quiet
    touch "$OUT/$name/.trained"
  fi
  [ -s "$OUT/$name/eval/reasons.json" ] ||
    "$TOI" eval --run "$OUT/$name" --raw "$SYN/raw" --annotations "$ANN" "$@" --quiet > "$OUT/$name.eval.txt"
}
run boxes "$ROOT/configs/boxes.yaml"
run image_free_net "$ROOT/configs/image_free/net.yaml"
run image_free_xgb "$ROOT/configs/image_free/xgb.yaml"
run demo "$ROOT/configs/demo.yaml" --cache "$OUT/cache"
run testbed "$ROOT/configs/testbed.yaml" --cache "$OUT/cache"
# The testbed with its guidance factors trained on their counterfactual worlds (docs/reasons.md,
# "Factors trained to mean what they say").
run testbed_counterfactual "$ROOT/configs/testbed.yaml" --cache "$OUT/cache" --set train.counterfactual_weight=5
# The same box models on the 31 columns of baseline.cue_features (docs/reasons.md "Cue features").
run image_free_net_xgb_cues "$ROOT/configs/image_free/net_xgb_cues.yaml"
run image_free_net_cues "$ROOT/configs/image_free/net_cues.yaml"
run image_free_xgb_cues "$ROOT/configs/image_free/xgb_cues.yaml"

# Part 2: the real drives, two by-drive folds.
TOI_ANN="$SHARED/toi/annotation"
mapfile -t DRIVES < <(ls "$TOI_ANN" | sed 's/\.txt$//' | sort)
FOLD_A=$(IFS=,; echo "${DRIVES[*]:0:7}")
FOLD_B=$(IFS=,; echo "${DRIVES[*]:7}")
for fold in a b; do
  test_drives=$([ "$fold" = a ] && echo "$FOLD_A" || echo "$FOLD_B")
  dir="$OUT/real_$fold"
  if [ ! -f "$dir/.trained" ]; then
    rm -rf "$dir"
    "$TOI" train --config "$ROOT/configs/boxes.yaml" --annotations "$TOI_ANN" --out "$dir" \
      --set data.split=drives --set "data.test_drives=$test_drives" --quiet
    touch "$dir/.trained"
  fi
  [ -s "$dir/eval/reasons.json" ] || "$TOI" eval --run "$dir" --annotations "$TOI_ANN" --quiet > "$dir.eval.txt"
done
# The six real frames of drive 0001 (fold a holds it out), boxes scaled by 497 / 1242.
REAL="$SHARED/kitti/raw/2011_09_26/2011_09_26_drive_0001_sync"
if [ ! -s "$OUT/real_frames/predictions.csv" ]; then
  mkdir -p "$OUT/real_frames"
  awk '$1 <= 5 { printf "%d %d %.1f %.1f %.1f %.1f %d\n", $1, $2, $3 / 2.5, $4 / 2.5, $5 / 2.5, $6 / 2.5, $7 }' \
    "$TOI_ANN/0001.txt" > "$OUT/real_frames/0001.txt"
  for f in 0 5; do
    "$TOI" predict --run "$OUT/real_a" --raw "$REAL" --boxes "$OUT/real_frames/0001.txt" --out "$OUT/real_frames/f$f" \
      --png-frame "$f" --quiet > /dev/null
  done
  cp "$OUT/real_frames/f0/predictions.csv" "$OUT/real_frames/predictions.csv"
fi

# The real drives' boxes with their tags: the KITTI images of the TOI drives are not in
# ../shared/data, so the held-out frame with the most objects scored important (fold a) is drawn
# on a blank 1242 x 375 frame, with the boxes and yaw rate of the real annotation.
if [ ! -s "$OUT/real_blank/.done" ]; then
  read -r BDRIVE BFRAME < <(/usr/bin/python3 - "$OUT/real_a/eval/reasons.csv" <<'EOF'
import collections, csv, sys
count = collections.Counter((r["drive"], int(r["frame"])) for r in csv.DictReader(open(sys.argv[1])) if r["reason"] and float(r["score"]) >= 0.5)
(drive, frame), _ = max(count.items(), key=lambda kv: (kv[1], kv[0]))
print(drive, frame)
EOF
  )
  BLANK="$OUT/real_blank/2011_09_26_drive_${BDRIVE}_sync"
  mkdir -p "$BLANK/image_02/data"
  /usr/bin/python3 - "$BLANK/image_02/data" "$BFRAME" <<'EOF'
import sys, cv2, numpy as np
img = np.full((375, 1242, 3), 96, np.uint8)
for f in range(int(sys.argv[2]) + 1):
    cv2.imwrite("%s/%010d.png" % (sys.argv[1], f), img)
EOF
  awk -v last="$BFRAME" '$1 <= last' "$TOI_ANN/$BDRIVE.txt" > "$OUT/real_blank/$BDRIVE.txt"
  "$TOI" predict --run "$OUT/real_a" --raw "$BLANK" --boxes "$OUT/real_blank/$BDRIVE.txt" --out "$OUT/real_blank/predict" \
    --png-frame "$BFRAME" --quiet > /dev/null
  echo "$BDRIVE $BFRAME" > "$OUT/real_blank/.done"
fi
# A held-out synthetic frame of the demo's set with the tags of configs/boxes.yaml and of the demo
# network: the frame of drive 0012 with the most objects each scores important.
for name in boxes demo; do
  [ -s "$OUT/frames_$name/.done" ] && continue
  PRED=(--raw "$SYN/raw/2011_09_26/2011_09_26_drive_0012_sync" --boxes "$ANN/0012.txt"
        --set "prep.semantic=png:$SYN/semantic" --set "prep.lanes=culane:$SYN/lanes" --quiet)
  "$TOI" predict --run "$OUT/$name" --out "$OUT/frames_$name" "${PRED[@]}" > /dev/null
  frame=$(/usr/bin/python3 - "$OUT/frames_$name/predictions.csv" <<'EOF'
import collections, csv, sys
count = collections.Counter(int(r["frame"]) for r in csv.DictReader(open(sys.argv[1])) if r["important"] == "1")
print(max(count.items(), key=lambda kv: (kv[1], -kv[0]))[0])
EOF
  )
  "$TOI" predict --run "$OUT/$name" --out "$OUT/frames_$name" --png-frame "$frame" "${PRED[@]}" > /dev/null
  echo "$frame" > "$OUT/frames_$name/.done"
done

/usr/bin/python3 - "$OUT" <<'EOF'
import json, os, sys
out = sys.argv[1]
def pct(v):
    return "n/a" if v is None else "%.1f" % (100 * v)
def ci(c):
    return "n/a" if c[0] is None else "[%.1f, %.1f]" % (100 * c[0], 100 * c[1])
rules = ["bottom_up", "semantic_context", "intention", "static_roadside", "traffic_rule"]
print("| run | method | " + " | ".join(rules) + " | overall [95 % CI] | chance |")
print("|---|---|" + "---|" * len(rules) + "---|---|")
for name in ["boxes", "image_free_net", "image_free_xgb", "demo", "testbed", "image_free_net_xgb_cues",
             "image_free_net_cues", "image_free_xgb_cues"]:
    j = json.load(open(os.path.join(out, name, "eval", "reasons.json")))
    cells = []
    for r in rules:
        row = j["per_rule"].get(r)
        cells.append("-" if row is None else "%s (%d; chance %s)" % (pct(row["agreement"]), row["objects"], pct(row["chance"])))
    o = j["overall"]
    print("| %s | %s | %s | %s %s | %s |" % (name, j["method"], " | ".join(cells), pct(o["agreement"]), ci(o["ci95"]), pct(o["chance"])))
print()
counts, total = {}, 0
for fold in "ab":
    j = json.load(open(os.path.join(out, "real_" + fold, "eval", "reasons.json")))
    for reason, n in j["scored_important"].items():
        counts[reason] = counts.get(reason, 0) + n
        total += n
print("real TOI drives, objects scored important on held-out drives: %d" % total)
print("| reason | objects | share |")
print("|---|---|---|")
for reason, n in sorted(counts.items(), key=lambda kv: -kv[1]):
    print("| %s | %d | %.1f |" % (reason, n, 100.0 * n / total))
EOF
