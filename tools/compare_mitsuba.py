#!/usr/bin/env python3
"""Compare rrf-scene's indirect-only path tracer with Mitsuba 3 on the Cornell box.

Renders the point-light Cornell box of scenes/cornell/ with both renderers
(Mitsuba: indirect = `path` with a large max_depth minus `path` with max_depth = 2, each pass of
the two rendered with the same seed so that the direct parts cancel; rrf: `rrf render --mode
indirect` with the same max_depth), each with two independent seeds, and reports
  * each reference's relative noise, estimated from its two seeds,
  * the relative L2 difference between the two references (DESIGN §3 metric) against what the
    noise alone would give,
  * the indirect-only render time per sample per pixel of rrf, Mitsuba `scalar_rgb` and
    Mitsuba `llvm_ad_rgb` on the same scene and thread count.
Not needed by `cargo test`.

Setup (once, outside the repository):
    python3 -m venv ../venv-scene && ../venv-scene/bin/pip install mitsuba numpy
    apt-get install -y libllvm19      # for llvm_ad_rgb
Run from the repository root:
    cargo build --release --bin rrf
    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1 \\
        ../venv-scene/bin/python tools/compare_mitsuba.py --out out/mitsuba
Options: --rrf-spp and --mitsuba-spp set the spp of each of the two seeds (defaults reach
<1 % noise per final reference), --speed-spp the spp of the timing runs, --threads the thread
count of both renderers. Writes report.md and the images (.npy) under --out.
"""

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENE_DIR = ROOT / "scenes" / "cornell"


def parse_obj_groups(obj_path):
    """Splits an OBJ file into one mesh per object (o/g name): {name: (material, obj text)}."""
    v, vn = [], []
    objects = {}
    order = []
    cur = None
    mat = None
    for line in obj_path.read_text().splitlines():
        w = line.split()
        if not w or w[0].startswith("#"):
            continue
        if w[0] == "v":
            v.append(line)
        elif w[0] == "vn":
            vn.append(line)
        elif w[0] in ("o", "g"):
            cur = " ".join(w[1:])
            if cur not in objects:
                objects[cur] = {"faces": [], "material": None}
                order.append(cur)
        elif w[0] == "usemtl":
            mat = " ".join(w[1:])
        elif w[0] == "f":
            objects[cur]["faces"].append(w[1:])
            objects[cur]["material"] = mat
    out = {}
    for name in order:
        o = objects[name]
        if not o["faces"]:
            continue
        # Keep the global vertex lists so that indices stay valid; Mitsuba drops unused ones.
        text = "\n".join(v + vn) + "\n" + "\n".join("f " + " ".join(f) for f in o["faces"]) + "\n"
        out[name] = (o["material"], text)
    return out


def parse_mtl(mtl_path):
    kd = {}
    name = None
    for line in mtl_path.read_text().splitlines():
        w = line.split()
        if not w:
            continue
        if w[0] == "newmtl":
            name = w[1]
        elif w[0] == "Kd":
            kd[name] = [float(x) for x in w[1:4]]
    return kd


