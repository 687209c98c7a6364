#!/usr/bin/env bash
# Camera-motion compensation of the tracker (track.camera_motion: none | frames | yaw) measured on
# synthetic drives, whose camera drives forward and turns: `toi synth` (simulated detections:
# missed boxes, false positives, jitter), `toi track` of every drive in each mode, `toi track-eval`
# against the drives' annotated boxes; prints the overall MOTA / IDF1 / IDs / FP / FN per mode.
#   scripts/track_camera_motion.sh [OUT_DIR] [DRIVES] [FRAMES] [SEED] [EXTRA --set ARGS...]
# Defaults: ./track_camera_motion, 8 drives x 150 frames, seed 7 (not the demo's seed 1).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TOI="${TOI_BIN:-$ROOT/build/apps/toi/toi}"
OUT="${1:-$ROOT/track_camera_motion}"
DRIVES="${2:-8}"
FRAMES="${3:-150}"
SEED="${4:-7}"
shift $(( $# > 4 ? 4 : $# ))
SYN="$OUT/synth"
if [ ! -f "$SYN/.done" ]; then
  "$TOI" synth --out "$SYN" --drives "$DRIVES" --frames "$FRAMES" --seed "$SEED" --quiet
  touch "$SYN/.done"
fi
printf '%-8s %7s %7s %6s %6s %6s\n' mode MOTA IDF1 IDs FP FN
for mode in none frames yaw; do
  gts=() tracks=()
  for ann in "$SYN"/annotations/toi/*.txt; do
    d=$(basename "$ann" .txt)
    t="$OUT/$mode/$d.txt"
    mkdir -p "$OUT/$mode"
    if [ ! -s "$t" ]; then
      "$TOI" track --detections "$SYN/detections/$d.txt" --raw "$SYN/raw/2011_09_26/2011_09_26_drive_${d}_sync" \
        --out "$t" --set "track.camera_motion=$mode" "$@" --quiet > /dev/null
    fi
    gts+=("$ann") tracks+=("$t")
  done
  "$TOI" track-eval --gt "${gts[@]}" --gt-format toi --tracks "${tracks[@]}" --json > "$OUT/$mode.json"
  /usr/bin/python3 - "$OUT/$mode.json" "$mode" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
o = d["overall"]
print("%-8s %7.1f %7.1f %6d %6d %6d" % (sys.argv[2], o["MOTA"], o["IDF1"], o["IDs"], o["FP"], o["FN"]))
EOF
done
