#!/usr/bin/env python3
"""The RRF leaf network of `examples/eval_speed.rs` (15 -> 20 -> 10 -> 3, the
1-leaf model) evaluated by ONNX Runtime and by numpy (OpenBLAS) layer by
layer, one thread, at batches of 65 536 and 4096, against rrf's
`eval_batch` and the single-thread sgemm rate of numpy and of the `gemm`
crate, all measured in the same run: the script alternates rounds of ONNX
Runtime and numpy with runs of `eval_speed --rates` (the Rust side, which
prints its own rates and writes the network to `out/eval_speed/leaf.json`),
and keeps the fastest of each.

How to run (from the repository root):

    python3 -m venv ../venv-eval
    ../venv-eval/bin/pip install numpy onnx onnxruntime
    cargo build --release --example eval_speed
    ../venv-eval/bin/python tools/eval_speed_peers.py [--rounds 3] [--rust target/release/examples/eval_speed]

The network is the same: per-column min-max normalisation clamped to [-1, 1],
15 -> 20 -> 10 -> 3 with tanh hidden layers, linear output, de-normalisation.
The script checks that ONNX Runtime and numpy agree with each other before
timing them. Not needed by `cargo test`.
"""

import argparse
import platform
import subprocess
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

BATCHES = (65536, 4096)


def load(path):
    with open(path) as f:
        doc = json.load(f)
    layers = []
    for l in doc["layers"]:
        w = np.array(l["weights_row_major"], dtype=np.float32).reshape(l["n_out"], l["n_in"])
        b = np.array(l["bias"], dtype=np.float32)
        layers.append((w, b))
    return doc, layers


def build_onnx(doc, layers, normalise=True):
    """The leaf as an ONNX graph. With `normalise=False`, the network alone
    (Gemm and Tanh, no input clamp or output de-normalisation): less than
    rrf computes, so ONNX Runtime's time for it is a lower bound."""
    gain = np.array(doc["input_gain"], dtype=np.float32)
    off = np.array(doc["input_xoffset"], dtype=np.float32)
    ogain = np.array(doc["output_gain"], dtype=np.float32)
    ooff = np.array(doc["output_xoffset"], dtype=np.float32)
    inits = []
    nodes = []
    prev = "x"
    if normalise:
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
    if normalise:
        nodes.append(helper.make_node("Sub", [prev, "lo"], ["y0"]))
        nodes.append(helper.make_node("Mul", ["y0", "inv_ogain"], ["y1"]))
        nodes.append(helper.make_node("Add", ["y1", "ooff"], ["y"]))
    else:
        nodes.append(helper.make_node("Identity", [prev], ["y"]))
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


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def rust_rates(binary):
    out = subprocess.run([binary, "--rates"], check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rust", default="target/release/examples/eval_speed")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", default="out/eval_speed/leaf.json")
    args = ap.parse_args()

    rust = [rust_rates(args.rust)]  # also writes the network to leaf.json
    doc, layers = load(args.json)
    dim = layers[0][0].shape[1]
    macs = sum(w.size for w, _ in layers)
    rng = np.random.default_rng(1)
    xs = {b: rng.uniform(-1.0, 1.0, size=(b, dim)).astype(np.float32) for b in BATCHES}

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    sess = ort.InferenceSession(build_onnx(doc, layers), opts, providers=["CPUExecutionProvider"])
    bare = ort.InferenceSession(build_onnx(doc, layers, normalise=False), opts, providers=["CPUExecutionProvider"])
    for x in xs.values():
        y_ort = sess.run(["y"], {"x": x})[0]
        y_np = numpy_eval(doc, layers, x)
        diff = float(np.max(np.abs(y_ort - y_np)) / max(1e-30, float(np.max(np.abs(y_np)))))
        assert diff < 1e-4, f"ONNX Runtime and numpy disagree: {diff}"

    big = np.full((1024, 1024), 0.5, dtype=np.float32)
    t_ort = {b: float("inf") for b in BATCHES}
    t_np = {b: float("inf") for b in BATCHES}
    t_bare = {b: float("inf") for b in BATCHES}
    t_sgemm = float("inf")
    for r in range(args.rounds):
        for b, x in xs.items():
            t_ort[b] = min(t_ort[b], best_time(lambda: sess.run(["y"], {"x": x})))
            t_bare[b] = min(t_bare[b], best_time(lambda: bare.run(["y"], {"x": x})))
            t_np[b] = min(t_np[b], best_time(lambda: numpy_eval(doc, layers, x)))
        t_sgemm = min(t_sgemm, best_time(lambda: big @ big))
        if r > 0:
            rust.append(rust_rates(args.rust))
    best = lambda key: max(r[key] for r in rust)  # noqa: E731
    np_sgemm = 1024**3 / t_sgemm
    crate_sgemm = best("gemm_crate_sgemm_macs_per_second")
    sgemm = max(np_sgemm, crate_sgemm)
    print(f"CPU: {cpu_name()}; rrf kernel ISA {rust[0]['isa']}, arithmetic {rust[0]['arithmetic']}")
    print(f"1 thread, {dim}-{'-'.join(str(w.shape[0]) for w, _ in layers)} ({macs} multiply-adds per sample), "
          f"fastest of {args.rounds} alternating rounds (onnxruntime {ort.__version__}, numpy {np.__version__})")
    print(f"sgemm 1024^3: numpy/OpenBLAS {np_sgemm / 1e9:.1f} GMAC/s, gemm crate {crate_sgemm / 1e9:.1f} GMAC/s")
    print(f"{'batch':>6} {'evaluator':<32} {'Msamples/s':>11} {'GMAC/s':>8} {'% of sgemm':>11}")
    for b in BATCHES:
        ours = best(f"batch_{b}_samples_per_second")
        for name, rate in [("ONNX Runtime (CPU EP)", b / t_ort[b]), ("ONNX Runtime, network alone", b / t_bare[b]),
                           ("numpy/OpenBLAS layer by layer", b / t_np[b]), ("rrf eval_batch", ours)]:
            print(f"{b:>6} {name:<32} {rate / 1e6:>11.2f} {rate * macs / 1e9:>8.2f} {100 * rate * macs / sgemm:>10.1f}%")
        print(f"{b:>6} rrf / ONNX Runtime: {ours * t_ort[b] / b:.2f}x (network alone: {ours * t_bare[b] / b:.2f}x)   "
              f"rrf / numpy: {ours * t_np[b] / b:.2f}x")


if __name__ == "__main__":
    main()
