#!/usr/bin/env python3
"""Splits an OBJ file into one OBJ file per object (`o` name), for Mitsuba's
`obj` shape, which reads a file as one mesh (groups and materials ignored).

    python3 tools/split_obj_groups.py scenes/cornell/cornell.obj scenes/cornell/xml

Vertex and normal indices are renumbered per file; `mtllib`/`usemtl` lines are
dropped (the XML scene gives each shape its bsdf).
"""
import sys
from pathlib import Path


def main(src, out_dir):
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    v, vn = [], []
    objects = {}  # name -> list of faces (tuples of (vi, ni))
    order = []
    current = None
    for line in Path(src).read_text().splitlines():
        w = line.split()
        if not w:
            continue
        if w[0] == "v":
            v.append(w[1:4])
        elif w[0] == "vn":
            vn.append(w[1:4])
        elif w[0] == "o":
            current = w[1]
            if current not in objects:
                objects[current] = []
                order.append(current)
        elif w[0] == "f":
            face = []
            for c in w[1:]:
                parts = c.split("/")
                vi = int(parts[0])
                ni = int(parts[2]) if len(parts) > 2 and parts[2] else None
                face.append((vi, ni))
            objects[current].append(face)
    for name in order:
        vmap, nmap, lines_v, lines_n, lines_f = {}, {}, [], [], []
        for face in objects[name]:
            corners = []
            for vi, ni in face:
                if vi not in vmap:
                    vmap[vi] = len(vmap) + 1
                    lines_v.append("v " + " ".join(v[vi - 1]))
                c = str(vmap[vi])
                if ni is not None:
                    if ni not in nmap:
                        nmap[ni] = len(nmap) + 1
                        lines_n.append("vn " + " ".join(vn[ni - 1]))
                    c += "//" + str(nmap[ni])
                corners.append(c)
            lines_f.append("f " + " ".join(corners))
        header = f"# Object {name} of {Path(src).name}, split by tools/split_obj_groups.py\n"
        (out_dir / f"{name}.obj").write_text(header + "\n".join(lines_v + lines_n + lines_f) + "\n")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
