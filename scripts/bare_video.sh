#!/usr/bin/env bash
# Importance from a detector's boxes instead of ground-truth tracks, on the demo's held-out
# synthetic drives: the run of `bash scripts/demo.sh` (demo/run) scores
#   a. the ground-truth boxes (the TOI annotation, as the demo does), and
#   b. the tracks `toi predict --detections` makes of simulated detections (`toi synth`'s
#      detector: the demo's own with the defaults, then the same world re-rendered with another
#      miss rate: 0 / 10 / 20 / 30 %),
# each matched to the ground truth by box (IoU >= 0.5, one to one; a missed object scores 0, an
# unmatched box is a negative: `toi predict --truth`). Prints the pooled AP of each and its
# ratio to (a), and writes demo/bare_video/table.md. Resumable: finished rows are kept.
#   bash scripts/bare_video.sh            (after bash scripts/demo.sh)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DEMO="${TOI_DEMO_DIR:-$ROOT/demo}"
TOI="${TOI_BUILD_DIR:-$ROOT/build}/apps/toi/toi"
PY=/usr/bin/python3
OUT="$DEMO/bare_video"
DRIVES="${TOI_DEMO_DRIVES:-12}"
FRAMES="${TOI_DEMO_FRAMES:-150}"
TEST_DRIVES=("$(printf '%04d' $((DRIVES - 1)))" "$(printf '%04d' "$DRIVES")")
RUN="$DEMO/run"
SYN="$DEMO/synth"
[ -f "$RUN/checkpoint.pt" ] || { echo "bare_video: no $RUN/checkpoint.pt (run bash scripts/demo.sh first)" >&2; exit 1; }
mkdir -p "$OUT"

# predict ROW DRIVE BOX_ARGS...: scores one drive into OUT/ROW/DRIVE (skipped when done).
predict() {
  local row="$1" drive="$2"; shift 2
  local dir="$OUT/$row/$drive"
  [ -f "$dir/truth_scores.csv" ] && return 0
  mkdir -p "$OUT/$row"
  "$TOI" predict --run "$RUN" --raw "$SYN/raw/2011_09_26/2011_09_26_drive_${drive}_sync" "$@" \
    --truth "$SYN/annotations/toi/$drive.txt" --out "$dir.partial" --quiet \
    --set "prep.semantic=png:$SYN/semantic" --set "prep.lanes=culane:$SYN/lanes" >"$dir.log"
  rm -rf "$dir" && mv "$dir.partial" "$dir"
}

for d in "${TEST_DRIVES[@]}"; do
  predict ground_truth "$d" --boxes "$SYN/annotations/toi/$d.txt"
  predict detections_default "$d" --detections "$SYN/detections/$d.txt"  # the demo's own (synth.detections.*)
done
for miss in 0 10 20 30; do
  world="$OUT/synth_miss$miss"
  if [ ! -f "$world/.done" ]; then  # the same world (seed 1), only the detector's miss rate differs
    "$TOI" synth --out "$world" --drives "$DRIVES" --frames "$FRAMES" --seed 1 \
      --set "synth.detections.miss_rate=0.$miss" >"$world.log"
    touch "$world/.done"
  fi
  for d in "${TEST_DRIVES[@]}"; do predict "detections_miss$miss" "$d" --detections "$world/detections/$d.txt"; done
done

"$PY" - "$OUT" <<'PYEOF'
import csv, os, sys
from sklearn.metrics import average_precision_score
out = sys.argv[1]
def pooled(row):
    s, y = [], []
    for drive in sorted(os.listdir(os.path.join(out, row))):
        if drive.endswith(".log") or drive.endswith(".partial"): continue
        for r in csv.DictReader(open(os.path.join(out, row, drive, "truth_scores.csv"))):
            s.append(float(r["score"])); y.append(int(r["label"]))
    return average_precision_score(y, s), len(y), sum(y)
rows = ["ground_truth", "detections_default"] + [f"detections_miss{m}" for m in (0, 10, 20, 30)]
base = pooled("ground_truth")[0]
lines = ["| boxes | AP | / ground-truth AP | scored objects | important |", "|---|---|---|---|---|"]
for r in rows:
    ap, n, pos = pooled(r)
    lines.append(f"| {r} | {100 * ap:.1f} | {ap / base:.3f} | {n} | {pos} |")
text = "\n".join(lines) + "\n"
open(os.path.join(out, "table.md"), "w").write(text)
print(text)
PYEOF
