"""Cross-check rrf-sampling against scipy.stats.qmc and SMT.

Not needed by `cargo test`. Set up once, outside the repository:

    python3 -m venv ../venv-sampling
    ../venv-sampling/bin/pip install scipy smt

Then, from the repository root:

    # scipy LHS / random-cd and SMT ESE over 20 seeds on this machine: the
    # baseline columns of the targets table in issue 3, with median times.
    ../venv-sampling/bin/python tools/sampling/check.py baselines

    # Run our `lhs` example, recompute its metrics with scipy/numpy from the
    # CSV it wrote, and compare with what the example printed.
    ../venv-sampling/bin/python tools/sampling/check.py lhs --n 64 --dims 6 --optimize cd --seed 3

    # Run our `sphere` example and test the directions with scipy
    # (KS on z and azimuth, Rayleigh, chi-square on equal-area cells, each
    # at 1e-3/4; unit norm within 4 ulp).
    ../venv-sampling/bin/python tools/sampling/check.py sphere --method muller --n 100000 --seed 1 [--f32]

Exit status 1 when a comparison fails.
"""

import argparse
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy import stats
from scipy.spatial.distance import pdist
from scipy.stats import qmc

ROWS = [(16, 2), (64, 6), (256, 6), (1024, 9)]


def metrics(x):
    n, d = x.shape
    corr = np.corrcoef(x.T) if d > 1 else np.zeros((1, 1))
    return {
        "cd2": qmc.discrepancy(x, method="CD"),
        "wd2": qmc.discrepancy(x, method="WD"),
        "min_distance": pdist(x).min() if n > 1 else float("nan"),
        "max_abs_correlation": np.abs(corr[np.triu_indices(d, 1)]).max() if d > 1 else float("nan"),
    }


def is_latin(x):
    n = x.shape[0]
    strata = np.minimum(np.floor(x * n).astype(int), n - 1)
    return all(sorted(strata[:, j]) == list(range(n)) for j in range(x.shape[1]))


def baselines(args):
    from smt.sampling_methods import LHS

    print("| N×D | scipy LHS CD² | scipy random-cd CD² | random-cd median time | "
          "SMT ESE min distance | ESE median time |")
    print("| --- | --- | --- | --- | --- | --- |")
    for n, d in ROWS:
        plain, cd, cd_t, ese, ese_t = [], [], [], [], []
        for seed in range(args.seeds):
            plain.append(qmc.discrepancy(qmc.LatinHypercube(d=d, rng=seed).random(n)))
            t = time.perf_counter()
            x = qmc.LatinHypercube(d=d, optimization="random-cd", rng=seed).random(n)
            cd_t.append(time.perf_counter() - t)
            cd.append(qmc.discrepancy(x))
            t = time.perf_counter()
            x = LHS(xlimits=np.array([[0.0, 1.0]] * d), criterion="ese", seed=seed)(n)
            ese_t.append(time.perf_counter() - t)
            ese.append(pdist(x).min())
        print(f"| {n}×{d} | {np.mean(plain):.3e} | {np.mean(cd):.3e} | "
              f"{1e3 * np.median(cd_t):.1f} ms | {np.mean(ese):.4f} | {1e3 * np.median(ese_t):.1f} ms |",
              flush=True)
    return 0


def run_example(name, extra):
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "rrf-sampling", "--example", name, "--"] + extra
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    printed = {}
    for line in out.splitlines():
        key, sep, value = line.partition("=")
        if sep:
            try:
                printed[key.strip()] = float(value)
            except ValueError:
                pass
    return printed


def lhs(args):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "points.csv"
        printed = run_example("lhs", ["--n", str(args.n), "--dims", str(args.dims), "--optimize",
                                      args.optimize, "--seed", str(args.seed), "--out", str(path)])
        x = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    ours = metrics(x)
    ok = is_latin(x)
    print(f"Latin hypercube: {ok}")
    for key, theirs in ours.items():
        mine = printed.get(key, float("nan"))
        rel = abs(mine - theirs) / max(abs(theirs), 1e-300)
        good = rel < 1e-12 or (math.isnan(mine) and math.isnan(theirs))
        ok &= good
        print(f"{key:22s} rrf {mine:.17g}  scipy {theirs:.17g}  rel. diff {rel:.1e}  {'ok' if good else 'MISMATCH'}")
    return 0 if ok else 1


def sphere(args):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "dirs.csv"
        run_example("sphere", ["--method", args.method, "--n", str(args.n), "--seed", str(args.seed),
                               "--out", str(path)] + (["--f32"] if args.f32 else []))
        v = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    n = len(v)
    norm_err = np.abs(np.linalg.norm(v, axis=1) - 1).max()
    phi = np.mod(np.arctan2(v[:, 1], v[:, 0]) / (2 * np.pi), 1.0)
    p_z = stats.kstest((v[:, 2] + 1) / 2, "uniform").pvalue
    p_phi = stats.kstest(phi, "uniform").pvalue
    p_rayleigh = stats.chi2.sf(3 * n * np.sum(v.mean(axis=0) ** 2), 3)
    zb = np.minimum(((v[:, 2] + 1) / 2 * 10).astype(int), 9)
    pb = np.minimum((phi * 20).astype(int), 19)
    counts = np.bincount(zb * 20 + pb, minlength=200)
    p_cells = stats.chisquare(counts).pvalue
    print(f"n = {n}, max | |v| - 1 | = {norm_err:.2e}")
    print(f"p-values: KS z {p_z:.3g}, KS azimuth {p_phi:.3g}, Rayleigh {p_rayleigh:.3g}, "
          f"chi-square 10x20 cells {p_cells:.3g}")
    alpha = 1e-3 / 4
    tol = 4 * np.finfo(np.float32).eps if args.f32 else 4 * np.finfo(np.float64).eps
    return 0 if min(p_z, p_phi, p_rayleigh, p_cells) > alpha and norm_err <= tol else 1


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("baselines")
    b.add_argument("--seeds", type=int, default=20)
    l = sub.add_parser("lhs")
    l.add_argument("--n", type=int, default=64)
    l.add_argument("--dims", type=int, default=6)
    l.add_argument("--optimize", default="cd", choices=["none", "cd", "maximin"])
    l.add_argument("--seed", type=int, default=3)
    s = sub.add_parser("sphere")
    s.add_argument("--method", default="marsaglia", choices=["marsaglia", "cook", "muller", "map"])
    s.add_argument("--n", type=int, default=100000)
    s.add_argument("--seed", type=int, default=1)
    s.add_argument("--f32", action="store_true", help="sample glam::Vec3 instead of DVec3")
    args = parser.parse_args()
    return {"baselines": baselines, "lhs": lhs, "sphere": sphere}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
