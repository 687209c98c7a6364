#!/usr/bin/env python3
"""Streams one synthetic drive through toi.StreamingEstimator and prints the important objects
of every frame, as a driver-assistance loop would see them.

    PYTHONPATH=build/python /usr/bin/python3 examples/stream.py                 # makes a drive
    PYTHONPATH=build/python /usr/bin/python3 examples/stream.py --run RUN --synth DIR

Without --synth it runs `toi synth` (1 drive, 40 frames) into a temporary folder; without --run
the model is configs/tiny.yaml with random weights (scores are then meaningless, the plumbing
is the point); with --run a `toi train` folder of the same kind of data.
"""
import argparse
import os
import subprocess
import tempfile
import time

import numpy as np

import toi

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", help="a `toi train` run folder (default: random weights of --config)")
    ap.add_argument("--config", default=os.path.join(ROOT, "configs", "tiny.yaml"))
    ap.add_argument("--synth", help="a `toi synth` output folder (default: generate one)")
    ap.add_argument("--drive", default="0001")
    ap.add_argument("--frames", type=int, default=40, help="frames to generate without --synth")
    ap.add_argument("--toi", default=os.path.join(ROOT, "build", "apps", "toi", "toi"), help="toi binary")
    args = ap.parse_args()

    tmp = None
    synth = args.synth
    if synth is None:
        tmp = tempfile.TemporaryDirectory()
        synth = tmp.name
        subprocess.run([args.toi, "synth", "--out", synth, "--drives", "1", "--frames", str(args.frames)],
                       check=True, capture_output=True)
    semantic_dir = os.path.join(synth, "semantic")
    overrides = [f"prep.semantic=png:{semantic_dir}"]
    model = toi.load_run(args.run, overrides) if args.run else toi.init_model(args.config, overrides)
    print(model)

    drive = os.path.join(synth, "raw", "2011_09_26", f"2011_09_26_drive_{args.drive}_sync")
    boxes = toi.read_toi(os.path.join(synth, "annotations", "toi", f"{args.drive}.txt"))
    yaw = toi.read_oxts(drive)["yaw_rate_deg_s"]
    frames = len(os.listdir(os.path.join(drive, "image_02", "data")))
    estimator = toi.StreamingEstimator(model)
    scores, labels, wall = [], [], []
    for f in range(frames):
        rgb = toi.read_png(os.path.join(drive, "image_02", "data", f"{f:010d}.png"))
        rows = boxes["frame"] == f
        xyxy = np.stack([boxes[k][rows] for k in ("x1", "y1", "x2", "y2")], axis=1)
        semantic = toi.read_png(os.path.join(semantic_dir, args.drive, f"{f:010d}.png")) if rows.any() else None
        t = time.perf_counter()
        out = estimator.push(rgb, xyxy, boxes["obj_id"][rows], float(yaw[f]), semantic=semantic)
        wall.append(1000 * (time.perf_counter() - t))
        important = [f"{tid} ({s:.2f})" for tid, s, imp in zip(out["track_id"], out["score"], out["important"]) if imp]
        print(f"frame {f:3d}  E {out['yaw_rate_deg_s']:+6.2f} deg/s {out['intention']:>8}  "
              f"{len(out['track_id'])} objects, important: {', '.join(important) or '-'}")
        label_of = dict(zip(boxes["obj_id"][rows].tolist(), boxes["label"][rows].tolist()))
        scores += out["score"].tolist()
        labels += [label_of[int(t)] for t in out["track_id"]]
    print(f"{frames} frames, {np.median(wall):.1f} ms per frame (median); "
          f"AP against the drive's labels {toi.average_precision(np.array(scores), np.array(labels)):.3f}")


if __name__ == "__main__":
    main()
