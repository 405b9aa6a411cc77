#!/usr/bin/env python3
"""Check the texture conventions rrf-scene documents (rrf-scene/src/texture.rs) against Mitsuba 3.

rrf-scene's tests pin its lookups to the convention written in texture.rs; this script checks that
the convention is Mitsuba's own: for `obj` (with `vt`, v flipped by `flip_tex_coords`), `ply` (u, v
not flipped) and `rectangle` shapes carrying a `bitmap` reflectance (an 8-bit sRGB PNG), every
`filter_type`, every `wrap_mode`, and a `to_uv` transform, it asks Mitsuba for the surface's texture
coordinates and reflectance (`eval_diffuse_reflectance`) at random points and compares them with
the documented model: uv (0, 0) at the image's top left, texel centres at (i + 1/2)/W, bilinear
weights around (uW - 1/2, vH - 1/2), sRGB decoded on loading. Prints the largest differences;
exits 1 if any exceeds 1e-5. Not needed by `cargo test`.

    ../venv-scene/bin/python tools/check_bitmap_mitsuba.py
"""

import os
import sys
import tempfile

import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")


def srgb_to_linear(c):
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def model(tex, uv, wrap, filt):
    """The lookup as rrf-scene's texture.rs documents it."""
    h, w, _ = tex.shape

    def wrap_index(k, n):
        if wrap == "repeat":
            return k % n
        if wrap == "clamp":
            return min(max(k, 0), n - 1)
        m = k % (2 * n)
        return m if m < n else 2 * n - 1 - m

    def texel(i, j):
        return tex[wrap_index(j, h), wrap_index(i, w)]

    u, v = uv
    if filt == "nearest":
        return texel(int(np.floor(u * w)), int(np.floor(v * h)))
    x, y = u * w - 0.5, v * h - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = x - x0, y - y0
    i, j = int(x0), int(y0)
    top = texel(i, j) * (1 - fx) + texel(i + 1, j) * fx
    bottom = texel(i, j + 1) * (1 - fx) + texel(i + 1, j + 1) * fx
    return top * (1 - fy) + bottom * fy


def main():
    work = tempfile.mkdtemp(prefix="rrf-bitmap-")
    rng = np.random.default_rng(7)
    img = rng.integers(0, 256, size=(5, 7, 3), dtype=np.uint8)
    png = os.path.join(work, "t.png")
    mi.Bitmap(img).write(png)
    tex = srgb_to_linear(img.astype(np.float64) / 255.0)
    # A unit square in z = 0 whose texture coordinates run over [-0.7, 1.8] x [-0.4, 2.1].
    with open(os.path.join(work, "q.obj"), "w") as f:
        f.write("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n")
        f.write("vt -0.7 -0.4\nvt 1.8 -0.4\nvt 1.8 2.1\nvt -0.7 2.1\nvn 0 0 1\n")
        f.write("f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n")
    with open(os.path.join(work, "q.ply"), "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n")
        f.write("property float u\nproperty float v\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n")
        f.write("0 0 0 -0.7 -0.4\n1 0 0 1.8 -0.4\n1 1 0 1.8 2.1\n0 1 0 -0.7 2.1\n3 0 1 2\n3 0 2 3\n")
    to_uv = mi.ScalarTransform4f().translate([0.1, 0.2, 0]) @ mi.ScalarTransform4f().scale([2, 3, 1])
    worst = 0.0
    for shape in ["obj", "ply", "rectangle"]:
        for wrap in ["repeat", "mirror", "clamp"]:
            for filt in ["bilinear", "nearest"]:
                for use_to_uv in [False, True]:
                    bitmap = {"type": "bitmap", "filename": png, "wrap_mode": wrap, "filter_type": filt}
                    if use_to_uv:
                        bitmap["to_uv"] = to_uv
                    sh = {"type": shape, "bsdf": {"type": "diffuse", "reflectance": bitmap}}
                    if shape != "rectangle":
                        sh["filename"] = os.path.join(work, f"q.{shape}")
                    scene = mi.load_dict({"type": "scene", "s": sh})
                    uv_err = refl_err = 0.0
                    for _ in range(300):
                        px, py = rng.random(2)
                        ox, oy = (2 * px - 1, 2 * py - 1) if shape == "rectangle" else (px, py)
                        si = scene.ray_intersect(mi.Ray3f(mi.Point3f(ox, oy, 1), mi.Vector3f(0, 0, -1)))
                        # The documented coordinates of each shape.
                        if shape == "rectangle":
                            uv = np.array([px, py])
                        else:
                            u, v = -0.7 + 2.5 * px, -0.4 + 2.5 * py
                            uv = np.array([u, 1 - v if shape == "obj" else v])
                        uv_err = max(uv_err, np.abs(np.array(si.uv) - uv).max())
                        if use_to_uv:
                            uv = np.array([2 * uv[0] + 0.1, 3 * uv[1] + 0.2])
                        got = np.array(si.bsdf().eval_diffuse_reflectance(si))
                        refl_err = max(refl_err, np.abs(got - model(tex, uv, wrap, filt)).max())
                    worst = max(worst, uv_err, refl_err)
                    print(f"{shape:9} {wrap:6} {filt:8} to_uv={use_to_uv!s:5}  max |uv diff| {uv_err:.2e}  "
                          f"max |reflectance diff| {refl_err:.2e}")
    print(f"largest difference {worst:.2e}:", "OK" if worst <= 1e-5 else "MISMATCH")
    return 0 if worst <= 1e-5 else 1


if __name__ == "__main__":
    sys.exit(main())
