#!/usr/bin/env python3
"""Time rrf-scene and Mitsuba 3 (`scalar_rgb`, `llvm_ad_rgb`) on the same scene file, in one run.

For each thread count of --threads, both renderers load the file (parsing plus acceleration
structure: rrf's `SceneFile::load` with its SAH BVH; Mitsuba's `load_file`, Embree in its CPU
variants) and path trace it with full light (direct + indirect) through the file's camera at
--width x --height, --spp, a box filter and one point light (--light, --intensity): rrf with
`rrf_scene::PathTracer`, Mitsuba with its `path` integrator. Mitsuba gets the file through the
including wrapper of tools/compare_mitsuba_xml.py (the point light and the integrator added).

Depths are equal by construction: both count path segments (the camera ray is segment 1,
max_depth 2 is direct light only; rrf-scene's PathTracer documents it), and both start Russian
roulette once the path has --rr-depth vertices (Mitsuba's `vertex.depth >= rr_depth` after the
depth-th bounce is sampled; rrf's `depth >= rr_depth` with depth = segments so far, the same
count). They differ in the survival probability: Mitsuba's is min(max throughput, 0.95), rrf's
min(max throughput, 1), so Mitsuba's paths are a little shorter on average (this favours Mitsuba).

rrf is timed by rrf-scene's `scene_speed` example (it also reports the BVH build alone and ray
throughput); each Mitsuba variant and thread count runs in a fresh Python process. Each render
is repeated --reps times (after one untimed warm-up render for `llvm_ad_rgb`, whose first render
compiles its kernel; that first time is reported too); the table gives the best wall time, in the next
row the median, then the best CPU seconds of the process (all threads, user and system: on a machine
shared with other jobs, wall time also counts the time the others take, CPU time much less). The image means are printed as a check that the renderers render the same thing.
Not needed by `cargo test`.

`llvm_ad_rgb` needs a libLLVM that Dr.Jit 1.5 can use: with Debian 12's LLVM 15 its kernels fail to
compile ("Cannot select: fminimum"); LLVM 19 works, e.g. unpacked without installing:
    (cd .. && apt-get download libllvm19 && dpkg -x libllvm19_*.deb llvm19)
and passed with --libllvm ../llvm19/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1 (or DRJIT_LIBLLVM_PATH).
A variant that cannot run is reported as such in the table.

Run from the repository root (Mitsuba in a venv outside it, see tools/compare_mitsuba_xml.py):
    cargo build --release -p rrf-scene --example scene_speed
    ../venv-scene/bin/python tools/scene_speed_mitsuba.py --out out/scene-speed \\
        --libllvm ../llvm19/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1
Writes report.md and results.json under --out.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# The wrapper and the camera of the XML comparison, beside this script.
from compare_mitsuba_xml import film_sensor, parse3, wrapper

ROOT = Path(__file__).resolve().parent.parent
VARIANTS = ["scalar_rgb", "llvm_ad_rgb"]


def worker(args):
    """One Mitsuba variant at one thread count: prints a JSON line of its timings."""
    import drjit as dr
    import mitsuba as mi

    mi.set_variant(args.variant)
    dr.set_thread_count(args.worker_threads)
    scene_path = Path(args.scene).resolve()
    mi.file_resolver().prepend(str(scene_path.parent))
    with tempfile.TemporaryDirectory() as work:
        path = Path(work) / "wrapper.xml"
        path.write_text(wrapper(scene_path, parse3(args.light), parse3(args.intensity), args.max_depth, args.rr_depth))
        t0, c0 = time.perf_counter(), time.process_time()
        scene = mi.load_file(str(path))
        load, load_cpu = time.perf_counter() - t0, time.process_time() - c0
    sensor = film_sensor(mi, scene, args.width, args.height)
    first = None
    if args.variant.startswith("llvm") or args.variant.startswith("cuda"):
        t0 = time.perf_counter()
        np.array(mi.render(scene, sensor=sensor, spp=args.spp, seed=1000))
        first = time.perf_counter() - t0
    times, cpu, mean = [], [], None
    for rep in range(args.reps):
        t0, c0 = time.perf_counter(), time.process_time()
        img = np.array(mi.render(scene, sensor=sensor, spp=args.spp, seed=rep + 1))
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        mean = float(img[:, :, :3].mean())
    print(json.dumps({"variant": args.variant, "threads": args.worker_threads, "load_seconds": load,
                      "load_cpu_seconds": load_cpu,
                      "first_render_seconds": first, "render_seconds": times, "render_cpu_seconds": cpu, "mean": mean,
                      "version": mi.__version__}))


def run_mitsuba(args, variant, threads):
    cmd = [sys.executable, __file__, "--worker", "--variant", variant, "--worker-threads", str(threads),
           "--scene", args.scene, "--light", args.light, "--intensity", args.intensity,
           "--width", str(args.width), "--height", str(args.height), "--spp", str(args.spp),
           "--max-depth", str(args.max_depth), "--rr-depth", str(args.rr_depth), "--reps", str(args.reps)]
    env = dict(os.environ)
    if args.libllvm:
        env["DRJIT_LIBLLVM_PATH"] = args.libllvm
    res = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if res.returncode != 0 or not res.stdout.strip():
        err = [line for line in res.stderr.splitlines() if line.strip() and not line.strip().startswith("0x")]
        tail = " / ".join(err[-2:]) or f"exit status {res.returncode}"
        return {"variant": variant, "threads": threads, "error": tail}
    return json.loads(res.stdout.strip().splitlines()[-1])


def run_rrf(args, out):
    json_path = out / "rrf.json"
    cmd = [args.rrf, "--scene", args.scene, "--threads", args.threads, "--light", args.light,
           "--intensity", args.intensity, "--width", str(args.width), "--height", str(args.height),
           "--spp", str(args.spp), "--max-depth", str(args.max_depth), "--rr-depth", str(args.rr_depth),
           "--render-reps", str(args.reps), "--json", str(json_path)]
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    (out / "rrf.txt").write_text(res.stdout)
    return json.loads(json_path.read_text()), res.stdout


def best_median(ts):
    return min(ts), statistics.median(ts)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scene", default="scenes/breakfast-room/scene.xml")
    p.add_argument("--light", default="1.0,3.5,2.0", help="x,y,z of the point light")
    p.add_argument("--intensity", default="50,50,50")
    p.add_argument("--width", type=int, default=160)
    p.add_argument("--height", type=int, default=120)
    p.add_argument("--spp", type=int, default=64)
    p.add_argument("--max-depth", type=int, default=32)
    p.add_argument("--rr-depth", type=int, default=5)
    p.add_argument("--threads", default=f"1,{os.cpu_count()}", help="thread counts, both renderers")
    p.add_argument("--reps", type=int, default=3, help="timed renders per renderer and thread count")
    p.add_argument("--variants", default=",".join(VARIANTS))
    p.add_argument("--rrf", default=str(ROOT / "target" / "release" / "examples" / "scene_speed"))
    p.add_argument("--libllvm", default=os.environ.get("DRJIT_LIBLLVM_PATH"),
                   help="libLLVM (15 or newer, one whose code generator Dr.Jit's kernels suit) for llvm_ad_rgb")
    p.add_argument("--out", default=str(ROOT / "out" / "scene-speed"))
    p.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--variant", help=argparse.SUPPRESS)
    p.add_argument("--worker-threads", type=int, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.worker:
        worker(args)
        return
    if not Path(args.rrf).exists():
        sys.exit(f"{args.rrf} not found: run `cargo build --release -p rrf-scene --example scene_speed` first")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    thread_counts = [int(t) for t in args.threads.split(",")]
    variants = args.variants.split(",")

    rrf, rrf_text = run_rrf(args, out)
    mitsuba = {(v, t): run_mitsuba(args, v, t) for t in thread_counts for v in variants}
    samples = args.width * args.height * args.spp

    lines = [
        f"# rrf-scene against Mitsuba 3 on {args.scene}: scene load and path tracing",
        "",
        f"CPU: {rrf['cpu']}; instruction sets available: {', '.join(rrf['isa_available'])}; "
        f"rrf built for: {', '.join(rrf['isa_compiled'])}.",
        f"{rrf['triangles']} triangles ({rrf['degenerate']} degenerate dropped by rrf), "
        f"rrf BVH {rrf['bvh_nodes']} nodes.",
        f"Full light, {args.width}x{args.height}, {args.spp} spp ({samples} samples), box filter, max_depth "
        f"{args.max_depth}, rr_depth {args.rr_depth}, point light {args.light} of intensity {args.intensity}. "
        f"Renders: best of {args.reps}, the median in the next row, then CPU seconds of the process; speed-up = Mitsuba time / rrf time.",
        "",
    ]
    for variant in variants:
        errors = [m["error"] for (v, _), m in mitsuba.items() if v == variant and "error" in m]
        if errors:
            lines.append(f"Mitsuba {variant} could not run: {errors[0]}")
    version = next((m["version"] for m in mitsuba.values() if "version" in m), "?")
    lines += [f"Mitsuba {version}.", "",
              "| quantity | threads | rrf | " + " | ".join(f"Mitsuba `{v}`" for v in variants) + " | "
              + " | ".join(f"rrf speed-up vs `{v}`" for v in variants) + " |",
              "| --- | ---: | ---: |" + " ---: |" * (2 * len(variants))]

    def row(name, t, ours, theirs):
        cells = [f"{x:.3f} s" if x is not None else "n/a" for x in theirs]
        ratios = [f"{x / ours:.2f}" if x is not None else "n/a" for x in theirs]
        lines.append(f"| {name} | {t} | {ours:.3f} s | " + " | ".join(cells) + " | " + " | ".join(ratios) + " |")

    builds = {b["threads"]: b["seconds"] for b in rrf["bvh_build"]}
    clocks = {b["threads"]: b.get("clock", "wall time") for b in rrf["bvh_build"]}
    renders = {r["threads"]: r for r in rrf["render"]["runs"]}
    for t in thread_counts:
        ms = [mitsuba[(v, t)] for v in variants]
        # rrf loads once, on all threads; its BVH build alone is timed per thread count.
        if t == max(thread_counts):
            row("scene load (parse + acceleration structure)", t, rrf["load_seconds"],
                [m.get("load_seconds") for m in ms])
        lines.append(f"| rrf BVH build alone (median of builds, {clocks[t]}) | {t} | {builds[t]:.3f} s |"
                     + " |" * (2 * len(variants)))
        ours, ours_med = best_median(renders[t]["seconds"])
        theirs = [best_median(m["render_seconds"]) if "render_seconds" in m else (None, None) for m in ms]
        row("path-traced render", t, ours, [b for b, _ in theirs])
        lines.append(f"| (median) | {t} | {ours_med:.3f} s | "
                     + " | ".join(f"{m:.3f} s" if m is not None else "n/a" for _, m in theirs) + " | "
                     + " | ".join(f"{m / ours_med:.2f}" if m is not None else "n/a" for _, m in theirs) + " |")
        ours_cpu = min(renders[t].get("process_cpu_seconds") or [float("nan")])
        theirs_cpu = [min(m["render_cpu_seconds"]) if "render_cpu_seconds" in m else None for m in ms]
        row("render, CPU seconds of all threads (best)", t, ours_cpu, theirs_cpu)
        lines.append(f"| M samples/s | {t} | {samples / ours / 1e6:.3f} | "
                     + " | ".join(f"{samples / b / 1e6:.3f}" if b is not None else "n/a" for b, _ in theirs)
                     + " |" + " |" * len(variants))
        firsts = [m.get("first_render_seconds") for m in ms]
        if any(f is not None for f in firsts):
            lines.append(f"| first render (with kernel compilation) | {t} | | "
                         + " | ".join(f"{f:.3f} s" if f is not None else "" for f in firsts)
                         + " |" + " |" * len(variants))
        means = [m.get("mean") for m in ms]
        lines.append(f"| image mean (check) | {t} | {renders[t]['mean']:.5f} | "
                     + " | ".join(f"{x:.5f}" if x is not None else "n/a" for x in means) + " |" + " |" * len(variants))
    lines += ["", "rrf ray throughput (scene_speed):", "", *[l for l in rrf_text.splitlines() if l.startswith("|")],
              "", f"command: {' '.join(sys.argv)}"]
    report = "\n".join(lines)
    (out / "report.md").write_text(report + "\n")
    (out / "results.json").write_text(json.dumps({"rrf": rrf, "mitsuba": list(mitsuba.values())}, indent=2))
    print(report)


if __name__ == "__main__":
    main()
