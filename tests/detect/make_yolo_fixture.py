#!/usr/bin/python3
"""Writes the tiny ONNX detectors of tests/detect: networks whose output tensor is known.

No detector weights can be downloaded for the tests, so each fixture is a graph that ignores its
image and always outputs the same raw candidates (the table below), in a YOLO export's layout:

  images [1, 3, 640, 640] -> GlobalAveragePool [1, 3, 1, 1]
    -> Conv 1x1, zero weights, bias = the values [1, C, 1, 1]   (C = values per candidate x N)
    -> Reshape [1, C/N, N]                    yolov8: [1, 4 + 80, N]
    -> Transpose (0, 2, 1)                    yolov5: [1, N, 5 + 80]

OpenCV 4.6's DNN module folds a graph whose output is a bare Constant away, and cannot broadcast a
small variable tensor against a large constant; this chain loads and reproduces the bias exactly.

  /usr/bin/python3 tests/detect/make_yolo_fixture.py tests/detect/fixtures          # write
  /usr/bin/python3 tests/detect/make_yolo_fixture.py --check tests/detect/fixtures  # compare

The candidates must stay equal to kCandidates in tests/detect/onnx_detector_test.cpp (that test
checks the network's output against it).
"""
import argparse
import os
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OPSET = 12
IR_VERSION = 7  # the IR of opset 12; fixed so the bytes do not depend on the onnx release
INPUT_SIZE = 640
NUM_CLASSES = 80
COCO = {"person": 0, "bicycle": 1, "car": 2, "motorcycle": 3, "bus": 5, "train": 6, "truck": 7, "dog": 16}

# (cx, cy, w, h) in the 640 x 640 letterboxed input, objectness, {class: score}. YOLOv8 has no
# objectness: its class score is objectness x class score, so both layouts decode alike.
CANDIDATES = [
    ((200, 300, 100, 80), 1.0, {"car": 0.9, "train": 0.1}),   # kept
    ((210, 300, 100, 80), 1.0, {"car": 0.8}),                 # IoU 0.82 with the car above: suppressed
    ((200, 300, 100, 80), 1.0, {"truck": 0.7}),               # same place, another class: kept
    ((400, 400, 50, 50), 1.0, {"dog": 0.95, "car": 0.3}),     # best class not a road user: dropped
    ((600, 300, 20, 60), 1.0, {"person": 0.2}),               # below the 0.25 threshold
    ((500, 320, 40, 120), 0.5, {"person": 0.8}),              # score 0.5 x 0.8 = 0.4
    ((10, 320, 40, 40), 1.0, {"bicycle": 0.5}),               # crosses the left edge: clipped
    ((300, 50, 60, 40), 1.0, {"bus": 0.85}),                  # inside the top padding: no area left
    ((100, 490, 40, 40), 1.0, {"motorcycle": 0.6}),           # into the bottom padding: clipped
    ((600, 200, 30, 20), 1.0, {"car": 0.3}),                  # a small far car
]


def candidate_values(layout):
    """[N, V]: one row per candidate, V = 5 + 80 (yolov5) or 4 + 80 (yolov8)."""
    rows = []
    for box, objectness, scores in CANDIDATES:
        classes = np.zeros(NUM_CLASSES, dtype=np.float32)
        for name, score in scores.items():
            classes[COCO[name]] = score
        if layout == "yolov5":
            rows.append(np.concatenate([np.float32(box), [np.float32(objectness)], classes]))
        else:
            rows.append(np.concatenate([np.float32(box), np.float32(objectness) * classes]))
    return np.stack(rows).astype(np.float32)


def constant_output_model(values_vn, transpose, output_name):
    """A graph outputting values_vn ([V, N]) as [1, V, N], or [1, N, V] with transpose."""
    v, n = values_vn.shape
    channels = v * n
    weight = numpy_helper.from_array(np.zeros((channels, 3, 1, 1), np.float32), "weight")
    bias = numpy_helper.from_array(values_vn.reshape(channels), "bias")  # channel k * N + i = value k of i
    shape = numpy_helper.from_array(np.array([1, v, n], np.int64), "shape")
    nodes = [
        helper.make_node("GlobalAveragePool", ["images"], ["pooled"]),
        helper.make_node("Conv", ["pooled", "weight", "bias"], ["values"], kernel_shape=[1, 1]),
        helper.make_node("Reshape", ["values", "shape"], ["vn" if transpose else output_name]),
    ]
    out_shape = [1, v, n]
    if transpose:
        nodes.append(helper.make_node("Transpose", ["vn"], [output_name], perm=[0, 2, 1]))
        out_shape = [1, n, v]
    graph = helper.make_graph(
        nodes, "constant_detector",
        [helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, INPUT_SIZE, INPUT_SIZE])],
        [helper.make_tensor_value_info(output_name, TensorProto.FLOAT, out_shape)],
        initializer=[weight, bias, shape])
    model = helper.make_model(graph, producer_name="toi-tests", opset_imports=[helper.make_opsetid("", OPSET)])
    model.ir_version = IR_VERSION
    onnx.checker.check_model(model)
    return model


def fixtures():
    """File name -> serialised model."""
    v5 = candidate_values("yolov5")  # [N, 85]
    v8 = candidate_values("yolov8")  # [N, 84]
    bad = np.arange(6 * 7, dtype=np.float32).reshape(6, 7) / 10  # [1, 6, 7]: neither layout
    models = {
        "yolov5_tiny.onnx": constant_output_model(v5.T.copy(), transpose=True, output_name="output"),
        "yolov8_tiny.onnx": constant_output_model(v8.T.copy(), transpose=False, output_name="output0"),
        "bad_layout.onnx": constant_output_model(bad, transpose=False, output_name="output0"),
    }
    return {name: model.SerializeToString() for name, model in models.items()}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("folder", help="fixtures folder (tests/detect/fixtures)")
    parser.add_argument("--check", action="store_true", help="compare with the files there instead of writing")
    args = parser.parse_args()
    stale = []
    for name, data in fixtures().items():
        path = os.path.join(args.folder, name)
        if args.check:
            with open(path, "rb") as f:
                if f.read() != data:
                    stale.append(path)
        else:
            os.makedirs(args.folder, exist_ok=True)
            with open(path, "wb") as f:
                f.write(data)
            print(f"wrote {path} ({len(data)} bytes)")
    if stale:
        print("stale fixtures (rerun without --check): " + " ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
