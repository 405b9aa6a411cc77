"""Time per Levenberg-Marquardt iteration: scipy's MINPACK LM against rrf-train.

Runs scipy.optimize.least_squares(method="lm") (MINPACK lmder) with an
analytic, vectorised back-propagation Jacobian on exactly the problem that
`cargo run --release -p rrf-train --example train_curve` trains (the same
normalised training samples, 20-10-3 tanh network and initial weights,
exported by that example), and prints its time per iteration next to
rrf-train's from the same folder's speed.csv.

How to run (never needed by `cargo test`):

    python3 -m venv ../venv-train
    ../venv-train/bin/pip install numpy scipy
    cargo run --release -p rrf-train --example train_curve      # writes out/train_curve/
    ../venv-train/bin/python tools/train/scipy_lm.py out/train_curve

Run both on the same machine, one after the other (the Rust numbers in
speed.csv come from the train_curve run).
"""

import csv
import sys
import time

import numpy as np
import scipy
import scipy.optimize

SIZES = [15, 20, 10, 3]


def layers(w):
    """(W, b) per layer; W row-major n_out x n_in, then b (rrf-core's order)."""
    out, off = [], 0
    for n_in, n_out in zip(SIZES, SIZES[1:]):
        W = w[off : off + n_in * n_out].reshape(n_out, n_in)
        off += n_in * n_out
        b = w[off : off + n_out]
        off += n_out
        out.append((W, b))
    assert off == len(w)
    return out


def forward(w, X):
    acts = [X]
    ls = layers(w)
    for i, (W, b) in enumerate(ls):
        z = acts[-1] @ W.T + b
        acts.append(np.tanh(z) if i < len(ls) - 1 else z)
    return acts


def residuals(w, X, Y):
    # Rows 3i + o, as rrf-train orders them.
    return (forward(w, X)[-1] - Y).ravel()


def jacobian(w, X, Y):
    """d(residual)/dw by back-propagation, one backward pass per output."""
    acts = forward(w, X)
    ls = layers(w)
    n, n_out = X.shape[0], SIZES[-1]
    J = np.zeros((n, n_out, len(w)))
    offsets = np.cumsum([0] + [(a + 1) * b for a, b in zip(SIZES, SIZES[1:])])
    last = len(ls) - 1
    for o in range(n_out):
        # Output layer: row o only.
        a_prev = acts[last]
        n_in_l, n_out_l = SIZES[last], SIZES[last + 1]
        off = offsets[last]
        J[:, o, off + o * n_in_l : off + (o + 1) * n_in_l] = a_prev
        J[:, o, off + n_in_l * n_out_l + o] = 1.0
        delta = ls[last][0][o][None, :] * (1.0 - a_prev**2)
        for l in range(last - 1, -1, -1):
            n_in_l, n_out_l = SIZES[l], SIZES[l + 1]
            off = offsets[l]
            a_in = acts[l]
            J[:, o, off : off + n_in_l * n_out_l] = (delta[:, :, None] * a_in[:, None, :]).reshape(n, -1)
            J[:, o, off + n_in_l * n_out_l : off + (n_in_l + 1) * n_out_l] = delta
            if l > 0:
                delta = (delta @ ls[l][0]) * (1.0 - a_in**2)
    return J.reshape(n * n_out, len(w))


def check_jacobian(w, X, Y):
    J = jacobian(w, X[:5], Y[:5])
    h = 1e-6
    worst = 0.0
    for c in range(0, len(w), 37):
        e = np.zeros_like(w)
        e[c] = h
        num = (residuals(w + e, X[:5], Y[:5]) - residuals(w - e, X[:5], Y[:5])) / (2 * h)
        worst = max(worst, np.max(np.abs(num - J[:, c])))
    assert worst < 1e-6, worst
    return worst


def main():
    folder = sys.argv[1] if len(sys.argv) > 1 else "out/train_curve"
    data = np.loadtxt(f"{folder}/problem.csv", delimiter=",")
    X, Y = np.ascontiguousarray(data[:, :15]), np.ascontiguousarray(data[:, 15:])
    w0 = np.loadtxt(f"{folder}/initial_weights.csv")
    print(f"numpy {np.__version__}, scipy {scipy.__version__}; {X.shape[0]} samples, {len(w0)} weights")
    print(f"Jacobian check against central differences: max error {check_jacobian(w0, X, Y):.1e}")

    t = time.perf_counter()
    jacobian(w0, X, Y)
    t_jac = time.perf_counter() - t
    t = time.perf_counter()
    residuals(w0, X, Y)
    t_res = time.perf_counter() - t

    max_nfev = int(sys.argv[2]) if len(sys.argv) > 2 else 6
    t = time.perf_counter()
    r = scipy.optimize.least_squares(
        residuals, w0, jac=jacobian, method="lm", args=(X, Y), max_nfev=max_nfev, xtol=1e-15, ftol=1e-15, gtol=1e-15
    )
    elapsed = time.perf_counter() - t
    per_iter = elapsed / r.njev
    print(f"scipy lm: {r.njev} iterations (Jacobians), {r.nfev} evaluations in {elapsed:.2f} s;"
          f" cost {2 * r.cost:.6e} (sum of squares)")
    print(f"  time per iteration {per_iter:.3f} s (of which analytic Jacobian in numpy {t_jac:.3f} s,"
          f" residuals {t_res:.4f} s; the rest is MINPACK's QR and lmpar)")

    with open(f"{folder}/speed.csv") as f:
        s = next(csv.DictReader(f))
    ours_parts = float(s["accumulate_s"]) + float(s["solve_s"])
    ours_wall = float(s["lm_iteration_s"])
    print(f"rrf-train ({s['threads']} threads): accumulation + solve {ours_parts:.3f} s,"
          f" measured LM wall time per iteration {ours_wall:.3f} s")
    print(f"speed-up per iteration: {per_iter / ours_parts:.1f}x (parts), {per_iter / ours_wall:.1f}x (wall)")


if __name__ == "__main__":
    main()
