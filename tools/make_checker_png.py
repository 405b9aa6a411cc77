#!/usr/bin/env python3
"""Write the checker texture of scenes/cornell-textured (an 8-bit sRGB PNG, no dependencies).

    python3 tools/make_checker_png.py scenes/cornell-textured/textures/checker.png

64 x 64 texels in 8 x 8 squares; the top-left square is the light one. The two colours are
sRGB-encoded (230, 230, 230) and (40, 60, 140): linear (0.7913, 0.7913, 0.7913) and
(0.0212, 0.0452, 0.2623), far enough apart that a texture-coordinate or sRGB mistake shows in
the floor's indirect light. Not needed by `cargo test` (the PNG is committed).
"""

import struct
import sys
import zlib

SIZE, SQUARE = 64, 8
LIGHT, DARK = (230, 230, 230), (40, 60, 140)


def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def main(path):
    rows = b""
    for y in range(SIZE):
        row = bytearray([0])  # filter type 0 for each scanline
        for x in range(SIZE):
            light = (x // SQUARE + y // SQUARE) % 2 == 0
            row += bytes(LIGHT if light else DARK)
        rows += bytes(row)
    png = b"\x89PNG\r\n\x1a\n"
    png += chunk(b"IHDR", struct.pack(">IIBBBBB", SIZE, SIZE, 8, 2, 0, 0, 0))
    png += chunk(b"sRGB", b"\x00")
    png += chunk(b"IDAT", zlib.compress(rows, 9))
    png += chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "checker.png")
