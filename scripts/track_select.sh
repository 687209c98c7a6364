#!/usr/bin/env bash
# Leave-one-sequence-out (LOSO) choice of the tracker's defaults on the six MOT15 sequences
# (docs/tracking.md). Runs `toi track` at every point of a grid of track.* keys on every
# sequence's public detections (the frame rate from its seqinfo.ini), scores each point with
# `toi track-eval --json`, then, for each held-out sequence, picks the point with the highest
# summed MOTA + IDF1 over the other five (--by mota: summed MOTA, tie: summed IDF1, the rule of the
# searches before the third) and scores it on the held-out one; last, the point chosen on all six
# (the defaults) and the ablation (the same LOSO with the grid restricted to each mechanism off, or
# to the coarser grid). Prints markdown tables; every score is kept in
# OUT/scores.tsv, so a rerun with the same OUT only runs the points not scored yet.
#
#   scripts/track_select.sh [--toi BUILD/apps/toi/toi] [--data ../shared/data/mot15] [--out DIR]
#                           [--jobs 2] [--quick] [--exemption] [--synth SYNTH_DIR] [--by mota+idf1|mota]
#
# --synth: the output of `toi synth --drives 12 --frames 150 --seed 1` (detections/, annotations/toi/).
# A point is then admissible only if, on the simulated detections of the training drives
# 0001-0010, it beats ByteTrack's own values (min_hits 2, high 0.6, new 0.7, match 0.2, low match
# 0.5, filtered boxes, 30 frames lost, ByteTrack's Kalman noise, every match reported) in MOTA
# and IDF1; each choice takes the best admissible point (scored lazily,
# best first). Drives 0011-0012 are never looked at here (docs/tracking.md checks them).
#
# --quick: an 8-point grid (a smoke test of the procedure, not the defaults' search).
# --exemption: the grid with track.report_keep_quantile (tried, not kept: docs/tracking.md).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TOI="$ROOT/build/apps/toi/toi"
DATA="$ROOT/../shared/data/mot15"
OUT="${TMPDIR:-/tmp}/toi_track_select"
JOBS=2
QUICK=0
EXEMPTION=0
SYNTH=""
BY="mota+idf1"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --toi) TOI="$2"; shift 2 ;;
    --data) DATA="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --jobs) JOBS="$2"; shift 2 ;;
    --quick) QUICK=1; shift ;;
    --exemption) EXEMPTION=1; shift ;;
    --synth) SYNTH="$2"; shift 2 ;;
    --by) BY="$2"; shift 2 ;;
    *) echo "track_select.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
SEQS=(KITTI-17 ETH-Sunnyday ETH-Bahnhof PETS09-S2L1 ADL-Rundle-6 Venice-2)
[[ $BY == mota+idf1 || $BY == mota ]] || { echo "track_select.sh: --by '$BY': expected mota+idf1 or mota" >&2; exit 2; }
[[ -x "$TOI" ]] || { echo "track_select.sh: no toi binary at $TOI (--toi)" >&2; exit 2; }
for s in "${SEQS[@]}"; do [[ -f "$DATA/$s/det/det.txt" ]] || { echo "track_select.sh: no $DATA/$s/det/det.txt" >&2; exit 2; }; done
mkdir -p "$OUT"

# The grid: one line per point, its track.* overrides separated by spaces (156 points; 468 with
# --exemption). The keys the first search (docs/tracking.md, "First leave-one-sequence-out
# search") settled in every fold stay at its choice: high_score 0.4, new_track_score 0.6,
# refind_hits 1, report_box filtered, OC-SORT's direction term 0.2, no re-update or recovery. The
# second search (this script at commit 1bbbce6) added the report threshold (an absolute score, or
# a quantile of the stream's scores), the aspect's process noise and the per-second process
# noise; every fold took aspect_noise 0.1, and by its ablation the per-second noise was worth
# nothing, so both stay there (0.1; noise_fps 0, per frame). This third search adds the cap of the
# quantile (report_always_score 0.9) and a finer min_hits (3, 4, 5) and max_lost_s (0.5, 0.7, 1,
# 2); --exemption adds the exemption of confident tracks from the quantile (report_keep_quantile
# 0.3, 0.4, 0.5).
grid() {
  local mh ml rp an nf q k
  local mhs=(3 4 5) mls=(0.5 0.7 1 2) ans=(0.1) nfs=(0)
  local rps=("0 0 0 0" "0.7 0 0 0" "0.8 0 0 0" "0.85 0 0 0" "0.9 0 0 0")
  local ks=(0); [[ $EXEMPTION == 1 ]] && ks=(0 0.3 0.4 0.5)
  # The cap (report_always_score 0.9) only binds on a quantile: the absolute floors are below it.
  for q in 0.1 0.15 0.2 0.25; do for k in "${ks[@]}"; do rps+=("0 $q $k 0" "0 $q $k 0.9"); done; done
  if [[ $QUICK == 1 ]]; then mhs=(3 5); mls=(0.5); rps=("0 0 0 0" "0 0.2 0 0"); ans=(0.01 0.1); nfs=(0); fi
  for mh in "${mhs[@]}"; do for ml in "${mls[@]}"; do for rp in "${rps[@]}"; do for an in "${ans[@]}"; do
    for nf in "${nfs[@]}"; do
      set -- $rp
      echo "track.min_hits=$mh track.max_lost_s=$ml track.report_score=$1 track.report_quantile=$2" \
           "track.report_keep_quantile=$3 track.aspect_noise=$an track.aspect_measurement_noise=0.1" \
           "track.noise_fps=$nf track.oc_direction_weight=0.2 track.report_always_score=$4"
    done
  done; done; done; done
}

