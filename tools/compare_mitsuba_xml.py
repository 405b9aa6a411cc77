#!/usr/bin/env python3
"""Compare `rrf render --scene FILE.xml --mode indirect` with Mitsuba 3 rendering the same XML file.

Where tools/compare_mitsuba.py rebuilds the Cornell box for Mitsuba from scene.json, this script
hands Mitsuba the very file rrf-scene reads (any Mitsuba 3 scene inside rrf-scene's subset, e.g.
scenes/breakfast-room/scene.xml), so that the camera conventions (pixel (0, 0) at the top left,
`fov_axis`, `to_world`) and the file's geometry and materials are tested as Mitsuba reads them.

Both renderers get one point light (--light, --intensity) and the file's camera at --width x
--height (same aspect as the file's film: the field of view along x is Mitsuba's `x_fov` of the
loaded sensor), a box pixel filter, max_depth segments. Mitsuba's indirect image is
`path(max_depth) - path(2)` with the same seed per pass, so that the direct parts cancel. Each
renderer renders with two independent seeds; the report gives each mean's relative noise (from
its two seeds), the relative L2 difference of the two means (DESIGN §3 metric), what the noise
alone would give, and the ratio of the images' means per channel. Not needed by `cargo test`.

Setup (once, outside the repository):
    python3 -m venv ../venv-scene && ../venv-scene/bin/pip install mitsuba numpy
Run from the repository root:
    cargo build --release --bin rrf
    ../venv-scene/bin/python tools/compare_mitsuba_xml.py --scene scenes/breakfast-room/scene.xml \\
        --light 1.0,3.5,2.0 --intensity 50,50,50 --width 160 --height 120 --spp 4096 --out out/mitsuba-room
At 160x120, Mitsuba's noise needs more paths than rrf's for a bound <= 2 %: add
        --variant llvm_ad_rgb --mitsuba-spp 16384 --libllvm ../llvm19/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1
(LLVM 19 unpacked as tools/scene_speed_mitsuba.py describes).
Writes report.md and the four images (.npy) under --out.
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# The image helpers of the Cornell-box comparison, beside this script.
from compare_mitsuba import noise_of_mean, read_pfm, rel_l2

ROOT = Path(__file__).resolve().parent.parent


def wrapper(scene, light, intensity, max_depth, rr_depth=5):
    """A scene that includes `scene` and adds the point light and the `path` integrator."""
    return f"""<scene version="3.0.0">
    <include filename="{scene}"/>
    <emitter type="point">
        <point name="position" x="{light[0]}" y="{light[1]}" z="{light[2]}"/>
        <rgb name="intensity" value="{intensity[0]}, {intensity[1]}, {intensity[2]}"/>
    </emitter>
    <integrator type="path">
        <integer name="max_depth" value="{max_depth}"/>
        <integer name="rr_depth" value="{rr_depth}"/>
    </integrator>
</scene>
"""


def film_sensor(mi, scene, width, height):
    """The scene's camera at width x height with a box filter (the field of view along x kept)."""
    original = scene.sensors()[0]
    x_fov = float(np.ravel(mi.traverse(original)["x_fov"])[0])
    to_world = original.world_transform()
    if not mi.variant().startswith("scalar"):
        # A JIT variant's transform is an array of one; load_dict wants a scalar one.
        to_world = mi.ScalarTransform4f(np.array(to_world.matrix).reshape(4, 4))
    return mi.load_dict({
        "type": "perspective",
        "fov": x_fov,
        "fov_axis": "x",
        "to_world": to_world,
        "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "box"}},
    })


