"""A real detector on real frames: `toi detect` with the YOLOX-Nano COCO export of
../shared/data/models (416 x 416, output [1, 3549, 85]) on the six real KITTI frames of drive 0001
(497 x 150), against

  1. an independent reference decode of the same network in Python with Debian's OpenCV (cv2.dnn)
     and numpy: YOLOX's own preprocessing (top-left letterbox, pad 114, BGR, no scaling), the grid
     decode (centre = (cell + d) x stride, size = exp(log size) x stride), objectness x class >=
     0.25, NMS 0.45 within each class, the road-user classes; every box and score equal;
  2. the drive's TOI boxes (annotated at 1242 x 375, scaled to the frames' size): how many of the
     30 annotated objects of frames 0-5 a detection finds at IoU >= 0.5. The count is printed and
     held at the reference decode's own count: 14 of 30, with NMS within each class (toi's
     default) as with NMS across classes (the data folder's README states 14 for the latter).

Run by ctest (label realdata) with Debian's /usr/bin/python3:
    TOI_BIN=build/apps/toi/toi /usr/bin/python3 tests/detect/yolox_realdata_test.py
"""
import os
import subprocess
import sys
import tempfile
import unittest

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.environ.get("TOI_SHARED_DATA", os.path.join(HERE, "..", "..", "..", "shared", "data"))
TOI_BIN = os.environ.get("TOI_BIN", "build/apps/toi/toi")
MODEL = os.path.join(SHARED, "models", "yolox_nano.onnx")
DRIVE = os.path.join(SHARED, "kitti", "raw", "2011_09_26", "2011_09_26_drive_0001_sync")
TOI_FILE = os.path.join(SHARED, "toi", "annotation", "0001.txt")
SIZE = 416
ROAD = {0: "person", 1: "bicycle", 2: "car", 3: "motorcycle", 5: "bus", 7: "truck"}
KITTI_SIZE = (1242, 375)


def grid(size):
    cells = []
    for stride in (8, 16, 32):
        n = size // stride
        ys, xs = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        cells.append(np.stack([xs.ravel(), ys.ravel(), np.full(n * n, stride)], 1))
    return np.concatenate(cells).astype(np.float64)


def reference_detections(frame_bgr, net, class_wise=True):
    """YOLOX's demo pipeline, written here from its description, not from toi's code."""
    h, w = frame_bgr.shape[:2]
    r = min(SIZE / h, SIZE / w)
    resized = cv2.resize(frame_bgr, (int(w * r), int(h * r)), interpolation=cv2.INTER_LINEAR)
    padded = np.full((SIZE, SIZE, 3), 114, np.uint8)
    padded[: resized.shape[0], : resized.shape[1]] = resized
    net.setInput(cv2.dnn.blobFromImage(padded, 1.0, (SIZE, SIZE), swapRB=False, crop=False))
    out = net.forward()[0].astype(np.float64)
    g = grid(SIZE)
    cx, cy = (out[:, 0] + g[:, 0]) * g[:, 2], (out[:, 1] + g[:, 1]) * g[:, 2]
    bw, bh = np.exp(out[:, 2]) * g[:, 2], np.exp(out[:, 3]) * g[:, 2]
    cls = out[:, 5:].argmax(1)
    score = out[:, 4] * out[np.arange(len(out)), 5 + cls]
    keep = (score >= 0.25) & np.isin(cls, list(ROAD))
    x1 = np.clip((cx - bw / 2) / r, 0, w)
    y1 = np.clip((cy - bh / 2) / r, 0, h)
    x2 = np.clip((cx + bw / 2) / r, 0, w)
    y2 = np.clip((cy + bh / 2) / r, 0, h)
    keep &= (x2 > x1) & (y2 > y1)
    idx = np.flatnonzero(keep)
    boxes = [[x1[i], y1[i], x2[i] - x1[i], y2[i] - y1[i]] for i in idx]
    groups = {}
    for k, i in enumerate(idx):
        groups.setdefault(int(cls[i]) if class_wise else 0, []).append(k)
    kept = []
    for members in groups.values():
        survivors = cv2.dnn.NMSBoxes([boxes[k] for k in members], [float(score[idx[k]]) for k in members], 0.0, 0.45)
        kept += [idx[members[int(s)]] for s in np.array(survivors).ravel()]
    kept.sort(key=lambda i: -score[i])
    return [(ROAD[int(cls[i])], float(score[i]), x1[i], y1[i], x2[i], y2[i]) for i in kept]