# Scores one point on the six sequences: a line "point<TAB>sequence<TAB>MOTA<TAB>IDF1<TAB>FN<TAB>
# FP<TAB>IDs<TAB>gt_boxes<TAB>track_boxes<TAB>IDTP" per sequence.
score_point() {
  local point="$1" dir sets=() gts=() tracks=() s
  dir="$OUT/runs/$(echo "$point" | md5sum | cut -c1-12)"
  mkdir -p "$dir"
  for s in $point; do sets+=(--set "$s"); done
  for s in "${SEQS[@]}"; do
    # A report threshold warns of the boxes it hides at every such point: shown only when a run fails.
    if ! "$TOI" track --quiet --detections "$DATA/$s/det/det.txt" --out "$dir/$s.txt" "${sets[@]}" \
         >/dev/null 2>"$dir/$s.err"; then
      cat "$dir/$s.err" >&2; return 1
    fi
    gts+=(--gt "$DATA/$s/gt/gt.txt"); tracks+=(--tracks "$dir/$s.txt")
  done
  "$TOI" track-eval "${gts[@]}" "${tracks[@]}" --json >"$dir/eval.json"
  /usr/bin/python3 - "$point" "$dir/eval.json" >"$dir/rows.tsv" <<'EOF'
import json, sys
point, path = sys.argv[1], sys.argv[2]
for s in json.load(open(path))["sequences"]:
    print("\t".join([point, s["name"]] + [str(s[k]) for k in
          ("MOTA", "IDF1", "FN", "FP", "IDs", "gt_boxes", "track_boxes", "IDTP")]))
EOF
  flock "$OUT/scores.lock" cat "$dir/rows.tsv" >>"$OUT/scores.tsv"  # one point's six rows at once
  rm -rf "$dir"
}
export -f score_point
export TOI DATA OUT
export SEQS_LIST="${SEQS[*]}"

# SORT's own output (sort.txt), scored by the same `toi track-eval`.
gts=(); sorts=()
for s in "${SEQS[@]}"; do gts+=(--gt "$DATA/$s/gt/gt.txt"); sorts+=(--tracks "$DATA/$s/sort.txt"); done
"$TOI" track-eval "${gts[@]}" "${sorts[@]}" --json >"$OUT/sort.json"
/usr/bin/python3 - SORT "$OUT/sort.json" >"$OUT/sort.tsv" <<'EOF'
import json, sys
point, path = sys.argv[1], sys.argv[2]
for s in json.load(open(path))["sequences"]:
    print("\t".join([point, s["name"]] + [str(s[k]) for k in
          ("MOTA", "IDF1", "FN", "FP", "IDs", "gt_boxes", "track_boxes", "IDTP")]))
EOF

touch "$OUT/scores.tsv"
todo="$OUT/todo.txt"
# A point is scored when it has its six rows; the rows of a point cut short (a killed run) go.
/usr/bin/python3 - "$OUT/scores.tsv" <<'EOF'
import collections, os, sys
path = sys.argv[1]
lines = [l for l in open(path) if len(l.rstrip("\n").split("\t")) == 10]
count = collections.Counter(l.split("\t")[0] for l in lines)
with open(path + ".tmp", "w") as f: f.writelines(l for l in lines if count[l.split("\t")[0]] == 6)
os.replace(path + ".tmp", path)
EOF
grid | while read -r p; do grep -qF "$p	" "$OUT/scores.tsv" || echo "$p"; done >"$todo"
echo "[track_select] $(grid | wc -l) grid points, $(wc -l <"$todo") to score, $JOBS at a time -> $OUT/scores.tsv" >&2
# SEQS is an array, which export cannot carry: rebuild it in each worker.
xargs -a "$todo" -d '\n' -P "$JOBS" -I{} bash -c 'SEQS=($SEQS_LIST); score_point "$1"' _ {}