def mitsuba_indirect(args, seed, work):
    """Mitsuba's indirect image (H, W, 3) at args.mitsuba_spp, in passes of args.pass_spp."""
    import drjit as dr
    import mitsuba as mi

    mi.set_variant(args.variant)
    dr.set_thread_count(args.threads)
    light, intensity = parse3(args.light), parse3(args.intensity)
    # The included file's meshes are named relative to it.
    mi.file_resolver().prepend(str(Path(args.scene).resolve().parent))
    scenes = []
    for depth in (args.max_depth, 2):
        path = work / f"wrapper_{depth}.xml"
        path.write_text(wrapper(Path(args.scene).resolve(), light, intensity, depth))
        scenes.append(mi.load_file(str(path)))
    sensor = film_sensor(mi, scenes[0], args.width, args.height)
    acc, n_pass = None, max(1, args.mitsuba_spp // args.pass_spp)
    for k in range(n_pass):
        s = seed * 1_000_003 + k
        a = np.array(mi.render(scenes[0], sensor=sensor, spp=args.pass_spp, seed=s))
        b = np.array(mi.render(scenes[1], sensor=sensor, spp=args.pass_spp, seed=s))
        acc = (a - b) if acc is None else acc + (a - b)
    return acc[:, :, :3] / n_pass


def rrf_indirect(args, seed, out):
    cmd = [args.rrf, "render", "--scene", args.scene, "--mode", "indirect", "--light", args.light,
           "--intensity", args.intensity, "--width", str(args.width), "--height", str(args.height),
           "--spp", str(args.spp), "--seed", str(seed), "--max-depth", str(args.max_depth),
           "--threads", str(args.threads), "--filter", "box", "--out", str(out)]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return read_pfm(out)


def parse3(s):
    v = [float(x) for x in re.split(r"[, ]+", s.strip())]
    if len(v) != 3:
        sys.exit(f"expected three numbers, got {s!r}")
    return v


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scene", required=True)
    p.add_argument("--light", required=True, help="x,y,z of the point light")
    p.add_argument("--intensity", default="1,1,1")
    p.add_argument("--width", type=int, default=160)
    p.add_argument("--height", type=int, default=120)
    p.add_argument("--spp", type=int, default=4096, help="spp of each of the two seeds, both renderers")
    p.add_argument("--mitsuba-spp", type=int, help="Mitsuba's spp per seed, if not --spp (its noise per path is higher)")
    p.add_argument("--libllvm", default=os.environ.get("DRJIT_LIBLLVM_PATH"),
                   help="libLLVM for llvm_ad_rgb (sets DRJIT_LIBLLVM_PATH; Dr.Jit 1.5 needs LLVM 19, not Debian 12's 15)")
    p.add_argument("--pass-spp", type=int, default=256, help="Mitsuba spp per pass")
    p.add_argument("--max-depth", type=int, default=32)
    p.add_argument("--variant", default="scalar_rgb")
    p.add_argument("--threads", type=int, default=os.cpu_count())
    p.add_argument("--rrf", default=str(ROOT / "target" / "release" / "rrf"))
    p.add_argument("--out", default=str(ROOT / "out" / "mitsuba-xml"))
    args = p.parse_args()
    args.mitsuba_spp = args.mitsuba_spp or args.spp
    if args.libllvm:
        os.environ["DRJIT_LIBLLVM_PATH"] = args.libllvm
    if not Path(args.rrf).exists():
        sys.exit(f"{args.rrf} not found: run `cargo build --release --bin rrf` first")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    r1, r2 = (rrf_indirect(args, s, out / f"rrf_seed{s}.pfm") for s in (1, 2))
    t_rrf = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as work:
        t0 = time.perf_counter()
        m1, m2 = (mitsuba_indirect(args, s, Path(work)) for s in (1, 2))
        t_mi = time.perf_counter() - t0
    for name, img in [("rrf_seed1", r1), ("rrf_seed2", r2), ("mitsuba_seed1", m1), ("mitsuba_seed2", m2)]:
        np.save(out / f"{name}.npy", img)
    r, m = 0.5 * (r1 + r2), 0.5 * (m1 + m2)
    noise_r, noise_m = noise_of_mean(r1, r2), noise_of_mean(m1, m2)
    diff = rel_l2(r, m)
    expected = float(np.hypot(noise_r, noise_m))
    ratio = (r.sum(axis=(0, 1)) / m.sum(axis=(0, 1))).tolist()
    # Left/right and top/bottom halves: a mirrored or flipped camera shows here first.
    halves = []
    for axis, names in ((1, ("left", "right")), (0, ("top", "bottom"))):
        for k, name in enumerate(names):
            sl = [slice(None)] * 2
            n = r.shape[axis] // 2
            sl[axis] = slice(0, n) if k == 0 else slice(n, None)
            halves.append(f"{name} {rel_l2(r[tuple(sl)], m[tuple(sl)]) * 100:.2f} %")
    lines = [
        f"# rrf-scene against Mitsuba 3 on {args.scene}: indirect light of one point light",
        "",
        f"Light {args.light}, intensity {args.intensity}; {args.width}x{args.height}, box filter, max_depth "
        f"{args.max_depth}, {args.threads} threads, Mitsuba {args.variant}.",
        "",
        "| quantity | value |",
        "| --- | --- |",
        f"| spp per seed (x2 seeds), rrf / Mitsuba | {args.spp} / {args.mitsuba_spp} |",
        f"| relative noise of the rrf mean | {100 * noise_r:.3f} % |",
        f"| relative noise of the Mitsuba mean | {100 * noise_m:.3f} % |",
        f"| relative L2 difference rrf vs Mitsuba | {100 * diff:.3f} % |",
        f"| difference the noise alone gives | {100 * expected:.3f} % |",
        f"| the same by image half | {', '.join(halves)} |",
        f"| mean rrf / mean Mitsuba per channel | {', '.join(f'{x:.4f}' for x in ratio)} |",
        f"| wall time rrf / Mitsuba | {t_rrf:.1f} s / {t_mi:.1f} s |",
        "",
        f"Agreement within the noise (difference <= 1.5 x the noise bound, bound <= 2 %): "
        f"{'MET' if diff <= 1.5 * expected and expected <= 0.02 else 'NOT MET'}.",
        "",
        f"command: {' '.join(sys.argv)}",
    ]
    report = "\n".join(lines)
    (out / "report.md").write_text(report + "\n")
    print(report)


if __name__ == "__main__":
    main()
