"""Builds the README's picture, docs/images/cornell_box_light1.png, from the
main job's output: five 64×64 PNGs of one held-out configuration, scaled 3×
(nearest neighbour) side by side under a label each.

How to run (from the repository root, after the main job):

    python3 -m venv /tmp/venv-fig && /tmp/venv-fig/bin/pip install pillow
    cargo run --release --example cornell_box
    /tmp/venv-fig/bin/python tools/readme_figure.py [out/cornell_box] [light1]
"""

import sys
from pathlib import Path

from PIL import Image, ImageDraw

SCALE = 3
LABEL = 18
PANELS = [
    ("rrf_full", "RRF: direct + RRF indirect"),
    ("reference_full", "path-traced reference"),
    ("rrf_indirect", "RRF indirect term"),
    ("reference_indirect", "reference indirect"),
    ("indirect_error", "indirect error (0 to 50 %)"),
]


def main() -> None:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/cornell_box")
    name = sys.argv[2] if len(sys.argv) > 2 else "light1"
    images = [Image.open(out / f"{name}_{suffix}.png").convert("RGB") for suffix, _ in PANELS]
    w, h = images[0].size
    pw, ph = w * SCALE, h * SCALE
    sheet = Image.new("RGB", (pw * len(images), ph + LABEL), "white")
    draw = ImageDraw.Draw(sheet)
    for k, (img, (_, label)) in enumerate(zip(images, PANELS)):
        sheet.paste(img.resize((pw, ph), Image.NEAREST), (k * pw, LABEL))
        draw.text((k * pw + 4, 3), label, fill="black")
    dest = Path("docs/images") / f"cornell_box_{name}.png"
    dest.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(dest, optimize=True)
    print(f"wrote {dest} ({sheet.size[0]}x{sheet.size[1]})")


if __name__ == "__main__":
    main()
