#!/usr/bin/env python3
"""Compares two RRF model files (format 1 or 2) structure for structure.

Reads both with tools/read_model.py (numpy) and reports, object by object,
whether the kd-tree nodes, each leaf's input mask and normalisations, and
every layer's activation, weights and biases are identical bit for bit,
and in which raw input dimensions the root boxes differ (boxes do not
change lookups). Exit status 0 when trees and leaves are identical, 1 when
they are not, 2 on bad input.

    python3 -m venv /some/venv && /some/venv/bin/pip install numpy
    /some/venv/bin/python tools/compare_models.py A.rrf B.rrf

Used to show that a refactoring left the main job's model unchanged
(docs/experiments.md, "The layout change of 0.2.0").
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import read_model as rm  # noqa: E402


def same_bits(x, y):
    """Equal shapes and bit patterns (so -0.0 differs from 0.0, and NaN equals itself)."""
    x, y = np.asarray(x), np.asarray(y)
    if x.shape != y.shape or x.dtype != y.dtype:
        return False
    if x.dtype.kind == "f":
        return np.array_equal(x.view(np.uint8), y.view(np.uint8))
    return np.array_equal(x, y)


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[0], file=sys.stderr)
        print("usage: compare_models.py A.rrf B.rrf", file=sys.stderr)
        return 2
    try:
        a, b = (rm.load_model(p) for p in argv)
    except (rm.FormatError, rm.UsageError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    same = sorted(a.objects) == sorted(b.objects)
    if not same:
        print(f"objects differ: {sorted(a.objects)} against {sorted(b.objects)}")
    nodes = leaves = 0
    box_dims = set()
    for key in sorted(set(a.objects) & set(b.objects)):
        x, y = a.objects[key], b.objects[key]
        tree = lambda o: [(n.kind, n.a, np.float32(n.value).tobytes(), n.below, n.above) for n in o.nodes]  # noqa: E731
        if tree(x) != tree(y) or len(x.leaves) != len(y.leaves):
            print(f"object {key}: the trees differ")
            same = False
            continue
        nodes += len(x.nodes)
        for k, (lx, ly) in enumerate(zip(x.leaves, y.leaves)):
            leaves += 1
            parts = [same_bits(lx.kept, ly.kept)]
            parts += [same_bits(getattr(lx, f), getattr(ly, f)) for f in ("in_xoffset", "in_gain", "out_xoffset", "out_gain")]
            parts.append(len(lx.layers) == len(ly.layers))
            parts += [
                la.act == lb.act and same_bits(la.W, lb.W) and same_bits(la.b, lb.b)
                for la, lb in zip(lx.layers, ly.layers)
            ]
            if not all(parts):
                print(f"object {key}, leaf {k}: differs")
                same = False
        for lo_hi in ("box_min", "box_max"):
            a_bits = np.asarray(getattr(x, lo_hi), dtype=np.float32).view(np.uint32)
            b_bits = np.asarray(getattr(y, lo_hi), dtype=np.float32).view(np.uint32)
            box_dims.update(np.nonzero(a_bits != b_bits)[0].tolist())
    verdict = "identical" if same else "NOT identical"
    print(
        f"{len(a.objects)} objects, {nodes} nodes, {leaves} leaves: trees, masks, normalisations and weights {verdict}; "
        f"root boxes differ in raw dimensions {sorted(box_dims) or 'none'}"
    )
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
