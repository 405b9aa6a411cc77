"""The Moré–Garbow–Hillstrom runs with rrf-train and with scipy's MINPACK, in one run.

Runs the `mgh` example (rrf-train's default solver) and then
scipy.optimize.least_squares(method="lm") (MINPACK lmder, exact Jacobian,
ftol = xtol = gtol = 1e-15, at most 5000 evaluations: the protocol of
rrf-train/tests/data/mgh/README.md) on exactly the same residuals and
Jacobians, which `mgh --serve` computes, so that nothing is transcribed twice.
Both are graded by the example's own criterion (`solved`: F within 4 correct
digits of F*, or F <= 1e-4 where F* = 0). Prints one line per run and the two
counts; `--method trf` runs scipy's trust-region reflective method instead.

How to run (never needed by `cargo test`):

    python3 -m venv ../venv-np
    ../venv-np/bin/pip install numpy scipy
    cargo build --release -p rrf-train --example mgh
    ../venv-np/bin/python tools/train/mgh_scipy.py [target/release/examples/mgh] [--method lm|trf]
"""

import re
import subprocess
import sys
import warnings

import numpy as np
import scipy
import scipy.optimize


class Server:
    """The `mgh --serve` process: residuals, Jacobians, starts and grades."""

    def __init__(self, exe):
        self.p = subprocess.Popen([exe, "--serve"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def ask(self, line):
        self.p.stdin.write(line + "\n")
        self.p.stdin.flush()
        reply = self.p.stdout.readline().strip()
        if reply.startswith("error"):
            raise RuntimeError(f"{line!r}: {reply}")
        return reply

    def problems(self):
        self.p.stdin.write("list\n")
        self.p.stdin.flush()
        rows = []
        while (line := self.p.stdout.readline().strip()) != "end":
            i, number, n, m, name = line.split(" ", 4)
            rows.append((int(i), int(number), int(n), int(m), name))
        return rows

    def vector(self, line):
        return np.array([float(v) for v in self.ask(line).split()])


def fmt(x):
    return " ".join(repr(float(v)) for v in x)


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    method = "lm"
    if "--method" in sys.argv:
        method = sys.argv[sys.argv.index("--method") + 1]
        args = [a for a in args if a != method]
    exe = args[0] if args else "target/release/examples/mgh"

    rrf = subprocess.run([exe], capture_output=True, text=True, check=True).stdout.splitlines()
    row = re.compile(r"^\s*(\d+) (.+?)\s+(\d+)\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(yes|no)\s+(\d+)\s+(\d+)\s+(.*)$")
    rrf_rows = [m.groups() for m in map(row.match, rrf) if m]
    rrf_summary = rrf[-1]

    server = Server(exe)
    solved = runs = 0
    print(f"scipy {scipy.__version__}, numpy {np.__version__}, method={method}")
    print(f"{'#':>2} {'name':<28} {'n':>2} {'m':>2} {'factor':>6} {'F scipy':>13} {'solved':>6} {'nfev':>5}  | rrf-train")
    k = 0
    for i, number, n, m, name in server.problems():
        for factor in (1.0, 10.0, 100.0):
            x0 = server.vector(f"start {i} {factor!r}")
            fun = lambda x, i=i: server.vector(f"f {i} {fmt(x)}")
            jac = lambda x, i=i, n=n: server.vector(f"j {i} {fmt(x)}").reshape(-1, n)
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("ignore")
                try:
                    r = scipy.optimize.least_squares(
                        fun, x0, jac=jac, method=method, ftol=1e-15, xtol=1e-15, gtol=1e-15, max_nfev=5000
                    )
                    f, nfev = float(2.0 * r.cost), r.nfev
                except (ValueError, np.linalg.LinAlgError) as e:
                    f, nfev = float("nan"), 0
                    print(f"   scipy failed: {e}")
            ok = f == f and server.ask(f"solved {i} {f!r}") == "1"
            solved += ok
            runs += 1
            theirs = f"F {rrf_rows[k][5]} {rrf_rows[k][7]}" if k < len(rrf_rows) else ""
            k += 1
            print(f"{number:>2} {name:<28} {n:>2} {m:>2} {factor:>6g} {f:>13.6e} {'yes' if ok else 'no':>6} {nfev:>5}  | {theirs}")
    print(f"scipy {method}: solved {solved} of {runs}")
    print(f"rrf-train:   {rrf_summary}")


if __name__ == "__main__":
    main()
