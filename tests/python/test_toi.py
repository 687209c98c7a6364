"""Tests of the `toi` Python module (python/): metrics against scikit-learn, readers, streaming
against `toi predict`, and bad inputs as toi.Error. Run by ctest with Debian's /usr/bin/python3:

    PYTHONPATH=build/python TOI_BIN=build/apps/toi/toi /usr/bin/python3 tests/python/test_toi.py
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import toi

TOI_BIN = os.environ.get("TOI_BIN", "build/apps/toi/toi")
SOURCE_DIR = os.environ.get("TOI_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
TINY = os.path.join(SOURCE_DIR, "configs", "tiny.yaml")
FRAMES = 16


def run_toi(*args):
    out = subprocess.run([TOI_BIN, *args], capture_output=True, text=True)
    if out.returncode != 0:
        raise AssertionError(f"toi {' '.join(args)} failed:\n{out.stdout}\n{out.stderr}")
    return out.stdout


class Metrics(unittest.TestCase):
    def test_average_precision_equals_sklearn_with_ties(self):
        from sklearn.metrics import average_precision_score

        rng = np.random.default_rng(0)
        for trial in range(200):
            n = int(rng.integers(2, 400))
            scores = np.round(rng.random(n), int(rng.integers(1, 3)))  # 1-2 decimals: many ties
            labels = (rng.random(n) < rng.uniform(0.05, 0.6)).astype(np.int64)
            if labels.sum() == 0:
                labels[0] = 1
            ours = toi.average_precision(scores, labels)
            ref = average_precision_score(labels, scores)
            self.assertLessEqual(abs(ours - ref), 1e-12, f"trial {trial}: {ours} vs {ref}")
        # float32 scores and bool labels are accepted as they are
        self.assertAlmostEqual(
            toi.average_precision(np.array([0.9, 0.1], np.float32), np.array([True, False])), 1.0)
        self.assertTrue(np.isnan(toi.average_precision(np.array([0.5, 0.2]), np.array([0, 0]))))

    def test_f1_accuracy_equals_sklearn(self):
        from sklearn.metrics import accuracy_score, f1_score

        rng = np.random.default_rng(1)
        scores = rng.random(500)
        labels = (rng.random(500) < 0.3).astype(np.int32)
        m = toi.f1_accuracy(scores, labels, 0.5)
        predicted = (scores >= 0.5).astype(int)
        self.assertAlmostEqual(m["f1"], f1_score(labels, predicted), places=12)
        self.assertAlmostEqual(m["accuracy"], accuracy_score(labels, predicted), places=12)
        self.assertEqual(m["tp"] + m["fp"] + m["tn"] + m["fn"], 500)

    def test_bootstrap_interval_brackets_the_pooled_ap(self):
        rng = np.random.default_rng(2)
        drives = np.repeat([f"{d:04d}" for d in range(8)], 50)
        labels = (rng.random(400) < 0.3).astype(int)
        scores = np.clip(labels * 0.4 + rng.random(400) * 0.6, 0, 1)
        lo, hi = toi.bootstrap_ci(scores, labels, list(drives), resamples=300, seed=3)
        ap = toi.average_precision(scores, labels)
        self.assertLess(lo, ap)
        self.assertGreater(hi, ap)
        self.assertEqual((lo, hi), toi.bootstrap_ci(scores, labels, list(drives), resamples=300, seed=3))
        dlo, dhi = toi.bootstrap_difference_ci(scores, scores, labels, list(drives), resamples=100)
        self.assertEqual((dlo, dhi), (0.0, 0.0))


class Readers(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, name, text):
        path = os.path.join(self.tmp.name, name)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write(text)
        return path

    def test_toi_mot_tracking_columns(self):
        t = toi.read_toi(self.write("0005.txt", "0 1 10 20 30 40 1\n3 2 1.5 2 3 4 0\n"))
        self.assertEqual(list(t["frame"]), [0, 3])
        self.assertEqual(list(t["label"]), [1, 0])
        np.testing.assert_allclose(t["x2"], [30, 3])
        m = toi.read_mot(self.write("m.txt", "1,7,10,20,30,40,0.9,-1,-1,-1\n2,7,11,20,30,40,0,-1,-1,-1\n"))
        self.assertEqual(list(m["frame"]), [0])  # 1-based -> 0-based; conf 0 dropped
        np.testing.assert_allclose([m["x2"][0], m["y2"][0]], [40, 60])
        k = toi.read_kitti_tracking(self.write(
            "k.txt", "0 3 Car 0 1 -1.5 10 20 30 40 1.5 1.6 3.9 1 2 3 0.1\n"
                     "0 -1 DontCare -1 -1 -10 1 1 2 2 -1 -1 -1 -1000 -1000 -1000 -10\n"))
        self.assertEqual(list(k["type"]), ["Car"])
        self.assertEqual(list(k["track_id"]), [3])

    def test_oxts_of_a_drive_folder(self):
        values = " ".join(["0"] * 22 + ["0.1"] + ["0"] * 7)
        for f in range(3):
            self.write(f"d/oxts/data/{f:010d}.txt", values + "\n")
        o = toi.read_oxts(os.path.join(self.tmp.name, "d"))
        self.assertEqual(len(o["wu"]), 3)
        np.testing.assert_allclose(o["yaw_rate_deg_s"], np.degrees(0.1))


class Tracking(unittest.TestCase):
    def test_tracker_keeps_an_id_and_equals_toi_track(self):
        tr = toi.Tracker(overrides=["track.min_hits=2"])
        ids = []
        for f in range(6):
            out = tr.update(np.array([[10.0 + 3 * f, 20, 50 + 3 * f, 100]]), np.array([0.9]))
            ids.extend(out["track_id"].tolist())
        self.assertEqual(ids, [1] * 6)  # the first frame confirms at once, then one id throughout
        self.assertEqual(tr.frames, 6)
        empty = tr.update(np.zeros((0, 4)), np.zeros(0))
        self.assertEqual(len(empty["track_id"]), 0)
        with tempfile.TemporaryDirectory() as tmp:
            det = os.path.join(tmp, "det.txt")
            with open(det, "w") as f:
                for fr in range(1, 7):
                    f.write(f"{fr},-1,{10 + 3 * fr},20,40,80,0.9,-1,-1,-1\n")
                    f.write(f"{fr},-1,{300 - 4 * fr},30,30,60,0.8,-1,-1,-1\n")
            cols = toi.track_detections(det)
            out = os.path.join(tmp, "tracks.txt")
            run_toi("track", "--detections", det, "--out", out)
            rows = [line.split(",") for line in open(out).read().splitlines()]
            self.assertEqual(len(rows), len(cols["frame"]))
            self.assertEqual([int(r[1]) for r in rows], cols["track_id"].tolist())
            np.testing.assert_allclose([float(r[2]) for r in rows], cols["x1"], atol=0.006)
            d = toi.read_detections(det)
            self.assertEqual(d["frame"][0], 0)

    def test_track_eval_cli_json_and_toi_ground_truth(self):
        with tempfile.TemporaryDirectory() as tmp:
            gt = os.path.join(tmp, "0007.txt")  # TOI: frames from 0, x1 y1 x2 y2
            with open(gt, "w") as f:
                f.write("0 1 10 10 50 90 1\n1 1 12 10 52 90 1\n2 1 14 10 54 90 0\n3 1 16 10 56 90 0\n")
            tracks = os.path.join(tmp, "t.txt")  # MOT: frames from 1; frame 4 missed, one false box
            with open(tracks, "w") as f:
                f.write("1,5,10,10,40,80,1\n2,5,12,10,40,80,1\n3,5,14,10,40,80,1\n3,6,300,10,40,80,1\n")
            out = json.loads(run_toi("track-eval", "--gt-format", "toi", "--gt", gt, "--tracks", tracks, "--json"))
            seq = out["sequences"][0]
            self.assertEqual(seq["name"], "0007")
            self.assertEqual((seq["FN"], seq["FP"], seq["IDs"]), (1, 1, 0))
            self.assertAlmostEqual(seq["MOTA"], 100 * (1 - 2 / 4))
            self.assertAlmostEqual(seq["IDF1"], 100 * 2 * 3 / (4 + 4))

    def test_bad_detections_are_toi_errors(self):
        tr = toi.Tracker()
        with self.assertRaisesRegex(toi.Error, "outside \\[0, 1\\]"):
            tr.update(np.array([[0.0, 0, 10, 10]]), np.array([1.5]))
        with self.assertRaisesRegex(toi.Error, "track.\\* keys"):
            toi.Tracker(overrides=["model.use_trg=false"])


class BadInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.model = toi.init_model(TINY, ["model.use_semantics=false", "train.threads=1"])

    def test_errors_are_toi_errors_and_the_interpreter_survives(self):
        est = toi.StreamingEstimator(self.model)
        rgb = np.zeros((96, 160, 3), np.uint8)
        boxes = np.array([[10, 10, 40, 40], [50, 10, 80, 40]], np.float32)
        cases = [
            (lambda: est.push(rgb.astype(np.float64), boxes, [1, 2]), "rgb: expected uint8 [H, W, 3]"),
            (lambda: est.push(rgb[:, :, 0], boxes, np.array([1, 2])), "got uint8 [96, 160]"),
            (lambda: est.push(rgb, boxes[:, :3], np.array([1, 2])), "boxes: expected float [N, 4]"),
            (lambda: est.push(rgb, boxes, np.array([1, 2, 3])), "track_ids: expected int [N]"),
            (lambda: est.push(rgb, boxes, np.array([1.0, 2.0])), "track_ids: expected int"),
            (lambda: est.push(rgb, boxes, np.array([4, 4])), "track id 4"),
            (lambda: toi.read_toi("/nonexistent/0001.txt"), "/nonexistent/0001.txt"),
            (lambda: toi.load_run("/nonexistent/run"), "/nonexistent/run/config.yaml"),
            (lambda: toi.average_precision(np.array([0.1, 0.2]), np.array([0, 2])), "expected 0 or 1"),
            (lambda: toi.average_precision([[0.1], [0.2, 0.3]], [1, 0]), "scores: expected an array-like float [n]"),
            (lambda: toi.average_precision(["a", "b"], [1, 0]), "scores: expected float [n], got <U1 [2]"),
        ]
        for call, needle in cases:
            with self.assertRaises(toi.Error) as ctx:
                call()
            self.assertIn(needle, str(ctx.exception))
            self.assertIsInstance(ctx.exception, RuntimeError)
        out = est.push(rgb, boxes, np.array([1, 2]), 3.0)  # still works after the errors
        self.assertEqual(out["track_id"].tolist(), [1, 2])
        self.assertEqual(out["intention"], "left")
        times = est.last_times  # every stage (resize then flow beside lanes), and the push outside them, add up to the push
        staged = (max(times["resize_ms"] + times["flow_ms"], times["lanes_ms"]) + times["frame_backbone_ms"]
                  + times["flow_backbone_ms"] + times["semantic_backbone_ms"] + times["clip_ms"] + times["roi_ms"]
                  + times["lstm_ms"] + times["gather_ms"] + times["heads_ms"] + times["reasons_ms"])
        self.assertGreaterEqual(times["other_ms"], 0.0)
        self.assertAlmostEqual(staged + times["other_ms"], times["total_ms"], places=6)


class ArrayLikes(unittest.TestCase):
    """Every array argument takes what numpy and scikit-learn take: lists, tuples, nested lists,
    integer scores, with the same result as numpy arrays (as a user calls them)."""

    def test_metrics_take_lists_tuples_and_integer_scores(self):
        from sklearn.metrics import average_precision_score

        scores, labels = [0.9, 0.1, 0.8, 0.3], [1, 0, 1, 0]
        expected = toi.average_precision(np.array(scores), np.array(labels))
        self.assertEqual(toi.average_precision(scores, labels), expected)
        self.assertEqual(toi.average_precision(tuple(scores), tuple(labels)), expected)
        self.assertEqual(toi.average_precision(scores, [True, False, True, False]), expected)
        self.assertAlmostEqual(toi.average_precision([1, 0, 1, 0], [1, 0, 0, 1]),
                               average_precision_score([1, 0, 0, 1], [1, 0, 1, 0]), places=12)
        self.assertEqual(toi.f1_accuracy(scores, labels), toi.f1_accuracy(np.array(scores), np.array(labels)))
        drives = ["a", "a", "b", "b"]
        self.assertEqual(toi.bootstrap_ci(scores, labels, drives, resamples=50),
                         toi.bootstrap_ci(np.array(scores), np.array(labels), drives, resamples=50))
        other = [0.2, 0.4, 0.9, 0.1]
        self.assertEqual(toi.bootstrap_difference_ci(scores, other, labels, drives, resamples=50),
                         toi.bootstrap_difference_ci(np.array(scores), np.array(other), np.array(labels), drives,
                                                     resamples=50))

    def test_streaming_and_tracking_take_nested_lists(self):
        model = toi.init_model(TINY, ["model.use_semantics=false", "train.threads=1"])
        rgb = np.zeros((96, 160, 3), np.uint8)
        boxes = [[10, 10, 40, 40], [50.5, 10, 80, 40]]
        a = toi.StreamingEstimator(model).push(rgb, boxes, [1, 2], 1.0)
        b = toi.StreamingEstimator(model).push(rgb, np.array(boxes, np.float32), np.array([1, 2]), 1.0)
        self.assertEqual(a["score"].tolist(), b["score"].tolist())
        t1, t2 = toi.Tracker(), toi.Tracker()
        for shift in range(3):
            moved = [[x1 + shift, y1, x2 + shift, y2] for x1, y1, x2, y2 in boxes]
            la = t1.update(moved, [0.9, 0.8])
            lb = t2.update(np.array(moved), np.array([0.9, 0.8]))
        self.assertEqual(la["track_id"].tolist(), lb["track_id"].tolist())
        self.assertEqual(len(la["track_id"]), 2)


class Streaming(unittest.TestCase):
    """A synthetic drive streamed through toi.StreamingEstimator scores as `toi predict` does."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        d = cls.tmp.name
        run_toi("synth", "--out", d, "--drives", "1", "--frames", str(FRAMES), "--seed", "4",
                "--set", "synth.png_compression=0")
        cls.drive = os.path.join(d, "raw", "2011_09_26", "2011_09_26_drive_0001_sync")
        cls.boxes = os.path.join(d, "annotations", "toi", "0001.txt")
        cls.semantic_dir = os.path.join(d, "semantic")
        cls.overrides = [f"prep.semantic=png:{cls.semantic_dir}", "train.threads=1"]
        # --precision config: the library's precision (the CLI's default, auto, may pick bf16 heads)
        run_toi("predict", "--config", TINY, "--raw", cls.drive, "--boxes", cls.boxes, "--out",
                os.path.join(d, "predict"), "--quiet", "--precision", "config",
                *sum([["--set", o] for o in cls.overrides], []))
        with open(os.path.join(d, "predict", "predictions.jsonl")) as f:
            cls.expected = {(r["frame"], r["obj_id"]): r["score"] for r in map(json.loads, f)}

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def stream(self, model):
        """Every (frame, track) score of the drive streamed through `model`."""
        est = toi.StreamingEstimator(model)
        self.assertTrue(est.needs_semantic)
        ann = toi.read_toi(self.boxes)
        yaw = toi.read_oxts(self.drive)["yaw_rate_deg_s"]
        got = {}
        for f in range(FRAMES):
            rgb = toi.read_png(os.path.join(self.drive, "image_02", "data", f"{f:010d}.png"))
            rows = ann["frame"] == f
            boxes = np.stack([ann[k][rows] for k in ("x1", "y1", "x2", "y2")], axis=1)
            ids = ann["obj_id"][rows]
            semantic = None
            if rows.any():
                semantic = toi.read_png(os.path.join(self.semantic_dir, "0001", f"{f:010d}.png"))
            out = est.push(rgb, boxes, ids, float(yaw[f]), semantic=semantic)
            self.assertEqual(out["frame"], f)
            # Reasons: the guidance factors' drops, a reason for each important object.
            self.assertEqual(out["contributions"].shape, (len(out["score"]), len(out["reason_names"])))
            if out["important"].any():
                self.assertEqual(out["reason_names"], ["intention", "semantic", "traffic_rule"])
            for imp, reason in zip(out["important"], out["reason"]):
                self.assertEqual(bool(reason), bool(imp))
            for tid, score in zip(out["track_id"], out["score"]):
                got[(f, int(tid))] = float(score)
        est.reset()
        self.assertEqual(est.frames_pushed, 0)
        return got

    def test_streaming_equals_toi_predict(self):
        model = toi.init_model(TINY, self.overrides)
        self.assertGreater(model.parameters, 0)
        self.assertEqual(model.config["data"]["clip_length"], 4)
        got = self.stream(model)
        self.assertEqual(set(got), set(self.expected))
        worst = max(abs(got[k] - self.expected[k]) for k in got)
        self.assertLessEqual(worst, 1e-6)
        # The comparison can tell: other weights (train.seed) move the scores far beyond 1e-6.
        other = self.stream(toi.init_model(TINY, self.overrides + ["train.seed=99"]))
        self.assertGreater(max(abs(other[k] - self.expected[k]) for k in got), 1e-3)

    def test_predict_cli_refuses_the_old_video_option_clearly(self):
        base = [TOI_BIN, "predict", "--config", TINY, "--boxes", self.boxes, "--quiet",
                "--out", os.path.join(self.tmp.name, "cli")]
        old = subprocess.run(base + ["--raw", self.drive, "--video", "out.mp4"], capture_output=True, text=True)
        self.assertNotEqual(old.returncode, 0)
        self.assertIn("--video-out", old.stderr)
        missing = subprocess.run(base + ["--video", "nothing.mp4"], capture_output=True, text=True)
        self.assertNotEqual(missing.returncode, 0)
        self.assertIn("nothing.mp4: input video not found", missing.stderr)
        both = subprocess.run(base + ["--raw", self.drive, "--oxts", self.drive, "--yaw-csv", self.boxes],
                              capture_output=True, text=True)
        self.assertIn("give the yaw rate one way", both.stderr)

    def test_predict_drive_columns_equal_the_jsonl(self):
        model = toi.init_model(TINY, self.overrides)
        cols = toi.predict_drive(model, self.drive, self.boxes)
        self.assertEqual(len(cols["score"]), len(self.expected))
        for f, o, s in zip(cols["frame"], cols["obj_id"], cols["score"]):
            self.assertLessEqual(abs(float(s) - self.expected[(int(f), int(o))]), 1e-6)
        self.assertTrue(set(cols["intention"]) <= {"left", "straight", "right"})
        self.assertTrue(((cols["label"] == 0) | (cols["label"] == 1)).all())


