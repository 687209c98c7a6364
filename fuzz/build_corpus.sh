#!/usr/bin/env bash
# Builds the seed corpora of the fuzz targets in OUT_DIR/<target>/ from the real samples in
# ../shared/data (copied at run time, never committed) and the hand-written seeds in fuzz/seeds.
# Large files are also cut into 40-line pieces: small seeds keep executions fast.
#   fuzz/build_corpus.sh OUT_DIR [SHARED_DATA_DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${1:?usage: build_corpus.sh OUT_DIR [SHARED_DATA_DIR]}"
DATA="${2:-${TOI_SHARED_DATA:-$ROOT/../shared/data}}"
[ -d "$DATA" ] || { echo "build_corpus: no data folder $DATA" >&2; exit 1; }
DRIVE="$DATA/kitti/raw/2011_09_26/2011_09_26_drive_0001_sync"

# add TARGET FILE...: copies each file whole, plus its first 200 lines in 40-line pieces.
add() {
  local target="$1"; shift
  mkdir -p "$OUT/$target"
  local f base
  for f in "$@"; do
    [ -f "$f" ] || continue
    base="$(echo "${f#"$DATA"/}" | tr '/' '_')"
    cp "$f" "$OUT/$target/$base"
    if [ "$(wc -l <"$f")" -gt 40 ]; then
      head -n 200 "$f" | split -l 40 - "$OUT/$target/$base.part"
    fi
  done
}

rm -rf "$OUT"
add toi "$DATA"/toi/annotation/*.txt
add ohnbar "$DATA"/ohnbar/annontations/S1/*.txt "$DATA"/ohnbar/annontations/S2/*.txt
add oxts $(ls "$DRIVE"/oxts/data/*.txt | head -n 20)
add timestamps "$DRIVE"/oxts/timestamps.txt "$DRIVE"/image_02/timestamps.txt
add kitti_tracking "$DATA"/kitti/tracking/label_02/*.txt
add culane "$ROOT"/fuzz/seeds/culane/*
add mot "$ROOT"/fuzz/seeds/mot/*
add detections "$DATA"/mot15/*/det/det.txt "$ROOT"/fuzz/seeds/detections/*
add calibration "$DATA"/kitti/raw/2011_09_26/calib_cam_to_cam.txt "$ROOT"/fuzz/seeds/calibration/*
add yaw_csv "$ROOT"/fuzz/seeds/yaw_csv/*
add rule_labels "$ROOT"/fuzz/seeds/rule_labels/*
add manifest "$ROOT"/fuzz/seeds/manifest/*
add checkpoint "$ROOT"/fuzz/seeds/checkpoint/*
add config "$ROOT"/fuzz/seeds/config/* "$ROOT"/configs/*.yaml "$ROOT"/configs/*/*.yaml
for d in "$OUT"/*/; do
  echo "build_corpus: $(basename "$d"): $(ls "$d" | wc -l) seeds"
done