def iou(a, b):
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def found_toi_objects(detections_by_frame, frame_size):
    """TOI objects of frames 0-5 (scaled from 1242 x 375) with a detection at IoU >= 0.5."""
    sx, sy = frame_size[0] / KITTI_SIZE[0], frame_size[1] / KITTI_SIZE[1]
    found = total = 0
    with open(TOI_FILE) as f:
        for line in f:
            v = line.split()
            frame = int(v[0])
            if frame > 5:
                continue
            box = (float(v[2]) * sx, float(v[3]) * sy, float(v[4]) * sx, float(v[5]) * sy)
            total += 1
            found += any(iou(box, d[2:6]) >= 0.5 for d in detections_by_frame.get(frame, []))
    return found, total


@unittest.skipUnless(os.path.isdir(SHARED), f"real data folder {SHARED} does not exist: skipping")
class RealDataYolox(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.det = os.path.join(cls.tmp.name, "det.txt")
        out = subprocess.run([TOI_BIN, "detect", "--detector", MODEL, "--raw", DRIVE, "--out", cls.det,
                              "--set", f"detect.input_size={SIZE}", "--quiet"], capture_output=True, text=True)
        if out.returncode != 0:
            raise AssertionError(f"toi detect failed:\n{out.stdout}\n{out.stderr}")
        cls.stdout = out.stdout + out.stderr
        cls.toi = {}
        with open(cls.det) as f:
            for line in f:  # frame (from 1), -1, left, top, width, height, score, ...
                v = line.strip().split(",")
                left, top, width, height = map(float, v[2:6])
                cls.toi.setdefault(int(v[0]) - 1, []).append((float(v[6]), left, top, left + width, top + height))
        cls.net = cv2.dnn.readNetFromONNX(MODEL)
        cls.frames = sorted(os.listdir(os.path.join(DRIVE, "image_02", "data")))

    def frame(self, name):
        return cv2.imread(os.path.join(DRIVE, "image_02", "data", name), cv2.IMREAD_COLOR)

    def test_boxes_and_scores_equal_the_reference_decode(self):
        self.assertEqual(len(self.frames), 6)
        total = 0
        for f, name in enumerate(self.frames):
            ref = reference_detections(self.frame(name), self.net)
            got = self.toi.get(f, [])
            self.assertEqual(len(got), len(ref), f"frame {f}: toi {len(got)} detections, reference {len(ref)}")
            for g, r in zip(got, ref):
                self.assertAlmostEqual(g[0], r[1], delta=1e-5, msg=f"frame {f} score")
                for a, b in zip(g[1:], r[2:]):
                    self.assertAlmostEqual(a, b, delta=0.01, msg=f"frame {f} box {g} vs {r}")  # det.txt: 2 decimals
            total += len(ref)
        self.assertGreater(total, 0)  # 16 here: the old decoding found none
        print(f"\n[yolox] {total} detections over 6 frames, every box equal to the reference decode", file=sys.stderr)

    def test_finds_the_annotated_objects_the_reference_finds(self):
        size = self.frame(self.frames[0]).shape[1::-1]
        toi_found, total = found_toi_objects({f: [(None, None) + d[1:] for d in ds] for f, ds in self.toi.items()}, size)
        ref = {f: reference_detections(self.frame(n), self.net) for f, n in enumerate(self.frames)}
        ref_found, _ = found_toi_objects(ref, size)
        across = {f: reference_detections(self.frame(n), self.net, class_wise=False) for f, n in enumerate(self.frames)}
        across_found, _ = found_toi_objects(across, size)
        print(f"\n[yolox] TOI objects of frames 0-5 found at IoU >= 0.5: toi {toi_found} of {total}; reference "
              f"{ref_found} (NMS within each class), {across_found} (NMS across classes)", file=sys.stderr)
        self.assertEqual(total, 30)
        self.assertEqual(toi_found, ref_found)
        self.assertEqual(across_found, 14)  # the figure of ../shared/data/README.md
        self.assertGreaterEqual(toi_found, 14)


if __name__ == "__main__":
    unittest.main()
