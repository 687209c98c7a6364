#!/usr/bin/env python3
"""Cost of the Python binding: `import toi` time, and the per-frame overhead of
StreamingEstimator.push over the C++ call it wraps (wall time of the Python call minus the
estimator's own total_ms, measured in the same call). Writes JSON with the commit and CPU.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_bench.py [--config configs/tiny.yaml]
        [--frames 60] [--repetitions 9] [--out python_bench.json] [--set model.use_semantics=false]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def summary(values):
    values = sorted(values)
    q = lambda p: values[min(len(values) - 1, int(p * (len(values) - 1) + 0.5))]
    return {"median": statistics.median(values), "q25": q(0.25), "q75": q(0.75), "min": values[0],
            "max": values[-1], "n": len(values)}


def command(cmd):
    return subprocess.run(cmd, shell=True, capture_output=True, text=True).stdout.strip()


def import_times(repetitions):
    code = "import time; t = time.perf_counter(); import {}; print(time.perf_counter() - t)"
    out = {}
    for module in ("numpy", "toi"):
        runs = [float(command(f"{sys.executable} -c '{code.format(module)}'")) for _ in range(repetitions + 1)]
        out[module] = summary(runs[1:])  # the first run warms the page cache
    return out


def push_overhead(config, frames, toi_bin, overrides):
    import numpy as np
    import toi

    with tempfile.TemporaryDirectory() as d:
        subprocess.run([toi_bin, "synth", "--out", d, "--drives", "1", "--frames", str(frames)], check=True,
                       capture_output=True)
        drive = os.path.join(d, "raw", "2011_09_26", "2011_09_26_drive_0001_sync")
        model = toi.init_model(config, [f"prep.semantic=png:{d}/semantic", "train.threads=2", *overrides])
        boxes = toi.read_toi(os.path.join(d, "annotations", "toi", "0001.txt"))
        est = toi.StreamingEstimator(model)
        wall, inner, objects = [], [], []
        for f in range(frames):
            rgb = toi.read_png(os.path.join(drive, "image_02", "data", f"{f:010d}.png"))
            rows = boxes["frame"] == f
            xyxy = np.stack([boxes[k][rows] for k in ("x1", "y1", "x2", "y2")], axis=1)
            sem = None  # label PNG -> palette image at input size happens inside push (counted as overhead)
            if rows.any() and est.needs_semantic:
                sem = toi.read_png(os.path.join(d, "semantic", "0001", f"{f:010d}.png"))
            t = time.perf_counter()
            est.push(rgb, xyxy, boxes["obj_id"][rows], 0.0, semantic=sem)
            wall.append(1000 * (time.perf_counter() - t))
            inner.append(est.last_times["total_ms"])
            objects.append(int(rows.sum()))
        warm = 5
        overhead = [w - i for w, i in zip(wall[warm:], inner[warm:])]
        return {"frames": frames - warm, "objects_median": statistics.median(objects[warm:]),
                "python_push_ms": summary(wall[warm:]), "cpp_push_ms": summary(inner[warm:]),
                "overhead_ms": summary(overhead)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=os.path.join(ROOT, "configs", "tiny.yaml"))
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--repetitions", type=int, default=9)
    ap.add_argument("--toi", default=os.path.join(ROOT, "build", "apps", "toi", "toi"))
    ap.add_argument("--out", default="python_bench.json")
    ap.add_argument("--set", action="append", default=[], help="config override section.key=value")
    args = ap.parse_args()
    result = {
        "context": {"commit": command(f"git -C {ROOT} rev-parse --short HEAD"),
                    "cpu": command("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2").strip(),
                    "python": sys.version.split()[0], "config": os.path.relpath(args.config, ROOT),
                    "overrides": args.set,
                    "date": time.strftime("%Y-%m-%dT%H:%M:%S")},
        "import_s": import_times(args.repetitions),
        "push": push_overhead(args.config, args.frames, args.toi, args.set),
    }
    with open(args.out + ".tmp", "w") as f:
        json.dump(result, f, indent=2)
    os.replace(args.out + ".tmp", args.out)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