grid >"$OUT/grid.txt"
/usr/bin/python3 - "$OUT/scores.tsv" "$OUT/grid.txt" "$DATA" "$TOI" "$SYNTH" "$OUT" "$BY" <<'EOF'
import json, os, subprocess, sys
from collections import defaultdict

scores_path, grid_path, data, toi, synth, out_dir, by = sys.argv[1:8]
SYNTH_DRIVES = [f"{d:04d}" for d in range(1, 11)]  # the demo's training drives; 0011-0012 are the check
BYTETRACK = ("track.min_hits=2 track.high_score=0.6 track.new_track_score=0.7 track.match_iou=0.2 "
             "track.low_match_iou=0.5 track.report_box=filtered track.max_lost_s=0 track.max_lost=30 "
             "track.oc_direction_weight=0 track.report_score=0 track.report_quantile=0 track.report_keep_quantile=0 "
             "track.aspect_noise=0.01 "
             "track.noise_fps=0 track.report_always_score=0")  # every key pinned: the reference must not move with toi's defaults
synth_cache_path = os.path.join(out_dir, "synth.json")
synth_cache = json.load(open(synth_cache_path)) if os.path.exists(synth_cache_path) else {}

def synth_score(point):  # overall MOTA, IDF1 on the synthetic training drives
    if point not in synth_cache:
        gts, tracks = [], []
        for d in SYNTH_DRIVES:
            t = os.path.join(out_dir, f"synth_{d}.txt")
            sets = [a for kv in point.split() for a in ("--set", kv)]
            r = subprocess.run([toi, "track", "--quiet", "--detections", f"{synth}/detections/{d}.txt", "--out", t] + sets,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if r.returncode: sys.exit(f"track_select.sh: toi track failed on {synth}/detections/{d}.txt:\n{r.stderr}")
            gts += ["--gt", f"{synth}/annotations/toi/{d}.txt"]; tracks += ["--tracks", t]
        j = json.loads(subprocess.run([toi, "track-eval", "--gt-format", "toi", "--json"] + gts + tracks,
                                      check=True, capture_output=True, text=True).stdout)
        synth_cache[point] = [j["overall"]["MOTA"], j["overall"]["IDF1"]]
        with open(synth_cache_path + ".tmp", "w") as f: json.dump(synth_cache, f, indent=0)
        os.replace(synth_cache_path + ".tmp", synth_cache_path)  # a killed run keeps the cache
    return synth_cache[point]

def admissible(point):
    if not synth: return True
    m, i = synth_score(point); bm, bi = synth_score(BYTETRACK)
    return m > bm and i > bi
SEQS = ["KITTI-17", "ETH-Sunnyday", "ETH-Bahnhof", "PETS09-S2L1", "ADL-Rundle-6", "Venice-2"]
grid = [l.rstrip("\n") for l in open(grid_path) if l.strip()]
rows = defaultdict(dict)  # point -> sequence -> counts
for line in open(scores_path):
    f = line.rstrip("\n").split("\t")
    if len(f) != 10: continue
    rows[f[0]][f[1]] = {"MOTA": float(f[2]), "IDF1": float(f[3]), "FN": int(f[4]), "FP": int(f[5]),
                        "IDs": int(f[6]), "gt": int(f[7]), "trk": int(f[8]), "IDTP": int(f[9])}
points = [p for p in grid if all(s in rows[p] for s in SEQS)]

def overall(cs):  # the devkit's overall row: counts summed, ratios recomputed
    gt = sum(c["gt"] for c in cs); trk = sum(c["trk"] for c in cs)
    mota = 100 * (1 - sum(c["FN"] + c["FP"] + c["IDs"] for c in cs) / gt)
    return {"MOTA": mota, "IDF1": 100 * 2 * sum(c["IDTP"] for c in cs) / (gt + trk)}

def merit(p, on):  # --by mota+idf1: both target metrics alike; mota: MOTA first, tie: IDF1
    mota = round(sum(rows[p][s]["MOTA"] for s in on), 6); idf1 = round(sum(rows[p][s]["IDF1"] for s in on), 6)
    return (round(mota + idf1, 6),) if by == "mota+idf1" else (mota, idf1)

def best(candidates, on):  # the admissible point of highest merit over `on`
    return next(p for p in sorted(candidates, key=lambda p: merit(p, on), reverse=True) if admissible(p))

def sort_scores():  # SORT's own output, scored by `toi track-eval` earlier in this script
    out = {}
    for line in open(scores_path.replace("scores.tsv", "sort.tsv")):
        f = line.rstrip("\n").split("\t")
        out[f[1]] = {"MOTA": float(f[2]), "IDF1": float(f[3]), "FN": int(f[4]), "FP": int(f[5]),
                     "IDs": int(f[6]), "gt": int(f[7]), "trk": int(f[8]), "IDTP": int(f[9])}
    return out

def short(p):
    return " ".join(kv.replace("track.", "") for kv in p.split())

def loso(candidates):
    return {held: best(candidates, [s for s in SEQS if s != held]) for held in SEQS}

sort = sort_scores()
def table(title, chosen_of):
    print(f"\n### {title}\n")
    print("| sequence | chosen point | toi MOTA | SORT MOTA | toi IDF1 | SORT IDF1 |")
    print("|---|---|---|---|---|---|")
    for s in SEQS:
        c, o = rows[chosen_of[s]][s], sort[s]
        mark = lambda a, b: f"**{a:.1f}**" if a > b else f"{a:.1f}"
        print(f"| {s} | `{short(chosen_of[s])}` | {mark(c['MOTA'], o['MOTA'])} | {o['MOTA']:.1f} | "
              f"{mark(c['IDF1'], o['IDF1'])} | {o['IDF1']:.1f} |")
    ours = overall([rows[chosen_of[s]][s] for s in SEQS]); theirs = overall([sort[s] for s in SEQS])
    print(f"| OVERALL | | {ours['MOTA']:.1f} | {theirs['MOTA']:.1f} | {ours['IDF1']:.1f} | {theirs['IDF1']:.1f} |")

print(f"{len(points)} grid points scored on all six sequences; each choice by {'summed MOTA + IDF1' if by == 'mota+idf1' else 'summed MOTA (tie: summed IDF1)'}")
table("Leave-one-sequence-out: chosen on the other five, scored on the held-out one", loso(points))
final = best(points, SEQS)
table("Final defaults: chosen on all six", {s: final for s in SEQS})
print(f"\nfinal point: `{final}`")
if synth:
    m, i = synth_score(final); bm, bi = synth_score(BYTETRACK)
    print(f"synthetic training drives 0001-0010: final point MOTA {m:.1f} IDF1 {i:.1f}; ByteTrack's own values {bm:.1f} / {bi:.1f}")

print("\n### Ablation: LOSO with the grid restricted to each mechanism off, or to the coarser grid\n")
print("| grid | LOSO MOTA | LOSO IDF1 | folds won vs SORT (MOTA / IDF1) |")
print("|---|---|---|---|")
def has(p, kvs): return all(kv in p.split() for kv in kvs.split())
def any_of(p, *kvs): return any(has(p, kv) for kv in kvs)
variants = [
    ("no report threshold (min_hits, max_lost_s free)",
     lambda p: has(p, "track.report_score=0 track.report_quantile=0 track.report_keep_quantile=0")),
    ("the report threshold an absolute score (report_quantile 0)", lambda p: has(p, "track.report_quantile=0")),
    ("the report threshold a quantile (report_score 0)", lambda p: has(p, "track.report_score=0")),
    ("the quantile without its cap (report_always_score 0)", lambda p: has(p, "track.report_always_score=0")),
    ("the quantile without the exemption of confident tracks", lambda p: has(p, "track.report_keep_quantile=0")),
    ("the second search's min_hits (3, 5) and max_lost_s (0.5, 2) only",
     lambda p: any_of(p, "track.min_hits=3", "track.min_hits=5") and any_of(p, "track.max_lost_s=0.5", "track.max_lost_s=2")),
    ("free (the LOSO table above)", lambda p: True),
]
for name, keep in variants:
    cand = [p for p in points if keep(p)]
    if not cand: print(f"| {name} | - | - | - |"); continue
    chosen = loso(cand)
    o = overall([rows[chosen[s]][s] for s in SEQS])
    wm = sum(rows[chosen[s]][s]["MOTA"] > sort[s]["MOTA"] for s in SEQS)
    wi = sum(rows[chosen[s]][s]["IDF1"] > sort[s]["IDF1"] for s in SEQS)
    print(f"| {name} | {o['MOTA']:.1f} | {o['IDF1']:.1f} | {wm} / {wi} of 6 |")
EOF
