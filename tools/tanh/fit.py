"""Fits rrf-core's fast tanh: tanh(x) ~ x P(x^2) / Q(x^2) on [-X, X].

P has degree m-1 and Q degree n-1 in t = x^2, both with constant term 1
(so tiny x give x exactly, with no separate branch), and the value at the
clamp point X is held within the same error of 1 (the clamp returns it for
every |x| > X). The coefficients minimise the largest absolute error on a
dense grid of [0, X] by the differential-correction method (Cheney and Loeb,
"Two new algorithms for rational approximation", Numer. Math. 3, 1961):
each step solves the linear programme

    min z  s.t.  |f(x_i) Q(x_i) - x_i P(x_i)| <= z Q_prev(x_i)

with scipy's HiGHS, which converges to the minimax rational.

How to run (never needed by `cargo test`):

    python3 -m venv ../venv-train
    ../venv-train/bin/pip install numpy scipy
    ../venv-train/bin/python tools/tanh/fit.py            # rrf-core's fit: m=5, n=4, X=8
    ../venv-train/bin/python tools/tanh/fit.py 7 4 8 9    # other degrees / clamp points

It prints the f64 minimax error (before rounding to f32) and the
coefficients, lowest degree first; `rrf-core/src/tanh.rs` holds them
highest first, rounded to f32. The error of the f32 evaluation over every
f32 input is measured by `cargo test -p rrf-core --test tanh_exhaustive`
(5.65e-7 with separate multiply-adds, 5.17e-7 fused, for m=5, n=4, X=8).

Measured with this script at X=8 (f64 error, before rounding to f32):
[13/6] (m=7, n=4) 1.32e-7, [11/6] (m=6, n=4) 1.39e-7, [9/6] (m=5, n=4)
2.35e-7, [7/6] (m=4, n=4) 2.71e-6, [9/4] (m=5, n=3) 1.00e-5. The clamp
alone costs (1 - tanh 8)/2 = 1.1e-7, and f32 rounding of the evaluation
adds about 3e-7 whatever the degree, so [9/6] is the smallest rational
whose f32 error stays of the order of the [13/6]'s (measured over all f32:
Eigen's [13/6] 4.1e-7, this [9/6] 5.6e-7) with two multiply-adds fewer.
"""

import sys

import numpy as np
from scipy.optimize import linprog


def fit(m, n, X, N=6000, iters=12):
    x = np.unique(np.concatenate([np.linspace(0, X, N), X * np.sin(np.linspace(0, np.pi / 2, N)) ** 2]))
    f = np.tanh(x)
    # The clamp point also carries the target 1: past X the clamped rational
    # returns its value at X, so it must be close to both tanh(X) and 1.
    x = np.append(x, X)
    f = np.append(f, 1.0)
    t = x * x
    A = np.stack([x * t**k for k in range(1, m)], 1)
    B = np.stack([t**k for k in range(1, n)], 1)
    q_prev = np.ones_like(x)
    best = None
    for _ in range(iters):
        nv = (m - 1) + (n - 1) + 1
        g1 = np.hstack([-A, f[:, None] * B, -q_prev[:, None]])
        g2 = np.hstack([A, -f[:, None] * B, -q_prev[:, None]])
        c = np.zeros(nv)
        c[-1] = 1
        res = linprog(
            c,
            A_ub=np.vstack([g1, g2]),
            b_ub=np.concatenate([x - f, f - x]),
            bounds=[(None, None)] * (nv - 1) + [(0, None)],
            method="highs",
        )
        if res.x is None:
            break
        p = np.concatenate([[1.0], res.x[: m - 1]])
        q = np.concatenate([[1.0], res.x[m - 1 : m + n - 2]])
        Q = np.polyval(q[::-1], t)
        P = np.polyval(p[::-1], t)
        err = np.max(np.abs(x * P / Q - f))
        if best is None or err < best[0]:
            best = (err, p.copy(), q.copy())
        q_prev = Q
    return best


def main():
    args = sys.argv[1:]
    m, n = (int(args[0]), int(args[1])) if len(args) >= 2 else (5, 4)
    points = [float(a) for a in args[2:]] or [8.0]
    for X in points:
        err, p, q = fit(m, n, X)
        print(f"m={m} n={n} X={X}: max |error| {err:.3e}")
        print("  P (t^0 ..):", [float(v) for v in p])
        print("  Q (t^0 ..):", [float(v) for v in q])


if __name__ == "__main__":
    main()
