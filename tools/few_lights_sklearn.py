#!/usr/bin/env python3
"""A peer's baseline on the few-light dataset of `rrf-lab/examples/few_lights.rs`:
one scikit-learn MLP (tanh, Adam) trained on `train.csv` and measured on
`heldout.csv` (lights it has not seen), with the relative L2 error the
example reports, so the example's table can be read against a learner
that no one here wrote.

How to run (from the repository root):

    cargo run --release -p rrf-lab --example few_lights -- --out out/few_lights
    python3 -m venv ../venv-eval
    ../venv-eval/bin/pip install numpy pandas scikit-learn
    ../venv-eval/bin/python tools/few_lights_sklearn.py out/few_lights [--epochs 100] [--seeds 1,2]

Inputs are the 15 raw columns (position, view, light, normal, albedo),
standardised; targets are the RGB columns scaled by their standard
deviation. Not needed by `cargo test`.
"""

import argparse
import time

import numpy as np
import pandas as pd
from sklearn.neural_network import MLPRegressor
from sklearn.preprocessing import StandardScaler

COLUMNS = ["px", "py", "pz", "vx", "vy", "vz", "lx", "ly", "lz", "nx", "ny", "nz", "a0", "a1", "a2"]


def relative_l2(p, t):
    return float(np.sqrt(((p - t) ** 2).sum() / (t ** 2).sum()))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", help="the --out directory of a few_lights run")
    ap.add_argument("--epochs", type=int, default=100)
    ap.add_argument("--seeds", default="1,2")
    ap.add_argument("--hidden", default="20,10;64,32", help="layer sizes, ';' between networks")
    args = ap.parse_args()
    train = pd.read_csv(f"{args.dir}/train.csv")
    held = pd.read_csv(f"{args.dir}/heldout.csv")
    x, y = train[COLUMNS].values, train[["r", "g", "b"]].values
    xh, yh = held[COLUMNS].values, held[["r", "g", "b"]].values
    scaler = StandardScaler().fit(x)
    scale = y.std()
    print("| network | seed | training error | held-out error | seconds |")
    print("| --- | --- | --- | --- | --- |")
    for hidden in args.hidden.split(";"):
        layers = tuple(int(h) for h in hidden.split(","))
        for seed in (int(s) for s in args.seeds.split(",")):
            t = time.time()
            m = MLPRegressor(hidden_layer_sizes=layers, activation="tanh", max_iter=args.epochs, random_state=seed)
            m.fit(scaler.transform(x), y / scale)
            train_err = relative_l2(m.predict(scaler.transform(x)) * scale, y)
            held_err = relative_l2(m.predict(scaler.transform(xh)) * scale, yh)
            print(f"| {hidden} | {seed} | {100 * train_err:.1f} % | {100 * held_err:.1f} % | {time.time() - t:.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()
