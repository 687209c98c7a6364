#!/usr/bin/env bash
# The synthetic testbed of the ablations (docs/training.md, "The testbed"): Table 3 and the DISG
# rows of Table 4 and the TRG rows of Table 5, each with 3 training seeds, at configs/testbed.yaml
# (128 x 128, frozen 1/8-width backbones, T = 4) on 16 synthetic drives x 150 frames, test drives
# 0012-0016. Rows that train the same network (Table 4 #1 = Table 3 #2, Table 4 #4 = Table 5 #3
# = Table 3 #4) are trained once. Resumable: run it again after an
# interruption and it continues where it stopped (finished rows are only scored again).
# Everything goes under $TOI_TESTBED_DIR (default ./testbed); tables in OUT/ablate/table<N>.md.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${TOI_TESTBED_DIR:-$ROOT/testbed}"
SEEDS="${TOI_TESTBED_SEEDS:-3}"
TABLES="${TOI_TESTBED_TABLES:-3 4 5}"
TOI="${TOI_BUILD_DIR:-$ROOT/build}/apps/toi/toi"
CONFIG="$ROOT/configs/testbed.yaml"
SYN="$OUT/synth"
[[ -x "$TOI" ]] || { echo "testbed: $TOI not built (bash scripts/build.sh)" >&2; exit 2; }
mkdir -p "$OUT"
start=$(date +%s)

if [[ ! -f "$SYN/synth_labels.json" ]]; then
  echo "== toi synth: 16 drives x 150 frames =="
  rm -rf "$SYN"
  "$TOI" synth --out "$SYN" --drives 16 --frames 150 --seed 1 --stats
fi
echo "== toi prepare (files already valid are kept) =="
"$TOI" prepare --config "$CONFIG" --raw "$SYN/raw" --annotations "$SYN/annotations/toi" --out "$OUT/cache" \
  --semantic "png:$SYN/semantic" --lanes "culane:$SYN/lanes"
for table in $TABLES; do
  echo "== toi ablate --table $table --seeds $SEEDS =="
  "$TOI" ablate --table "$table" --seeds "$SEEDS" --base-config "$CONFIG" --ablation-dir "$ROOT/configs/ablation" \
    --raw "$SYN/raw" --annotations "$SYN/annotations/toi" --cache "$OUT/cache" --out "$OUT/ablate" --quiet
done
echo "testbed done in $(( $(date +%s) - start )) s: $OUT/ablate/table{${TABLES// /,}}.md"