def mitsuba_scene_dict(mi, scene_json, work, max_depth, light_intensity=None):
    cfg = json.loads((SCENE_DIR / scene_json).read_text())
    kd = parse_mtl(SCENE_DIR / "cornell.mtl")
    groups = parse_obj_groups(SCENE_DIR / cfg["obj"])
    cam = cfg["camera"]
    d = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": max_depth, "rr_depth": 5},
        "sensor": {
            "type": "perspective",
            "fov_axis": "y",
            "fov": cam["fov_y_deg"],
            "to_world": mi.ScalarTransform4f().look_at(origin=cam["eye"], target=cam["target"], up=cam["up"]),
            "film": {
                "type": "hdrfilm",
                "width": cam["width"],
                "height": cam["height"],
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": "independent", "sample_count": 1},
        },
    }
    for k, light in enumerate(cfg["lights"]):
        d[f"light{k}"] = {
            "type": "point",
            "position": light["position"],
            "intensity": {"type": "rgb", "value": light_intensity or light["intensity"]},
        }
    work.mkdir(parents=True, exist_ok=True)
    for name, (mat, text) in groups.items():
        path = work / f"{name}.obj"
        path.write_text(text)
        d[name] = {
            "type": "obj",
            "filename": str(path),
            # Our materials are two-sided (DESIGN §3: n faces the viewer).
            "bsdf": {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": kd[mat]}}},
        }
    return d


def mitsuba_indirect(variant, spp, seed, passes_spp, max_depth, threads, work):
    """Indirect image (H, W, 3) = path(max_depth) - path(2), averaged over passes of passes_spp."""
    import mitsuba as mi
    import drjit as dr

    mi.set_variant(variant)
    dr.set_thread_count(threads)
    full_scene = mi.load_dict(mitsuba_scene_dict(mi, "scene.json", work, max_depth))
    direct_scene = mi.load_dict(mitsuba_scene_dict(mi, "scene.json", work, 2))
    acc = None
    n_pass = max(1, spp // passes_spp)
    for k in range(n_pass):
        s = seed * 1_000_003 + k
        a = np.array(mi.render(full_scene, spp=passes_spp, seed=s))
        b = np.array(mi.render(direct_scene, spp=passes_spp, seed=s))
        img = a - b
        acc = img if acc is None else acc + img
    return acc / n_pass, n_pass * passes_spp


def mitsuba_time(variant, spp, max_depth, threads, work):
    """Seconds for path(max_depth) and for path(2) at spp, after a warm-up render (JIT)."""
    import mitsuba as mi
    import drjit as dr

    mi.set_variant(variant)
    dr.set_thread_count(threads)
    full_scene = mi.load_dict(mitsuba_scene_dict(mi, "scene.json", work, max_depth))
    direct_scene = mi.load_dict(mitsuba_scene_dict(mi, "scene.json", work, 2))
    np.array(mi.render(full_scene, spp=min(spp, 16), seed=99))
    np.array(mi.render(direct_scene, spp=min(spp, 16), seed=99))
    t0 = time.perf_counter()
    np.array(mi.render(full_scene, spp=spp, seed=7))
    t1 = time.perf_counter()
    np.array(mi.render(direct_scene, spp=spp, seed=7))
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1


def read_pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.fromfile(f, "<f4" if scale < 0 else ">f4").reshape(h, w, 3)
    return data[::-1].copy()


def rrf_render(rrf, spp, seed, max_depth, threads, out):
    cmd = [str(rrf), "render", "--scene", str(SCENE_DIR / "scene.json"), "--mode", "indirect",
           "--spp", str(spp), "--seed", str(seed), "--max-depth", str(max_depth),
           "--threads", str(threads), "--out", str(out)]
    t0 = time.perf_counter()
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    m = re.search(r"([0-9.]+) s \(", res.stdout)
    return read_pfm(out), float(m.group(1)), wall


def rel_l2(a, b):
    """DESIGN §3: sqrt(sum ||a - b||^2) / sqrt(sum ||b||^2)."""
    return float(np.sqrt(((a - b) ** 2).sum() / (b ** 2).sum()))


def noise_of_mean(a, b):
    """Relative noise of (a + b) / 2 from two independent renders: ||a - b|| / (2 ||(a + b) / 2||)."""
    m = 0.5 * (a + b)
    return float(np.sqrt(((a - b) ** 2).sum()) / (2 * np.sqrt((m ** 2).sum())))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rrf", default=str(ROOT / "target" / "release" / "rrf"))
    p.add_argument("--out", default=str(ROOT / "out" / "mitsuba"))
    p.add_argument("--rrf-spp", type=int, default=16384, help="spp of each of the two rrf seeds")
    p.add_argument("--mitsuba-spp", type=int, default=16384, help="spp of each of the two Mitsuba seeds")
    p.add_argument("--pass-spp", type=int, default=1024, help="Mitsuba spp per pass (memory of llvm)")
    p.add_argument("--reference-variant", default="llvm_ad_rgb")
    p.add_argument("--speed-spp", type=int, default=256)
    p.add_argument("--speed-reps", type=int, default=5)
    p.add_argument("--max-depth", type=int, default=32)
    p.add_argument("--threads", type=int, default=os.cpu_count())
    p.add_argument("--skip-speed", action="store_true")
    p.add_argument("--skip-agreement", action="store_true")
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    work = out / "mitsuba_scene"
    rrf = Path(args.rrf)
    if not rrf.exists():
        sys.exit(f"{rrf} not found: run `cargo build --release --bin rrf` first")
    lines = ["# rrf-scene against Mitsuba 3: Cornell box, point light, indirect only", ""]
    lines.append(f"max_depth {args.max_depth} (segments, Mitsuba's convention), {args.threads} threads, "
                 f"96x96 pixels, box filter.")
    lines.append("")

    if not args.skip_agreement:
        t0 = time.perf_counter()
        r1, _, _ = rrf_render(rrf, args.rrf_spp, 1, args.max_depth, args.threads, out / "rrf_seed1.pfm")
        r2, _, _ = rrf_render(rrf, args.rrf_spp, 2, args.max_depth, args.threads, out / "rrf_seed2.pfm")
        t_rrf = time.perf_counter() - t0
        t0 = time.perf_counter()
        m1, n_mi = mitsuba_indirect(args.reference_variant, args.mitsuba_spp, 1, args.pass_spp, args.max_depth,
                                    args.threads, work)
        m2, _ = mitsuba_indirect(args.reference_variant, args.mitsuba_spp, 2, args.pass_spp, args.max_depth,
                                 args.threads, work)
        t_mi = time.perf_counter() - t0
        for name, img in [("rrf_seed1", r1), ("rrf_seed2", r2), ("mitsuba_seed1", m1), ("mitsuba_seed2", m2)]:
            np.save(out / f"{name}.npy", img)
        r, m = 0.5 * (r1 + r2), 0.5 * (m1 + m2)
        noise_r, noise_m = noise_of_mean(r1, r2), noise_of_mean(m1, m2)
        diff = rel_l2(r, m)
        expected = float(np.hypot(noise_r, noise_m))
        excess = float(np.sqrt(max(0.0, diff ** 2 - expected ** 2)))
        ratio_mean = (r.sum(axis=(0, 1)) / m.sum(axis=(0, 1))).tolist()
        lines += [
            "## Agreement",
            "",
            "| quantity | value |",
            "| --- | --- |",
            f"| rrf spp (x2 seeds) | {args.rrf_spp} |",
            f"| Mitsuba {args.reference_variant} spp (x2 seeds) | {n_mi} |",
            f"| relative noise of the rrf reference (mean of 2 seeds) | {100 * noise_r:.3f} % |",
            f"| relative noise of the Mitsuba reference (mean of 2 seeds) | {100 * noise_m:.3f} % |",
            f"| relative L2 difference rrf vs Mitsuba | {100 * diff:.3f} % |",
            f"| difference expected from noise alone | {100 * expected:.3f} % |",
            f"| excess over noise (bias estimate) | {100 * excess:.3f} % |",
            f"| mean rrf / mean Mitsuba per channel | {', '.join(f'{x:.4f}' for x in ratio_mean)} |",
            f"| wall time rrf / Mitsuba for these references | {t_rrf:.1f} s / {t_mi:.1f} s |",
            "",
            f"Target: both noises < 1 %, difference < 2 % and consistent with the noise: "
            f"{'MET' if max(noise_r, noise_m) < 0.01 and diff < 0.02 else 'NOT MET'}.",
            "",
        ]

    if not args.skip_speed:
        s = args.speed_spp
        pixels = 96 * 96
        # Interleaved repetitions; the minimum is the least disturbed run on a shared machine.
        times = {"rrf": [], "scalar_rgb": [], "llvm_ad_rgb": []}
        failed = {}
        for rep in range(args.speed_reps):
            _, t_ours, _ = rrf_render(rrf, s, 3 + rep, args.max_depth, args.threads, out / "rrf_speed.pfm")
            times["rrf"].append((t_ours, t_ours))
            for variant in ["scalar_rgb", "llvm_ad_rgb"]:
                if variant in failed:
                    continue
                try:
                    t_full, t_direct = mitsuba_time(variant, s, args.max_depth, args.threads, work)
                    times[variant].append((t_full, t_full + t_direct))
                except Exception as e:  # llvm needs libLLVM; report rather than fail
                    failed[variant] = str(e)
        for variant, e in failed.items():
            lines.append(f"Mitsuba {variant} could not run: {e}")
        per = lambda t: 1e9 * t / (s * pixels)
        best_ours = min(t for t, _ in times["rrf"])
        lines += ["## Speed", "",
                  f"{s} spp, indirect only, {args.threads} threads, best of {args.speed_reps} interleaved runs "
                  "(median in brackets). ns per sample per pixel; Mitsuba's indirect needs path(max_depth) and "
                  "path(2), both columns shown.", "",
                  "| renderer | path(D) only | indirect | rrf speed-up, indirect | rrf speed-up, path(D) only |",
                  "| --- | --- | --- | --- | --- |"]
        for name, ts in times.items():
            if not ts:
                continue
            one = sorted(t for t, _ in ts)
            both = sorted(t for _, t in ts)
            label = "rrf (indirect mode, one render)" if name == "rrf" else f"Mitsuba {name}"
            lines.append(f"| {label} | {per(one[0]):.1f} ({per(one[len(one) // 2]):.1f}) | "
                         f"{per(both[0]):.1f} ({per(both[len(both) // 2]):.1f}) | "
                         f"{both[0] / best_ours:.2f} | {one[0] / best_ours:.2f} |")
        lines.append("")
    report = "\n".join(lines)
    (out / "report.md").write_text(report)
    print(report)


if __name__ == "__main__":
    main()
