#!/usr/bin/env python3
"""Evaluate the RRF leaf network of `examples/eval_speed.rs` with ONNX Runtime
and with numpy (OpenBLAS) layer by layer, batch 4096, one thread, and compare
with the numbers the Rust example measured in the same session.

How to run (from the repository root):

    python3 -m venv ../venv-eval
    ../venv-eval/bin/pip install numpy onnx onnxruntime
    cargo run --release --example eval_speed            # writes out/eval_speed/leaf.json
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 ../venv-eval/bin/python tools/eval_speed_peers.py

The network is the same: per-column min-max normalisation clamped to [-1, 1],
15 -> 20 -> 10 -> 3 with tanh hidden layers, linear output, de-normalisation.
The script checks that ONNX Runtime and numpy agree with each other before
timing them. Not needed by `cargo test`.
"""

import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import onnx  # noqa: E402
from onnx import TensorProto, helper, numpy_helper  # noqa: E402
import onnxruntime as ort  # noqa: E402

BATCH = 4096


def load(path):
    with open(path) as f:
        doc = json.load(f)
    layers = []
    for l in doc["layers"]:
        w = np.array(l["weights_row_major"], dtype=np.float32).reshape(l["n_out"], l["n_in"])
        b = np.array(l["bias"], dtype=np.float32)
        layers.append((w, b))
    return doc, layers


def build_onnx(doc, layers):
    gain = np.array(doc["input_gain"], dtype=np.float32)
    off = np.array(doc["input_xoffset"], dtype=np.float32)
    ogain = np.array(doc["output_gain"], dtype=np.float32)
    ooff = np.array(doc["output_xoffset"], dtype=np.float32)
    inits = [
        numpy_helper.from_array(gain, "gain"),
        numpy_helper.from_array(off, "off"),
        numpy_helper.from_array(np.array([-1.0], dtype=np.float32), "lo"),
        numpy_helper.from_array(np.array([1.0], dtype=np.float32), "hi"),
        numpy_helper.from_array(1.0 / ogain, "inv_ogain"),
        numpy_helper.from_array(ooff, "ooff"),
    ]
    nodes = [
        helper.make_node("Sub", ["x", "off"], ["x0"]),
        helper.make_node("Mul", ["x0", "gain"], ["x1"]),
        helper.make_node("Add", ["x1", "lo"], ["x2"]),
        helper.make_node("Clip", ["x2", "lo", "hi"], ["h0"]),
    ]
    prev = "h0"
    for i, (w, b) in enumerate(layers):
        inits.append(numpy_helper.from_array(w, f"w{i}"))
        inits.append(numpy_helper.from_array(b, f"b{i}"))
        out = f"z{i}"
        nodes.append(helper.make_node("Gemm", [prev, f"w{i}", f"b{i}"], [out], transB=1))
        if i + 1 < len(layers):
            nodes.append(helper.make_node("Tanh", [out], [f"h{i + 1}"]))
            prev = f"h{i + 1}"
        else:
            prev = out
    nodes.append(helper.make_node("Sub", [prev, "lo"], ["y0"]))
    nodes.append(helper.make_node("Mul", ["y0", "inv_ogain"], ["y1"]))
    nodes.append(helper.make_node("Add", ["y1", "ooff"], ["y"]))
    dim = layers[0][0].shape[1]
    graph = helper.make_graph(
        nodes,
        "rrf_leaf",
        [helper.make_tensor_value_info("x", TensorProto.FLOAT, [None, dim])],
        [helper.make_tensor_value_info("y", TensorProto.FLOAT, [None, 3])],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    onnx.checker.check_model(model)
    return model.SerializeToString()


def numpy_eval(doc, layers, x):
    gain = np.array(doc["input_gain"], dtype=np.float32)
    off = np.array(doc["input_xoffset"], dtype=np.float32)
    h = np.clip(gain * (x - off) - 1.0, -1.0, 1.0)
    for i, (w, b) in enumerate(layers):
        h = h @ w.T + b
        if i + 1 < len(layers):
            np.tanh(h, out=h)
    ogain = np.array(doc["output_gain"], dtype=np.float32)
    ooff = np.array(doc["output_xoffset"], dtype=np.float32)
    return (h + 1.0) / ogain + ooff


def best_time(f, seconds=0.5):
    f()
    calls = 0
    t = time.perf_counter()
    while time.perf_counter() - t < seconds / 3:
        f()
        calls += 1
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        for _ in range(max(calls, 1)):
            f()
        best = min(best, (time.perf_counter() - t) / max(calls, 1))
    return best


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "out/eval_speed/leaf.json"
    doc, layers = load(path)
    dim = layers[0][0].shape[1]
    rng = np.random.default_rng(1)
    x = rng.uniform(-1.0, 1.0, size=(BATCH, dim)).astype(np.float32)

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    sess = ort.InferenceSession(build_onnx(doc, layers), opts, providers=["CPUExecutionProvider"])
    y_ort = sess.run(["y"], {"x": x})[0]
    y_np = numpy_eval(doc, layers, x)
    diff = float(np.max(np.abs(y_ort - y_np)) / max(1e-30, float(np.max(np.abs(y_np)))))
    assert diff < 1e-4, f"ONNX Runtime and numpy disagree: {diff}"

    t_ort = best_time(lambda: sess.run(["y"], {"x": x}))
    t_np = best_time(lambda: numpy_eval(doc, layers, x))
    ours = doc.get("rrf_batch_samples_per_second", float("nan"))
    print(f"batch {BATCH}, 1 thread, 15-20-10-3 (onnxruntime {ort.__version__}, numpy {np.__version__})")
    print(f"{'evaluator':<34} {'Msamples/s':>11}")
    print(f"{'ONNX Runtime (CPU EP)':<34} {BATCH / t_ort / 1e6:>11.2f}")
    print(f"{'numpy/OpenBLAS layer by layer':<34} {BATCH / t_np / 1e6:>11.2f}")
    print(f"{'rrf eval_batch (from leaf.json)':<34} {ours / 1e6:>11.2f}")
    print(f"rrf / ONNX Runtime: {ours * t_ort / BATCH:.2f}x   rrf / numpy: {ours * t_np / BATCH:.2f}x")


if __name__ == "__main__":
    main()