class Ensemble(unittest.TestCase):
    """An ensemble run (model.kind: ensemble) made by `toi train` predicts from Python as from the CLI."""

    def test_predict_drive_of_an_ensemble_equals_toi_predict(self):
        with tempfile.TemporaryDirectory() as d:
            run_toi("synth", "--out", d, "--drives", "2", "--frames", "12", "--seed", "5")
            cfg = os.path.join(d, "cfg")
            os.makedirs(cfg)
            with open(os.path.join(cfg, "area.yaml"), "w") as f:
                f.write("model:\n  kind: heuristic\nbaseline:\n  heuristic: area\n")
            with open(os.path.join(cfg, "logreg.yaml"), "w") as f:
                f.write("model:\n  kind: logreg\n")
            with open(os.path.join(cfg, "pair.yaml"), "w") as f:
                f.write("data:\n  clip_length: 4\nmodel:\n  kind: ensemble\n"
                        "  members: [area.yaml, logreg.yaml]\n  combine: rank_mean\n  smooth: 0.5\n")
            ann = os.path.join(d, "annotations", "toi")
            run = os.path.join(d, "run")
            run_toi("train", "--config", os.path.join(cfg, "pair.yaml"), "--annotations", ann, "--out", run, "--quiet")
            model = toi.load_run(run)
            self.assertEqual(model.config["model"]["kind"], "ensemble")
            drive = os.path.join(d, "raw", "2011_09_26", "2011_09_26_drive_0001_sync")
            boxes = os.path.join(ann, "0001.txt")
            cols = toi.predict_drive(model, drive, boxes)
            run_toi("predict", "--run", run, "--raw", drive, "--boxes", boxes, "--out", os.path.join(d, "p"), "--quiet")
            with open(os.path.join(d, "p", "predictions.jsonl")) as f:
                expected = {(r["frame"], r["obj_id"]): r["score"] for r in map(json.loads, f)}
            self.assertEqual(len(cols["score"]), len(expected))
            for fr, o, sc in zip(cols["frame"], cols["obj_id"], cols["score"]):
                self.assertLessEqual(abs(float(sc) - expected[(int(fr), int(o))]), 1e-6)
            self.assertTrue(((cols["score"] >= 0) & (cols["score"] <= 1)).all())
            # Reasons (docs/reasons.md): the cue groups' contributions, and a reason exactly for the
            # important objects, as toi predict's CSV has them.
            cues = ["distance", "path", "closing", "lateral", "turn", "age", "scene"]
            for c in cues:
                self.assertEqual(len(cols["contrib_" + c]), len(cols["score"]))
            for imp, reason in zip(cols["important"], cols["reason"]):
                self.assertEqual(bool(reason), bool(imp))
                self.assertTrue(reason in cues or not reason)
            with open(os.path.join(d, "p", "predictions.csv")) as f:
                header = f.readline().strip().split(",")
            self.assertEqual(header[-8:], ["reason"] + ["contrib_" + c for c in cues])
            with self.assertRaises(toi.Error):
                toi.StreamingEstimator(model)  # no one network to stream: predict_drive scores it


if __name__ == "__main__":
    unittest.main(verbosity=2)
