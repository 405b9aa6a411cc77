#!/usr/bin/env python3
"""Independent reader and evaluator of RRF model files (``*.rrf``).

Written from ``docs/model-format.md`` alone, without reading the Rust code,
to show that the document specifies the format completely: Part 1 (the
container), Part 2 (the model file, its output encodings ``OENC``, its view
anchors ``VANC`` and its optional leaf statistics ``lsta``
included), Part 3 (evaluation), Part 5 (the CSV sample file, and the binary
sample file) and Part 6 (format 1).

Install (numpy is the only dependency besides the standard library)::

    python3 -m venv /some/venv && /some/venv/bin/pip install numpy

Run (from the repository root)::

    /some/venv/bin/python tools/read_model.py inspect MODEL.rrf
    /some/venv/bin/python tools/read_model.py eval --model MODEL.rrf \\
        --samples SAMPLES.csv [--out PREDICTIONS.csv] [--arith f32|f32-fma|f64] \\
        [--tanh exact|libm]
    /some/venv/bin/python tools/read_model.py --check --model MODEL.rrf \\
        --samples SAMPLES.csv --rrf target/release/rrf --tolerance 1e-6

``eval`` prints the relative L2 error sqrt(sum |y^ - y|^2) / sqrt(sum |y|^2)
against the samples' r,g,b (overall and per object) and, with ``--out``,
writes the samples with r,g,b replaced by the predictions.

``--check`` runs ``RRF eval --model MODEL --samples SAMPLES --out TMP.csv
--tanh exact --arithmetic separate`` (the reference evaluation) and compares each predicted component: ``|py - rust| <= tolerance *
max(1, |rust|)``. Exit code 0: within tolerance; 1: not (or the two readers
disagree on the input); 2: bad input (a malformed model or sample file, a
bad command line, an rrf binary that cannot be run).

The evaluation follows Part 3, by default in f32 rounding after every
operation with separate multiply-adds (``--arith f32``), as the document
describes the Rust evaluation; ``--arith f32-fma`` uses fused multiply-adds
(emulated exactly), ``--arith f64`` evaluates in float64 (the numpy snippet
of Part 3). ``tanh`` is the exact one: ``numpy.tanh`` in float64, rounded
to f32 in the f32 modes (``--tanh exact``, the default), or the C library's
``tanhf`` through ctypes (``--tanh libm``, f32 modes only): with glibc this
reproduces ``rrf-core/tests/data/golden/expected-eval.csv`` bit for bit;
with ``--tanh exact`` it agrees to about 1e-7.

Samples may also be given as a binary sample file (Part 5, ``RRFSAMPL``,
formats 1 and 2); the model may be a format-1 file (Part 6).

Any malformed file is reported as ``error: FILE: SECTION, FIELD, file
offset N: problem`` with exit code 2, never with a Python traceback.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import os
import re
import struct
import subprocess
import sys
import tempfile
import zlib
from dataclasses import dataclass, field
from fractions import Fraction

try:
    import numpy as np
except ImportError:  # pragma: no cover - reported cleanly
    sys.stderr.write(
        "error: numpy is required: python3 -m venv /some/venv && " "/some/venv/bin/pip install numpy\n"
    )
    sys.exit(2)

MODEL_MAGIC = b"RRFMODEL"
SAMPLE_MAGIC = b"RRFSAMPL"
FIXED_NAMES = ["px", "py", "pz", "vx", "vy", "vz", "lx", "ly", "lz", "nx", "ny", "nz"]
MAX_NP = 116
MAX_WIDTH = 128
MAX_NAME = 255
MAX_MEANING = 1023
MAX_STOP = 32
STATS_VALIDATION_ERROR = 1
STATS_NOISE_FLOOR = 2
STATS_BUDGET_CUT = 4
BOUND_LIMIT = 1e37
ACT_IDENTITY = 0
ACT_TANH = 1
ACT_NAMES = {ACT_IDENTITY: "identity", ACT_TANH: "tanh"}
MODEL_LIMIT = 1 << 30
SAMPLE_LIMIT = 16 << 30


class FormatError(Exception):
    """A malformed file; the message names the place (section, field, offset)."""


class UsageError(Exception):
    """Bad command line or an input that is not a model / sample file at all."""


# ---------------------------------------------------------------------------
# Byte cursor
# ---------------------------------------------------------------------------


class Cursor:
    """Reads little-endian values from ``data[pos:end]``; errors name ``where``."""

    def __init__(self, data: bytes, pos: int, end: int, where: str):
        self.data = data
        self.pos = pos
        self.end = end
        self.where = where

    def fail(self, what: str, problem: str, offset: int | None = None) -> FormatError:
        off = self.pos if offset is None else offset
        place = self.where + (", " + what if what else "")
        return FormatError(f"{place}, file offset {off}: {problem}")

    def left(self) -> int:
        return self.end - self.pos

    def need(self, nbytes: int, what: str) -> None:
        if nbytes > self.left():
            raise self.fail(
                what,
                f"needs {nbytes} bytes but only {self.left()} are left in the section",
            )

    def take(self, nbytes: int, what: str) -> bytes:
        self.need(nbytes, what)
        b = self.data[self.pos : self.pos + nbytes]
        self.pos += nbytes
        return b

    def u16(self, what: str) -> int:
        return struct.unpack("<H", self.take(2, what))[0]

    def u32(self, what: str) -> int:
        return struct.unpack("<I", self.take(4, what))[0]

    def u64(self, what: str) -> int:
        return struct.unpack("<Q", self.take(8, what))[0]

    def u8(self, what: str) -> int:
        return self.take(1, what)[0]

    def f64(self, what: str) -> float:
        return struct.unpack("<d", self.take(8, what))[0]

    def f32s(self, n: int, what: str, finite: bool = True) -> np.ndarray:
        off = self.pos
        raw = self.take(4 * n, what)
        arr = np.frombuffer(raw, dtype="<f4").astype(np.float32)
        if finite and n:
            bad = ~np.isfinite(arr)
            if bad.any():
                i = int(np.argmax(bad))
                raise self.fail(f"{what}[{i}]", f"value {arr[i]} is not finite", off + 4 * i)
        return arr

    def u32s(self, n: int, what: str) -> np.ndarray:
        raw = self.take(4 * n, what)
        return np.frombuffer(raw, dtype="<u4").astype(np.int64)

    def u16s(self, n: int, what: str) -> np.ndarray:
        raw = self.take(2 * n, what)
        return np.frombuffer(raw, dtype="<u2").astype(np.int64)

    def text(self, what: str, lo: int, hi: int) -> str:
        off = self.pos
        n = self.u32(what + " length")
        if n < lo or n > hi:
            raise self.fail(what, f"length {n} is outside {lo} ..= {hi} bytes", off)
        raw = self.take(n, what)
        try:
            s = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise self.fail(what, f"not valid UTF-8 ({e.reason} at byte {e.start})", off + 4)
        for ch in s:
            c = ord(ch)
            if c <= 0x1F or 0x7F <= c <= 0x9F:
                raise self.fail(what, f"contains control character U+{c:04X}", off + 4)
        return s

    def done(self) -> None:
        if self.pos != self.end:
            raise self.fail("", f"{self.end - self.pos} bytes left over at the end of the body")


# ---------------------------------------------------------------------------
# Model
# ---------------------------------------------------------------------------


@dataclass
class Layer:
    act: int
    n_in: int
    n_out: int
    W: np.ndarray  # float32 (n_out, n_in)
    b: np.ndarray  # float32 (n_out,)


@dataclass
class Leaf:
    kept: np.ndarray  # int64 (m,)
    in_xoffset: np.ndarray  # float32 (m,)
    in_gain: np.ndarray
    out_xoffset: np.ndarray  # float32 (3,)
    out_gain: np.ndarray
    layers: list
    encoding: int = 0  # Part 2 ``OENC``: 0 linear, 1 square root, 2 cube root


@dataclass
class Node:
    kind: int  # 0 leaf, 1 split (format-2 codes)
    a: int  # dim (split) or leaf index (leaf)
    value: np.float32 = np.float32(0)
    below: int = 0
    above: int = 0


@dataclass
class LeafStats:
    """What training measured at one leaf (section ``lsta``, Part 2)."""

    samples: int  # training and validation together
    validation_samples: int
    train_error: float  # relative L2
    validation_error: float | None
    noise_floor: float | None
    stop: str
    budget_cut: bool


@dataclass
class Obj:
    id: int
    D: int
    box_min: np.ndarray
    box_max: np.ndarray
    nodes: list
    leaves: list
    name: str | None = None
    stats: list | None = None  # LeafStats per leaf, from ``lsta``; None without
    anchor: np.ndarray | None = None  # float32 (3,) from ``VANC``: v is the direction toward it


@dataclass
class Model:
    version: int
    n_p: int
    param_names: list
    param_meanings: list
    names: dict  # object id -> name (may name ids without a model)
    objects: dict  # object id -> Obj, in increasing id
    skipped: list = field(default_factory=list)  # (tag, offset, length)
    sections: list = field(default_factory=list)  # (tag, offset, length)

    @property
    def D(self) -> int:
        return 12 + self.n_p

    def column_names(self) -> list:
        return FIXED_NAMES + [f"a{k}" for k in range(self.n_p)]


def _valid_tag(tag: bytes) -> bool:
    return (
        len(tag) == 4
        and all(48 <= c <= 57 or 65 <= c <= 90 or 97 <= c <= 122 for c in tag)
        and (65 <= tag[0] <= 90 or 97 <= tag[0] <= 122)
    )


def read_container(data: bytes, magic: bytes, kind: str, known: set, path: str):
    """Part 1: returns (version, sections) with sections a list of (tag, body_start, body_len).

    For version 1, returns (1, None)."""
    n = len(data)
    if n == 0 or not (data[:8] == magic or (n < 8 and magic.startswith(data))):
        other = SAMPLE_MAGIC if magic == MODEL_MAGIC else MODEL_MAGIC
        hint = ""
        if data[:8] == other:
            hint = " (it is a " + ("sample" if other == SAMPLE_MAGIC else "model") + " file)"
        raise UsageError(f"{path}: not a {kind} file{hint}: the file does not start with {magic.decode()}")
    if n < 8:
        raise FormatError(f"{path}: header, magic, file offset 0: file too short ({n} bytes)")
    if n < 12:
        raise FormatError(f"{path}: header, format version, file offset 8: file too short ({n} bytes)")
    version = struct.unpack_from("<I", data, 8)[0]
    if version == 1:
        return 1, None
    if version != 2:
        raise FormatError(
            f"{path}: header, format version, file offset 8: unsupported version {version} "
            "(this reader reads formats 1 and 2)"
        )
    if n < 28:
        raise FormatError(f"{path}: header, file offset 0: file too short ({n} bytes; at least 28 needed)")
    L = struct.unpack_from("<Q", data, 16)[0]
    if 24 + L + 4 != n:
        raise FormatError(
            f"{path}: header, section length L, file offset 16: L = {L} gives a file of "
            f"{24 + L + 4} bytes, but the file has {n} bytes"
        )
    stored = struct.unpack_from("<I", data, n - 4)[0]
    actual = zlib.crc32(data[:-4]) & 0xFFFFFFFF
    if stored != actual:
        raise FormatError(
            f"{path}: checksum, file offset {n - 4}: CRC-32 0x{stored:08X} stored, "
            f"0x{actual:08X} computed: the file is damaged"
        )
    flags = struct.unpack_from("<I", data, 12)[0]
    if flags != 0:
        raise FormatError(f"{path}: header, flags, file offset 12: flags are 0x{flags:08X}, must be 0")
    pos, end = 24, 24 + L
    sections = []
    skipped = []
    i = 0
    while pos < end:
        if end - pos < 12:
            raise FormatError(
                f"{path}: section #{i} header, file offset {pos}: only {end - pos} bytes left "
                "before the checksum, a section header needs 12"
            )
        tag = data[pos : pos + 4]
        if not _valid_tag(tag):
            raise FormatError(
                f"{path}: section #{i} tag, file offset {pos}: {tag!r} is not a valid tag "
                "(four ASCII letters or digits, the first a letter)"
            )
        tname = tag.decode("ascii")
        blen = struct.unpack_from("<Q", data, pos + 4)[0]
        if blen > end - (pos + 12):
            raise FormatError(
                f"{path}: section '{tname}' (#{i}) body length, file offset {pos + 4}: "
                f"{blen} bytes, but only {end - (pos + 12)} are left before the checksum"
            )
        if tname in known:
            sections.append((tname, pos + 12, blen))
        elif tname[0].islower():
            skipped.append((tname, pos, blen))
        else:
            raise FormatError(
                f"{path}: section '{tname}' (#{i}), file offset {pos}: section '{tname}' is "
                "required but unknown: the file needs a newer reader"
            )
        pos += 12 + blen
        i += 1
    return 2, (sections, skipped)


def _check_layers(cur: Cursor, where: str, layers: list, m: int, out_gain, out_xoffset, off: int) -> None:
    """Rules on a leaf's network (Part 2 'Layer'), for either format."""
    for li, layer in enumerate(layers):
        expect_in = m if li == 0 else layers[li - 1].n_out
        if layer.n_in != expect_in:
            prev = "m (kept columns)" if li == 0 else f"layer {li - 1} n_out"
            raise cur.fail(
                f"{where}, layer {li} n_in",
                f"n_in = {layer.n_in}, must equal {prev} = {expect_in}",
                off,
            )
    if layers[-1].n_out != 3:
        raise cur.fail(
            f"{where}, layer {len(layers) - 1} n_out",
            f"last layer has n_out = {layers[-1].n_out}, must be 3 (r, g, b)",
            off,
        )
    for li, layer in enumerate(layers):
        want = ACT_IDENTITY if li == len(layers) - 1 else ACT_TANH
        if layer.act != want:
            raise cur.fail(
                f"{where}, layer {li} activation",
                f"{ACT_NAMES[layer.act]} here is not the one arrangement this reader evaluates "
                "(tanh on every layer but the last, identity on the last)",
                off,
            )
        # |b_j| + sum_k |W[j][k]| bounds |s_j| since every input is in [-1, 1].
        bound = np.abs(layer.b.astype(np.float64)) + np.abs(layer.W.astype(np.float64)).sum(axis=1)
        if (bound > BOUND_LIMIT).any():
            j = int(np.argmax(bound))
            raise cur.fail(
                f"{where}, layer {li} weights",
                f"output {j} could overflow: |b| + sum |W| = {bound[j]:.3g} > 1e37",
                off,
            )
        if li == len(layers) - 1:
            rgb = (bound + 1.0) / out_gain.astype(np.float64) + np.abs(out_xoffset.astype(np.float64))
            if (rgb > BOUND_LIMIT).any():
                c = int(np.argmax(rgb))
                raise cur.fail(
                    f"{where}, output normalisation",
                    f"channel {'rgb'[c]} could overflow: de-normalised bound {rgb[c]:.3g} > 1e37",
                    off,
                )


def _check_norm(cur: Cursor, what: str, xoffset, gain, off_x: int, off_g: int) -> None:
    for i in range(len(gain)):
        g = gain[i]
        if not (math.isfinite(g) and g > 0):
            raise cur.fail(f"{what} gain[{i}]", f"gain {g} must be finite and > 0", off_g + 4 * i)
        if not math.isfinite(xoffset[i]):
            raise cur.fail(f"{what} xoffset[{i}]", f"offset {xoffset[i]} must be finite", off_x + 4 * i)


def _check_tree(cur: Cursor, where: str, nodes: list, K: int, D: int, off_nodes: int, rec: int) -> None:
    """Rules on a kd-tree (Part 2 'Node record'); ``rec`` is the record size for offsets."""
    M = len(nodes)
    parents = [0] * M
    leaf_users = [0] * K
    for i, nd in enumerate(nodes):
        noff = off_nodes + rec * i
        if nd.kind == 1:
            if nd.a >= D:
                raise cur.fail(f"{where}, node {i} dim", f"dim {nd.a} is not < D = {D}", noff)
            if not math.isfinite(nd.value):
                raise cur.fail(f"{where}, node {i} value", f"split value {nd.value} is not finite", noff)
            for nm, ch in (("below", nd.below), ("above", nd.above)):
                if not (i < ch < M):
                    raise cur.fail(
                        f"{where}, node {i} {nm}",
                        f"child index {ch} must be > {i} (its parent) and < M = {M}",
                        noff,
                    )
                parents[ch] += 1
        else:
            if nd.a >= K:
                raise cur.fail(f"{where}, node {i} leaf", f"leaf index {nd.a} is not < K = {K}", noff)
            leaf_users[nd.a] += 1
    for i in range(1, M):
        if parents[i] != 1:
            raise cur.fail(
                f"{where}, node {i}",
                f"has {parents[i]} parents, every node but the root must have exactly one",
                off_nodes + rec * i,
            )
    if M and parents[0] != 0:  # impossible given child > parent, kept for clarity
        raise cur.fail(f"{where}, node 0", "the root has a parent", off_nodes)
    for k in range(K):
        if leaf_users[k] != 1:
            raise cur.fail(
                f"{where}, leaf count K",
                f"leaf {k} is used by {leaf_users[k]} leaf nodes, must be exactly one",
                off_nodes,
            )


def _read_layt(data: bytes, start: int, blen: int, path: str):
    cur = Cursor(data, start, start + blen, f"{path}: LAYT")
    off = cur.pos
    n_p = cur.u32("n_p")
    if n_p > MAX_NP:
        raise cur.fail("n_p", f"n_p = {n_p} is more than {MAX_NP}", off)
    # Each parameter takes at least 4 + 1 + 4 bytes.
    cur.need(9 * n_p, f"{n_p} parameter names and meanings")
    names, meanings = [], []
    for k in range(n_p):
        noff = cur.pos
        nm = cur.text(f"parameter a{k} name", 1, MAX_NAME)
        if nm in names:
            raise cur.fail(f"parameter a{k} name", f"name {nm!r} is used twice", noff)
        names.append(nm)
        meanings.append(cur.text(f"parameter a{k} meaning", 0, MAX_MEANING))
    cur.done()
    return n_p, names, meanings


def _read_onam(data: bytes, start: int, blen: int, path: str) -> dict:
    cur = Cursor(data, start, start + blen, f"{path}: onam")
    count = cur.u32("count")
    cur.need(9 * count, f"{count} object names")
    names = {}
    prev = -1
    for e in range(count):
        ioff = cur.pos
        oid = cur.u32(f"entry {e} object id")
        if oid <= prev:
            raise cur.fail(
                f"entry {e} object id", f"id {oid} is not greater than the previous one ({prev})", ioff
            )
        prev = oid
        names[oid] = cur.text(f"entry {e} (object {oid}) name", 1, MAX_NAME)
    cur.done()
    return names


def _read_objt(data: bytes, start: int, blen: int, path: str, idx: int, D_expect: int) -> Obj:
    cur = Cursor(data, start, start + blen, f"{path}: OBJT #{idx}")
    oid = cur.u32("object id")
    cur.where = f"{path}: OBJT #{idx} (object {oid})"
    off = cur.pos
    D = cur.u32("D")
    if D != D_expect:
        raise cur.fail("D", f"D = {D}, must equal 12 + n_p = {D_expect}", off)
    off_min = cur.pos
    bmin = cur.f32s(D, "root box minimum")
    bmax = cur.f32s(D, "root box maximum")
    bad = ~(bmin <= bmax)
    if bad.any():
        i = int(np.argmax(bad))
        raise cur.fail(f"root box minimum[{i}]", f"minimum {bmin[i]} > maximum {bmax[i]}", off_min + 4 * i)
    off = cur.pos
    M = cur.u32("node count M")
    if M < 1:
        raise cur.fail("node count M", "M = 0, a tree has at least one node", off)
    cur.need(20 * M, f"{M} node records")
    off_nodes = cur.pos
    words = np.frombuffer(cur.take(20 * M, "node records"), dtype="<u4").reshape(M, 5)
    nodes = []
    for i in range(M):
        w = words[i]
        kind = int(w[0])
        if kind == 1:
            value = np.frombuffer(w[2].tobytes(), dtype="<f4")[0]
            nodes.append(Node(1, int(w[1]), np.float32(value), int(w[3]), int(w[4])))
        elif kind == 0:
            if w[2] or w[3] or w[4]:
                raise cur.fail(f"node {i}", "leaf node with non-zero words 2..4", off_nodes + 20 * i)
            nodes.append(Node(0, int(w[1])))
        else:
            raise cur.fail(
                f"node {i} kind", f"kind {kind} is neither 0 (leaf) nor 1 (split)", off_nodes + 20 * i
            )
    off = cur.pos
    K = cur.u32("leaf count K")
    n_leaf_nodes = sum(1 for nd in nodes if nd.kind == 0)
    if K != n_leaf_nodes:
        raise cur.fail("leaf count K", f"K = {K}, but the tree has {n_leaf_nodes} leaf nodes", off)
    # A leaf takes at least 4 + 24 + 4 + one layer of 12 + 12 (n_out = 3 biases) bytes.
    cur.need(56 * K, f"{K} leaves")
    _check_tree(cur, "", nodes, K, D, off_nodes, 20)
    cur.where = f"{path}: OBJT #{idx} (object {oid})"
    leaves = []
    for k in range(K):
        lw = f"leaf {k}"
        loff = cur.pos
        m = cur.u32(f"{lw} m")
        if m > D:
            raise cur.fail(f"{lw} m", f"m = {m} kept columns, more than D = {D}", loff)
        off = cur.pos
        kept = cur.u32s(m, f"{lw} kept indices")
        for i in range(m):
            if kept[i] >= D or (i and kept[i] <= kept[i - 1]):
                raise cur.fail(
                    f"{lw} kept indices[{i}]",
                    f"index {kept[i]} must be < D = {D} and greater than the previous one",
                    off + 4 * i,
                )
        off_x = cur.pos
        ix = cur.f32s(m, f"{lw} input xoffset")
        off_g = cur.pos
        ig = cur.f32s(m, f"{lw} input gain")
        _check_norm(cur, f"{lw} input", ix, ig, off_x, off_g)
        off_x = cur.pos
        ox = cur.f32s(3, f"{lw} output xoffset")
        off_g = cur.pos
        og = cur.f32s(3, f"{lw} output gain")
        _check_norm(cur, f"{lw} output", ox, og, off_x, off_g)
        off = cur.pos
        nl = cur.u32(f"{lw} layer count")
        if nl < 1:
            raise cur.fail(f"{lw} layer count", "no layers: at least one is needed", off)
        cur.need(12 * nl, f"{lw} {nl} layers")
        layers = []
        for li in range(nl):
            lyw = f"{lw}, layer {li}"
            off = cur.pos
            act = cur.u32(f"{lyw} activation")
            if act not in ACT_NAMES:
                raise cur.fail(
                    f"{lyw} activation", f"activation code {act} is not one this build can evaluate", off
                )
            off = cur.pos
            n_in = cur.u32(f"{lyw} n_in")
            if n_in > MAX_WIDTH:
                raise cur.fail(f"{lyw} n_in", f"n_in = {n_in} is more than {MAX_WIDTH}", off)
            off = cur.pos
            n_out = cur.u32(f"{lyw} n_out")
            if not 1 <= n_out <= MAX_WIDTH:
                raise cur.fail(f"{lyw} n_out", f"n_out = {n_out} is outside 1 ..= {MAX_WIDTH}", off)
            W = cur.f32s(n_out * n_in, f"{lyw} weights").reshape(n_out, n_in)
            b = cur.f32s(n_out, f"{lyw} biases")
            layers.append(Layer(act, n_in, n_out, W, b))
        _check_layers(cur, lw, layers, m, og, ox, loff)
        leaves.append(Leaf(kept, ix, ig, ox, og, layers))
    cur.done()
    return Obj(oid, D, bmin, bmax, nodes, leaves)


def _object_id(data: bytes, start: int, blen: int, path: str, tag: str, idx: int, objects: dict, prev: int):
    """The object id that opens a per-object section (``lsta``, ``OENC``, ``VANC``): above ``prev``,
    with an OBJT section; returns (cursor, object id)."""
    cur = Cursor(data, start, start + blen, f"{path}: {tag} #{idx}")
    off = cur.pos
    oid = cur.u32("object id")
    if oid <= prev:
        raise cur.fail("object id", f"id {oid} is not greater than the previous {tag}'s ({prev})", off)
    cur.where = f"{path}: {tag} #{idx} (object {oid})"
    if oid not in objects:
        raise cur.fail("object id", f"object {oid} has no OBJT section", off)
    return cur, oid


def _object_section(data: bytes, start: int, blen: int, path: str, tag: str, idx: int, objects: dict, prev: int):
    """The header of a per-object section with a leaf count (``lsta``, ``OENC``): the object id
    (``_object_id``), then K; returns (cursor, object id, K)."""
    cur, oid = _object_id(data, start, blen, path, tag, idx, objects, prev)
    off = cur.pos
    K = cur.u32("leaf count K")
    if K != len(objects[oid].leaves):
        raise cur.fail("leaf count K", f"K = {K}, but object {oid} has {len(objects[oid].leaves)} leaves", off)
    return cur, oid, K


def _read_lsta(data: bytes, start: int, blen: int, path: str, idx: int, objects: dict, prev: int) -> tuple:
    """Part 2 ``lsta``: returns (object id, [LeafStats]); ``prev`` is the previous lsta's id (or -1)."""
    cur, oid, K = _object_section(data, start, blen, path, "lsta", idx, objects, prev)
    cur.need(49 * K, f"{K} leaf records")
    stats = []
    for k in range(K):
        lw = f"leaf {k}"
        rec = cur.pos
        samples = cur.u64(f"{lw} samples")
        vsamples = cur.u64(f"{lw} validation_samples")
        flags = cur.u32(f"{lw} flags")
        values = [cur.f64(f"{lw} {name}") for name in ("train_error", "validation_error", "noise_floor")]
        stop = cur.text(f"{lw} stop", 1, MAX_STOP)
        if flags & ~7:
            raise cur.fail(f"{lw} flags", f"flags 0x{flags:X}: bits 3..31 must be 0", rec + 16)
        if vsamples > samples:
            raise cur.fail(
                f"{lw} validation_samples", f"{vsamples} validation samples, more than the {samples} samples", rec + 8
            )
        train = values[0]
        opt = []
        for name, bit, at, v in (
            ("validation_error", STATS_VALIDATION_ERROR, 28, values[1]),
            ("noise_floor", STATS_NOISE_FLOOR, 36, values[2]),
        ):
            if flags & bit:
                if vsamples == 0:
                    raise cur.fail(f"{lw} {name}", "present, but the leaf has no validation samples", rec + at)
                opt.append(v)
            else:
                if struct.pack("<d", v) != bytes(8):
                    raise cur.fail(f"{lw} {name}", "absent (flag clear), but its 8 bytes are not 0", rec + at)
                opt.append(None)
        for name, at, v in (("train_error", 20, train), ("validation_error", 28, opt[0]), ("noise_floor", 36, opt[1])):
            if v is not None and not (math.isfinite(v) and v >= 0.0):
                raise cur.fail(f"{lw} {name}", f"{v} is not a finite number >= 0", rec + at)
        if not all(0x21 <= ord(c) <= 0x7E for c in stop):
            raise cur.fail(f"{lw} stop", f"{stop!r} has a character outside 0x21..0x7E", rec + 48)
        stats.append(LeafStats(samples, vsamples, train, opt[0], opt[1], stop, bool(flags & STATS_BUDGET_CUT)))
    cur.done()
    return oid, stats


def _read_oenc(data: bytes, start: int, blen: int, path: str, idx: int, objects: dict, prev: int) -> int:
    """Part 2 ``OENC``: sets each leaf's encoding; returns the object id (``prev``: the previous OENC's, or -1)."""
    cur, oid, K = _object_section(data, start, blen, path, "OENC", idx, objects, prev)
    leaves = objects[oid].leaves
    for k in range(K):
        off = cur.pos
        code = cur.u32(f"leaf {k} encoding")
        if code not in (0, 1, 2):
            raise cur.fail(f"leaf {k} encoding", f"{code} is not 0 (linear), 1 (square root) or 2 (cube root)", off)
        lf = leaves[k]
        if code > 0:
            bound = np.abs(lf.layers[-1].b.astype(np.float64)) + np.abs(lf.layers[-1].W.astype(np.float64)).sum(axis=1)
            rgb = (bound + 1.0) / lf.out_gain.astype(np.float64) + np.abs(lf.out_xoffset.astype(np.float64))
            if (rgb ** (code + 1) > BOUND_LIMIT).any():
                worst = float((rgb ** (code + 1)).max())
                raise cur.fail(f"leaf {k} encoding", f"decoded output bound {worst:.3g} > 1e37", off)
        lf.encoding = code
    cur.done()
    return oid


def _read_vanc(data: bytes, start: int, blen: int, path: str, idx: int, objects: dict, prev: int) -> int:
    """Part 2 ``VANC``: sets the object's view anchor; returns its id (``prev``: the previous VANC's, or -1)."""
    cur, oid = _object_id(data, start, blen, path, "VANC", idx, objects, prev)
    off = cur.pos
    c = cur.f32s(3, "anchor", finite=False)
    for k in range(3):
        if not math.isfinite(float(c[k])):
            raise cur.fail("anchor", f"coordinate {k} is {float(c[k])}", off + 4 * k)
    cur.done()
    objects[oid].anchor = c
    return oid


def anchored_view(c: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Part 3 step 1: the f32 direction from each row of ``P`` (N, 3) toward ``c``, zero where undefined."""
    d = (c[None, :].astype(F32) - P.astype(F32)).astype(F32)
    s = ((d[:, 0] * d[:, 0]).astype(F32) + (d[:, 1] * d[:, 1]).astype(F32)).astype(F32)
    s = (s + (d[:, 2] * d[:, 2]).astype(F32)).astype(F32)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (F32(1.0) / np.sqrt(s)).astype(F32)
    ok = np.isfinite(r) & (r > 0)
    return np.where(ok[:, None], (d * r[:, None]).astype(F32), F32(0.0)).astype(F32)


def parse_model(data: bytes, path: str = "model") -> Model:
    if len(data) > MODEL_LIMIT:
        raise FormatError(f"{path}: file of {len(data)} bytes is larger than the 1 GiB a model may have")
    version, rest = read_container(
        data, MODEL_MAGIC, "model", {"LAYT", "onam", "OBJT", "OENC", "VANC", "lsta"}, path
    )
    if version == 1:
        return parse_model_v1(data, path)
    sections, skipped = rest
    layt = [s for s in sections if s[0] == "LAYT"]
    onam = [s for s in sections if s[0] == "onam"]
    objt = [s for s in sections if s[0] == "OBJT"]
    if len(layt) != 1:
        if not layt:
            raise FormatError(f"{path}: LAYT: the required section LAYT is missing")
        raise FormatError(
            f"{path}: LAYT #1, file offset {layt[1][1] - 12}: a second LAYT section (exactly one allowed)"
        )
    if len(onam) > 1:
        raise FormatError(
            f"{path}: onam #1, file offset {onam[1][1] - 12}: a second onam section (at most one allowed)"
        )
    n_p, pnames, pmeans = _read_layt(data, layt[0][1], layt[0][2], path)
    names = _read_onam(data, onam[0][1], onam[0][2], path) if onam else {}
    objects = {}
    prev = -1
    for i, (_, start, blen) in enumerate(objt):
        obj = _read_objt(data, start, blen, path, i, 12 + n_p)
        if obj.id <= prev:
            raise FormatError(
                f"{path}: OBJT #{i} (object {obj.id}), object id, file offset {start}: "
                f"id {obj.id} is not greater than the previous OBJT's ({prev})"
            )
        prev = obj.id
        obj.name = names.get(obj.id)
        objects[obj.id] = obj
    prev = -1
    for i, (_, start, blen) in enumerate(s for s in sections if s[0] == "OENC"):
        prev = _read_oenc(data, start, blen, path, i, objects, prev)
    prev = -1
    for i, (_, start, blen) in enumerate(s for s in sections if s[0] == "VANC"):
        prev = _read_vanc(data, start, blen, path, i, objects, prev)
    prev = -1
    for i, (_, start, blen) in enumerate(s for s in sections if s[0] == "lsta"):
        oid, stats = _read_lsta(data, start, blen, path, i, objects, prev)
        prev = oid
        objects[oid].stats = stats
    return Model(2, n_p, pnames, pmeans, names, objects, skipped, [(t, s - 12, n) for t, s, n in sections])


# ---------------------------------------------------------------------------
# Format 1 (Part 6)
# ---------------------------------------------------------------------------


def _v1_header(data: bytes, path: str):
    n = len(data)
    if n < 32:
        raise FormatError(
            f"{path}: format-1 header, file offset 0: file too short ({n} bytes; at least 32 needed)"
        )
    n_p, P, crc, reserved = struct.unpack_from("<IQII", data, 12)
    if 32 + P != n:
        raise FormatError(
            f"{path}: format-1 header, payload length, file offset 16: P = {P} gives a file of "
            f"{32 + P} bytes, but the file has {n} bytes"
        )
    actual = zlib.crc32(data[32:]) & 0xFFFFFFFF
    if crc != actual:
        raise FormatError(
            f"{path}: format-1 header, payload CRC-32, file offset 24: 0x{crc:08X} stored, "
            f"0x{actual:08X} computed: the file is damaged"
        )
    if reserved != 0:
        raise FormatError(f"{path}: format-1 header, reserved, file offset 28: 0x{reserved:08X}, must be 0")
    if n_p > MAX_NP:
        raise FormatError(f"{path}: format-1 header, n_p, file offset 12: n_p = {n_p} is more than {MAX_NP}")
    return n_p


def _v1_seq_len(cur: Cursor, what: str, elem: int) -> int:
    off = cur.pos
    n = cur.u64(f"{what} count")
    if n * elem > cur.left():
        raise cur.fail(f"{what} count", f"{n} elements of {elem} bytes, only {cur.left()} bytes left", off)
    return n


def _v1_f32_seq(cur: Cursor, what: str):
    n = _v1_seq_len(cur, what, 4)
    off = cur.pos
    return cur.f32s(n, what), off


def parse_model_v1(data: bytes, path: str) -> Model:
    n_p = _v1_header(data, path)
    D = 12 + n_p
    cur = Cursor(data, 32, len(data), f"{path}: format-1 payload")
    off = cur.pos
    pn = cur.u32("n_p")
    if pn != n_p:
        raise cur.fail("n_p", f"payload n_p = {pn}, header says {n_p}", off)
    count = _v1_seq_len(cur, "objects", 8)
    objects = {}
    for e in range(count):
        off = cur.pos
        oid = cur.u32(f"object entry {e} id")
        # Part 6 gives no order for the entries; a repeated id is refused.
        if oid in objects:
            raise cur.fail(f"object entry {e} id", f"object id {oid} appears twice", off)
        cur.where = f"{path}: format-1 payload, object {oid}"
        off = cur.pos
        onp = cur.u32("n_p")
        if onp != n_p:
            raise cur.fail("n_p", f"object n_p = {onp}, header says {n_p}", off)
        off = cur.pos
        tdim = cur.u32("tree dim")
        if tdim != D:
            raise cur.fail("tree dim", f"dim = {tdim}, must equal 12 + n_p = {D}", off)
        off_min = cur.pos
        bmin, _ = _v1_f32_seq(cur, "tree min")
        bmax, _ = _v1_f32_seq(cur, "tree max")
        if len(bmin) != D or len(bmax) != D:
            raise cur.fail("tree min/max", f"{len(bmin)} / {len(bmax)} values, D = {D} needed", off_min)
        bad = ~(bmin <= bmax)
        if bad.any():
            i = int(np.argmax(bad))
            raise cur.fail(f"tree min[{i}]", f"minimum {bmin[i]} > maximum {bmax[i]}", off_min)
        M = _v1_seq_len(cur, "tree nodes", 8)
        if M < 1:
            raise cur.fail("tree nodes", "no nodes: a tree has at least one", cur.pos)
        off_nodes = cur.pos
        nodes = []
        for i in range(M):
            noff = cur.pos
            var = cur.u32(f"node {i} variant")
            if var == 0:
                dim = cur.u32(f"node {i} dim")
                value = cur.f32s(1, f"node {i} value", finite=False)[0]
                below = cur.u32(f"node {i} below")
                above = cur.u32(f"node {i} above")
                nodes.append(Node(1, dim, np.float32(value), below, above))
            elif var == 1:
                nodes.append(Node(0, cur.u32(f"node {i} leaf")))
            else:
                raise cur.fail(f"node {i} variant", f"variant {var} is neither 0 (split) nor 1 (leaf)", noff)
        K = _v1_seq_len(cur, "leaves", 8)
        n_leaf_nodes = sum(1 for nd in nodes if nd.kind == 0)
        if K != n_leaf_nodes:
            raise cur.fail("leaves count", f"{K} leaves, but the tree has {n_leaf_nodes} leaf nodes", cur.pos)
        # Offsets of variable-size node records are not kept; name the first node.
        _check_tree(cur, "", nodes, K, D, off_nodes, 0)
        leaves = []
        for k in range(K):
            lw = f"leaf {k}"
            loff = cur.pos
            mdim = cur.u16(f"{lw} mask dim")
            if mdim != D:
                raise cur.fail(f"{lw} mask dim", f"dim = {mdim}, must equal D = {D}", loff)
            m = _v1_seq_len(cur, f"{lw} mask kept", 2)
            off = cur.pos
            kept = cur.u16s(m, f"{lw} mask kept")
            for i in range(m):
                if kept[i] >= D or (i and kept[i] <= kept[i - 1]):
                    raise cur.fail(
                        f"{lw} mask kept[{i}]", f"index {kept[i]} must be < D and increasing", off + 2 * i
                    )
            ix, off_x = _v1_f32_seq(cur, f"{lw} input xoffset")
            ig, off_g = _v1_f32_seq(cur, f"{lw} input gain")
            if len(ix) != m or len(ig) != m:
                raise cur.fail(
                    f"{lw} input normalisation", f"{len(ix)} offsets / {len(ig)} gains, m = {m} needed", off_x
                )
            _check_norm(cur, f"{lw} input", ix, ig, off_x, off_g)
            ox, off_x = _v1_f32_seq(cur, f"{lw} output xoffset")
            og, off_g = _v1_f32_seq(cur, f"{lw} output gain")
            if len(ox) != 3 or len(og) != 3:
                raise cur.fail(
                    f"{lw} output normalisation", f"{len(ox)} offsets / {len(og)} gains, 3 needed", off_x
                )
            _check_norm(cur, f"{lw} output", ox, og, off_x, off_g)
            nl = _v1_seq_len(cur, f"{lw} layers", 20)
            if nl < 1:
                raise cur.fail(f"{lw} layers", "no layers: at least one is needed", cur.pos)
            layers = []
            for li in range(nl):
                lyw = f"{lw}, layer {li}"
                off = cur.pos
                n_in = cur.u16(f"{lyw} n_in")
                n_out = cur.u16(f"{lyw} n_out")
                if n_in > MAX_WIDTH or not 1 <= n_out <= MAX_WIDTH:
                    raise cur.fail(f"{lyw} widths", f"n_in = {n_in}, n_out = {n_out} outside the limits", off)
                w, off_w = _v1_f32_seq(cur, f"{lyw} weights")
                if len(w) != n_in * n_out:
                    raise cur.fail(
                        f"{lyw} weights", f"{len(w)} weights, n_in * n_out = {n_in * n_out} needed", off_w
                    )
                b, off_b = _v1_f32_seq(cur, f"{lyw} biases")
                if len(b) != n_out:
                    raise cur.fail(f"{lyw} biases", f"{len(b)} biases, n_out = {n_out} needed", off_b)
                # Input-major: [k * n_out + j] = W[j][k].
                W = np.ascontiguousarray(w.reshape(n_in, n_out).T)
                act = ACT_IDENTITY if li == nl - 1 else ACT_TANH
                layers.append(Layer(act, n_in, n_out, W, b))
            _check_layers(cur, lw, layers, m, og, ox, loff)
            leaves.append(Leaf(kept, ix, ig, ox, og, layers))
        objects[oid] = Obj(oid, D, bmin, bmax, nodes, leaves)
        cur.where = f"{path}: format-1 payload"
    cur.done()
    objects = {k: objects[k] for k in sorted(objects)}
    return Model(1, n_p, [f"a{k}" for k in range(n_p)], [""] * n_p, {}, objects)


# ---------------------------------------------------------------------------
# Evaluation (Part 3)
# ---------------------------------------------------------------------------

F32 = np.float32


def _round_sum_f32(a64: np.ndarray, p64: np.ndarray) -> np.ndarray:
    """Correctly rounded f32 of the exact a64 + p64 (one rounding): emulates fma."""
    s = a64 + p64
    bb = s - a64
    e = (a64 - (s - bb)) + (p64 - bb)  # TwoSum: s + e == a64 + p64 exactly
    r = s.astype(F32)
    diff = s - r.astype(np.float64)
    # Only an f64 sum lying exactly on an f32 midpoint can be rounded the wrong
    # way (its exact value is on one side of it); resolve those by the sign of e.
    fix = (diff != 0) & (e != 0)
    if fix.any():
        rr = r[fix]
        toward = np.where(diff[fix] > 0, F32(np.inf), F32(-np.inf)).astype(F32)
        other = np.nextafter(rr, toward)
        mid = (rr.astype(np.float64) + other.astype(np.float64)) / 2
        at_mid = s[fix] == mid
        beyond = np.sign(e[fix]) == np.sign(diff[fix])
        out = np.where(at_mid & beyond, other, np.where(at_mid, rr, rr))
        r[fix] = out
    return r


_LIBM_TANHF = None


def _tanh_f32(s: np.ndarray, tanh: str) -> np.ndarray:
    """tanh of f32 values, rounded to f32: from float64 numpy.tanh ('exact', correctly
    rounded but for a double rounding of about one value in 2^29) or the C library's
    tanhf through ctypes ('libm', what Rust's f32::tanh calls)."""
    if tanh == "exact":
        return np.tanh(s.astype(np.float64)).astype(F32)
    global _LIBM_TANHF
    if _LIBM_TANHF is None:
        import ctypes
        import ctypes.util

        name = ctypes.util.find_library("m") or "libm.so.6"
        try:
            f = ctypes.CDLL(name).tanhf
        except (OSError, AttributeError):
            raise UsageError(f"--tanh libm: cannot load tanhf from the C library ({name})")
        f.restype = ctypes.c_float
        f.argtypes = [ctypes.c_float]
        _LIBM_TANHF = np.frompyfunc(lambda v: f(float(v)), 1, 1)
    return _LIBM_TANHF(s).astype(F32)


def eval_leaf(leaf: Leaf, X: np.ndarray, arith: str, tanh: str = "exact") -> np.ndarray:
    """X: float32 (N, D) raw inputs of samples in this leaf; returns (N, 3) RGB."""
    u = X[:, leaf.kept]
    nl = len(leaf.layers)
    if arith == "f64":
        y = (
            leaf.in_gain.astype(np.float64) * (u.astype(np.float64) - leaf.in_xoffset.astype(np.float64))
            - 1.0
        )
        y = np.where(np.isnan(y), -1.0, np.clip(y, -1.0, 1.0))
        h = y
        for i, L in enumerate(leaf.layers):
            s = h @ L.W.astype(np.float64).T + L.b.astype(np.float64)
            h = np.tanh(s) if i < nl - 1 else s
        rgb = (h + 1.0) / leaf.out_gain.astype(np.float64) + leaf.out_xoffset.astype(np.float64)
        return np.maximum(rgb, 0.0) ** (leaf.encoding + 1) if leaf.encoding > 0 else rgb
    # f32, rounding after every operation, in the order of Part 3.
    with np.errstate(all="ignore"):
        t = u - leaf.in_xoffset
        t = leaf.in_gain * t
        y = t + F32(-1.0)
        y = np.where(np.isnan(y), F32(-1.0), np.maximum(y, F32(-1.0)))
        y = np.minimum(y, F32(1.0)).astype(F32)
        h = y
        for i, L in enumerate(leaf.layers):
            s = np.broadcast_to(L.b, (h.shape[0], L.n_out)).astype(F32)
            if arith == "f32":
                for k in range(L.n_in):
                    s = s + h[:, k : k + 1] * L.W[:, k][None, :]
            else:  # f32-fma
                W64 = L.W.astype(np.float64)
                h64 = h.astype(np.float64)
                for k in range(L.n_in):
                    p = h64[:, k : k + 1] * W64[:, k][None, :]  # exact in f64
                    s = _round_sum_f32(s.astype(np.float64), p)
            h = _tanh_f32(s, tanh) if i < nl - 1 else s
        t = h - F32(-1.0)
        t = t / leaf.out_gain
        u = (t + leaf.out_xoffset).astype(F32)
        if leaf.encoding > 0:  # Part 3, step 7: z = max(u, 0), then r = z; r = r * z (code times), in f32
            z = np.maximum(u, F32(0.0)).astype(F32)
            r = z
            for _ in range(leaf.encoding):
                r = (r * z).astype(F32)
            return r
        return u


def lookup(obj: Obj, X: np.ndarray) -> np.ndarray:
    """Leaf index per row of X (float32), by the strict '<' of Part 3."""
    N = X.shape[0]
    out = np.empty(N, dtype=np.int64)
    stack = [(0, np.arange(N))]
    while stack:
        ni, idx = stack.pop()
        if idx.size == 0:
            continue
        nd = obj.nodes[ni]
        if nd.kind == 0:
            out[idx] = nd.a
            continue
        go_below = X[idx, nd.a] < nd.value  # f32 vs f32; NaN compares false: above
        stack.append((nd.below, idx[go_below]))
        stack.append((nd.above, idx[~go_below]))
    return out


def evaluate(
    model: Model, X: np.ndarray, objs: np.ndarray, arith: str = "f32", tanh: str = "exact"
) -> np.ndarray:
    """X: float32 (N, >= 12) raw inputs; objs: (N,) object ids. Returns (N, 3)."""
    D = model.D
    N = X.shape[0]
    if X.shape[1] < D:  # Part 3 step 1: a shorter `a` is padded with zeros
        X = np.concatenate([X, np.zeros((N, D - X.shape[1]), dtype=F32)], axis=1)
    elif X.shape[1] > D:  # ... and extra entries are ignored
        X = X[:, :D]
    X = np.ascontiguousarray(X, dtype=F32)
    dtype = np.float64 if arith == "f64" else F32
    rgb = np.full((N, 3), np.nan, dtype=dtype)
    for oid in np.unique(objs):
        sel = np.nonzero(objs == oid)[0]
        obj = model.objects.get(int(oid))
        if obj is None:
            raise UsageError(
                f"object {int(oid)} has no model (first at sample #{int(sel[0])}, 0-based; "
                f"objects with a model: {', '.join(map(str, model.objects)) or 'none'})"
            )
        Xo = X[sel]
        if obj.anchor is not None:
            Xo = Xo.copy()
            Xo[:, 3:6] = anchored_view(obj.anchor, Xo[:, 0:3])
        leaf_of = lookup(obj, Xo)
        for k in np.unique(leaf_of):
            rows = np.nonzero(leaf_of == k)[0]
            rgb[sel[rows]] = eval_leaf(obj.leaves[int(k)], Xo[rows], arith, tanh)
    return rgb


# ---------------------------------------------------------------------------
# Samples (Part 5)
# ---------------------------------------------------------------------------


@dataclass
class Samples:
    n_p: int
    X: np.ndarray  # float32 (N, 12 + n_p)
    rgb: np.ndarray  # float32 (N, 3)
    objects: np.ndarray | None  # int64 (N,) or None (all object 0)
    var: np.ndarray | None
    header: list | None = None  # CSV: the header fields, in file order
    rows: list | None = None  # CSV: the stripped fields of each row
    lines: list | None = None  # CSV: the line number of each row
    col: dict | None = None  # CSV: name -> column index

    def object_ids(self) -> np.ndarray:
        if self.objects is None:
            return np.zeros(self.X.shape[0], dtype=np.int64)
        return self.objects


_DECIMAL = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_INTEGER = re.compile(r"^\+?\d+$")


def parse_f32(texts: list) -> np.ndarray:
    """Nearest f32 of each decimal text (round half to even), without double rounding."""
    v64 = np.array([float(t) for t in texts], dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):
        r = v64.astype(F32)
        diff = v64 - r.astype(np.float64)
    cand = np.nonzero(np.isfinite(r) & (diff != 0))[0]
    if cand.size:
        rr = r[cand]
        with np.errstate(over="ignore", invalid="ignore"):
            other = np.nextafter(rr, np.where(diff[cand] > 0, F32(np.inf), F32(-np.inf)).astype(F32))
            mid = (rr.astype(np.float64) + other.astype(np.float64)) / 2
        for j in np.nonzero(v64[cand] == mid)[0]:
            i = cand[j]
            exact = Fraction(texts[i])
            m = Fraction(float(mid[j]))
            if exact != m:  # the f64 value is a midpoint the decimal is not: pick its side
                beyond = (exact > m) == (diff[i] > 0)
                r[i] = other[j] if beyond else rr[j]
    return r


def read_csv_samples(path: str) -> Samples:
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as e:
        raise UsageError(f"{path}: cannot read: {e.strerror}")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise FormatError(f"{path}: byte {e.start}: not valid UTF-8")
    if text.startswith("\ufeff"):  # a UTF-8 byte-order mark (spreadsheets write one)
        text = text[1:]
    lines = []
    for ln, line in enumerate(text.split("\n"), start=1):
        line = line.rstrip("\r")
        if line.strip() == "":
            continue
        lines.append((ln, line))
    if not lines:
        raise FormatError(f"{path}: empty file: no header row")
    hln, hline = lines[0]
    header = [h.strip() for h in hline.split(",")]
    col = {}
    for i, h in enumerate(header):
        if h in col:
            raise FormatError(f"{path}: line {hln} (header), column {i + 1}: column {h!r} appears twice")
        col[h] = i
    for nm in FIXED_NAMES + ["r", "g", "b"]:
        if nm not in col:
            raise FormatError(f"{path}: line {hln} (header): required column {nm!r} is missing")
    n_p = 0
    while f"a{n_p}" in col:
        n_p += 1
    known = set(FIXED_NAMES) | {"r", "g", "b", "object", "var_r", "var_g", "var_b"}
    known |= {f"a{k}" for k in range(n_p)}
    for i, h in enumerate(header):
        if h not in known:
            gap = " (the a columns must have no gaps)" if re.fullmatch(r"a\d+", h) else ""
            raise FormatError(f"{path}: line {hln} (header), column {i + 1}: unknown column {h!r}{gap}")
    nvar = sum(v in col for v in ("var_r", "var_g", "var_b"))
    if nvar not in (0, 3):
        raise FormatError(
            f"{path}: line {hln} (header): var_r, var_g, var_b must be all present or all absent"
        )
    rows = []
    rlines = []
    for ln, line in lines[1:]:
        fields = [s.strip() for s in line.split(",")]
        if len(fields) != len(header):
            raise FormatError(f"{path}: line {ln}: {len(fields)} fields, the header has {len(header)}")
        rows.append(fields)
        rlines.append(ln)
    N = len(rows)

    def numeric(name: str) -> np.ndarray:
        c = col[name]
        texts = [r[c] for r in rows]
        for t, ln in zip(texts, rlines):
            if not _DECIMAL.match(t):
                raise FormatError(f"{path}: line {ln}, column {name!r}: {t!r} is not a decimal number")
        vals = parse_f32(texts) if N else np.zeros(0, dtype=F32)
        bad = ~np.isfinite(vals)
        if bad.any():
            i = int(np.argmax(bad))
            raise FormatError(
                f"{path}: line {rlines[i]}, column {name!r}: {texts[i]!r} is not finite as an f32"
            )
        return vals

    names = FIXED_NAMES + [f"a{k}" for k in range(n_p)]
    X = np.stack([numeric(n) for n in names], axis=1) if N else np.zeros((0, len(names)), dtype=F32)
    rgb = np.stack([numeric(n) for n in ("r", "g", "b")], axis=1) if N else np.zeros((0, 3), dtype=F32)
    var = None
    if nvar == 3:
        var = (
            np.stack([numeric(n) for n in ("var_r", "var_g", "var_b")], axis=1)
            if N
            else np.zeros((0, 3), dtype=F32)
        )
        neg = var < 0
        if neg.any():
            i, c = np.argwhere(neg)[0]
            raise FormatError(
                f"{path}: line {rlines[i]}, column {('var_r', 'var_g', 'var_b')[c]!r}: variance {var[i, c]} is negative"
            )
    objects = None
    if "object" in col:
        c = col["object"]
        ids = []
        for r, ln in zip(rows, rlines):
            t = r[c]
            if not _INTEGER.match(t) or int(t) > 0xFFFFFFFF:
                raise FormatError(
                    f"{path}: line {ln}, column 'object': {t!r} is not an integer in 0 ..= 4294967295"
                )
            ids.append(int(t))
        objects = np.array(ids, dtype=np.int64)
    return Samples(n_p, X.astype(F32), rgb.astype(F32), objects, var, header, rows, rlines, col)


def read_bin_samples(data: bytes, path: str) -> Samples:
    if len(data) > SAMPLE_LIMIT:
        raise FormatError(f"{path}: file larger than the 16 GiB a sample file may have")
    version, rest = read_container(
        data, SAMPLE_MAGIC, "sample", {"LAYT", "onam", "DATA", "OBJS", "vari"}, path
    )
    if version == 1:
        return read_bin_samples_v1(data, path)
    sections, _ = rest
    by = {}
    for tag, start, blen in sections:
        if tag in by:
            raise FormatError(
                f"{path}: {tag} #1, file offset {start - 12}: a second {tag} section (at most one allowed)"
            )
        by[tag] = (start, blen)
    for tag in ("LAYT", "DATA"):
        if tag not in by:
            raise FormatError(f"{path}: {tag}: the required section {tag} is missing")
    n_p, _, _ = _read_layt(data, *by["LAYT"], path)
    if "onam" in by:
        _read_onam(data, *by["onam"], path)
    D = 12 + n_p
    start, blen = by["DATA"]
    cur = Cursor(data, start, start + blen, f"{path}: DATA")
    N = cur.u64("N")
    cur.need(4 * N * (D + 3), f"{N} samples of {D} inputs and 3 targets")
    cols = cur.f32s(N * (D + 3), "columns").reshape(D + 3, N)
    cur.done()
    objects = var = None
    if "OBJS" in by:
        start, blen = by["OBJS"]
        cur = Cursor(data, start, start + blen, f"{path}: OBJS")
        off = cur.pos
        n = cur.u64("N")
        if n != N:
            raise cur.fail("N", f"N = {n}, DATA has {N}", off)
        objects = cur.u32s(N, "object ids")
        cur.done()
    if "vari" in by:
        start, blen = by["vari"]
        cur = Cursor(data, start, start + blen, f"{path}: vari")
        off = cur.pos
        n = cur.u64("N")
        if n != N:
            raise cur.fail("N", f"N = {n}, DATA has {N}", off)
        off = cur.pos
        var = cur.f32s(3 * N, "variances").reshape(3, N).T
        if (var < 0).any():
            raise cur.fail("variances", "a variance is negative", off)
        cur.done()
    return Samples(n_p, np.ascontiguousarray(cols[:D].T), np.ascontiguousarray(cols[D:].T), objects, var)


def read_bin_samples_v1(data: bytes, path: str) -> Samples:
    n_p = _v1_header(data, path)
    D = 12 + n_p
    cur = Cursor(data, 32, len(data), f"{path}: format-1 payload")
    off = cur.pos
    pn = cur.u32("n_p")
    if pn != n_p:
        raise cur.fail("n_p", f"payload n_p = {pn}, header says {n_p}", off)
    off = cur.pos
    ncols = _v1_seq_len(cur, "input columns", 8)
    if ncols != D:
        raise cur.fail("input columns", f"{ncols} columns, 12 + n_p = {D} needed", off)
    cols = []
    for c in range(D + 3):
        what = f"input column {c}" if c < D else f"target {'rgb'[c - D]}"
        off = cur.pos
        v, _ = _v1_f32_seq(cur, what)
        if cols and len(v) != len(cols[0]):
            raise cur.fail(what, f"{len(v)} values, the first column has {len(cols[0])}", off)
        cols.append(v)
    off = cur.pos
    opt = cur.u8("object ids option")
    objects = None
    if opt == 1:
        n = _v1_seq_len(cur, "object ids", 4)
        if n != len(cols[0]):
            raise cur.fail("object ids", f"{n} ids for {len(cols[0])} samples", off)
        objects = cur.u32s(n, "object ids")
    elif opt != 0:
        raise cur.fail("object ids option", f"option tag {opt} is neither 0 nor 1", off)
    cur.done()
    A = np.stack(cols, axis=1).astype(F32)
    return Samples(n_p, np.ascontiguousarray(A[:, :D]), np.ascontiguousarray(A[:, D:]), objects, None)


def read_samples(path: str) -> Samples:
    try:
        with open(path, "rb") as f:
            head = f.read(8)
    except OSError as e:
        raise UsageError(f"{path}: cannot read: {e.strerror}")
    if head == SAMPLE_MAGIC:
        with open(path, "rb") as f:
            return read_bin_samples(f.read(), path)
    if head == MODEL_MAGIC:
        raise UsageError(f"{path}: is a model file, not a sample file")
    return read_csv_samples(path)


# ---------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------


def fmt(v) -> str:
    if isinstance(v, np.float32):
        return np.format_float_positional(v, unique=True, trim="0")
    return repr(float(v))


def write_predictions(path: str, s: Samples, pred: np.ndarray) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    if s.header is not None:  # CSV input: the same columns, r,g,b replaced
        w.writerow(s.header)
        ci = [s.col["r"], s.col["g"], s.col["b"]]
        for i, row in enumerate(s.rows):
            row = list(row)
            for c in range(3):
                row[ci[c]] = fmt(pred[i, c])
            w.writerow(row)
    else:  # binary input: the writer's column order
        names = FIXED_NAMES + [f"a{k}" for k in range(s.n_p)]
        header = (["object"] if s.objects is not None else []) + names + ["r", "g", "b"]
        if s.var is not None:
            header += ["var_r", "var_g", "var_b"]
        w.writerow(header)
        for i in range(s.X.shape[0]):
            row = [str(int(s.objects[i]))] if s.objects is not None else []
            row += [fmt(v) for v in s.X[i]] + [fmt(v) for v in pred[i]]
            if s.var is not None:
                row += [fmt(v) for v in s.var[i]]
            w.writerow(row)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(buf.getvalue())
    os.replace(tmp, path)


def rel_l2(pred: np.ndarray, ref: np.ndarray) -> float:
    p = pred.astype(np.float64)
    r = ref.astype(np.float64)
    den = math.sqrt(float((r * r).sum()))
    num = math.sqrt(float(((p - r) ** 2).sum()))
    return num / den if den > 0 else (0.0 if num == 0 else math.inf)


# ---------------------------------------------------------------------------
# Commands
# ---------------------------------------------------------------------------


def load_model(path: str) -> Model:
    try:
        with open(path, "rb") as f:
            data = f.read(MODEL_LIMIT + 1)
    except OSError as e:
        raise UsageError(f"{path}: cannot read: {e.strerror}")
    return parse_model(data, path)


def _short(a: np.ndarray, n: int = 6) -> str:
    vals = [fmt(v) for v in a[:n]]
    return "[" + ", ".join(vals) + (", …" if len(a) > n else "") + "]"


def cmd_inspect(args) -> int:
    m = load_model(args.model)
    cols = m.column_names()
    print(f"{args.model}: RRF model, format {m.version}")
    if m.version == 2:
        print("sections: " + ", ".join(f"{t} @{o} ({n} B)" for t, o, n in m.sections))
        for t, o, n in m.skipped:
            print(f"skipped unknown optional section '{t}' at file offset {o} ({n} bytes)")
    print(f"layout: n_p = {m.n_p}, D = {m.D}: " + " ".join(cols))
    for k in range(m.n_p):
        mean = f": {m.param_meanings[k]}" if m.param_meanings[k] else ""
        print(f"  a{k} = {m.param_names[k]}{mean}")
    if m.names:
        print("object names: " + ", ".join(f"{i} = {n!r}" for i, n in m.names.items()))
    print(f"objects with a model: {len(m.objects)}")
    for oid, obj in m.objects.items():
        nm = f" {obj.name!r}" if obj.name else ""
        print(f"object {oid}{nm}: {len(obj.nodes)} nodes, {len(obj.leaves)} leaves")
        lo = " ".join(
            f"{cols[i]}={fmt(obj.box_min[i])}..{fmt(obj.box_max[i])}"
            for i in range(obj.D)
            if obj.box_min[i] != obj.box_max[i]
        )
        fixed = [
            cols[i] + "=" + fmt(obj.box_min[i]) for i in range(obj.D) if obj.box_min[i] == obj.box_max[i]
        ]
        print(f"  root box: {lo}" + (f"; constant {' '.join(fixed)}" if fixed else ""))

        def walk(ni: int, depth: int) -> None:
            nd = obj.nodes[ni]
            pad = "  " * (depth + 1)
            if nd.kind == 0:
                print(f"{pad}node {ni}: leaf {nd.a}")
            else:
                print(f"{pad}node {ni}: {cols[nd.a]} < {fmt(nd.value)} ? node {nd.below} : node {nd.above}")
                walk(nd.below, depth + 1)
                walk(nd.above, depth + 1)

        if obj.anchor is not None:
            print(f"  view input: the direction toward {_short(obj.anchor)} (VANC), not the given v")
        if len(obj.nodes) <= 64:
            print("  tree:")
            walk(0, 1)
        else:
            nsplit = sum(nd.kind for nd in obj.nodes)
            print(f"  tree: {nsplit} splits (too large to print)")
        for k, lf in enumerate(obj.leaves):
            kept = [cols[i] for i in lf.kept]
            dropped = [cols[i] for i in range(obj.D) if i not in set(int(j) for j in lf.kept)]
            net = " -> ".join([str(len(lf.kept))] + [f"{L.n_out} {ACT_NAMES[L.act]}" for L in lf.layers])
            nw = sum(L.W.size + L.b.size for L in lf.layers)
            print(
                f"  leaf {k}: m = {len(lf.kept)} kept: {' '.join(kept) or '(none)'}"
                + (f"; dropped: {' '.join(dropped)}" if dropped else "")
            )
            print(
                f"    network {net} ({nw} weights and biases); "
                f"output xoffset {_short(lf.out_xoffset)}, gain {_short(lf.out_gain)}; "
                f"outputs {['linear', 'square root (decoded max(u, 0)^2)', 'cube root (decoded max(u, 0)^3)'][lf.encoding]}"
            )
            if obj.stats is not None:
                st = obj.stats[k]

                def pct(e):
                    return "none" if e is None else f"{100 * e:.2f}%"

                print(
                    f"    training: {st.samples} samples ({st.validation_samples} validation), "
                    f"train {pct(st.train_error)}, validation {pct(st.validation_error)}, "
                    f"noise floor {pct(st.noise_floor)}, stop {st.stop}"
                    + (" (budget cut)" if st.budget_cut else "")
                )
    return 0


def _report_eval(pred: np.ndarray, s: Samples) -> None:
    N = pred.shape[0]
    print(f"relative_l2_error: {rel_l2(pred, s.rgb):.6f} ({N} samples)")
    if s.objects is not None:
        for oid in np.unique(s.objects):
            sel = s.objects == oid
            print(
                f"object {int(oid)}: relative_l2_error: {rel_l2(pred[sel], s.rgb[sel]):.6f} ({int(sel.sum())} samples)"
            )


def load_inputs(args):
    """The model and the samples, checked against each other as `rrf eval` does."""
    model = load_model(args.model)
    s = read_samples(args.samples)
    if s.n_p != model.n_p:
        # Part 3 step 1 says Rust's API pads or ignores; `rrf eval` refuses, and so do we.
        raise UsageError(
            f"{args.samples}: {s.n_p} material parameters (n_p), but the model "
            f"{args.model} has {model.n_p}"
        )
    if s.X.shape[0] == 0:
        raise UsageError(f"{args.samples}: the file has no samples")
    try:
        pred = evaluate(model, s.X, s.object_ids(), args.arith, args.tanh)
    except UsageError as e:
        raise UsageError(f"{args.samples}: {e}")
    return model, s, pred


def cmd_eval(args) -> int:
    model, s, pred = load_inputs(args)
    _report_eval(pred, s)
    if args.out:
        write_predictions(args.out, s, pred)
        print(f"{args.out}: {pred.shape[0]} predictions")
    return 0


def cmd_check(args) -> int:
    model, s, pred = load_inputs(args)
    rrf = args.rrf
    if not (os.path.isfile(rrf) and os.access(rrf, os.X_OK)):
        raise UsageError(f"{rrf}: no such executable (the rrf binary: cargo build --release -p rrf-cli)")
    with tempfile.TemporaryDirectory(prefix="read_model-") as tmp:
        out = os.path.join(tmp, "rust.csv")
        base = [rrf, "eval", "--model", args.model, "--samples", args.samples, "--out", out]
        # The exact tanh in the arithmetic --arith emulates (separate for
        # f32 and f64: the reference evaluation).
        tanh = "exact"
        try:
            p = subprocess.run(
                base + ["--tanh", "exact", "--arithmetic", "fused" if args.arith == "f32-fma" else "separate"],
                capture_output=True,
                text=True,
                timeout=args.timeout,
            )
        except OSError as e:
            raise UsageError(f"{rrf}: cannot run: {e.strerror}")
        except subprocess.TimeoutExpired:
            raise UsageError(f"{rrf}: did not finish within {args.timeout} s")
        if p.returncode != 0:
            tail = (p.stderr.strip() or p.stdout.strip()).splitlines()[-3:]
            print(
                f"FAIL: this reader accepts the input but rrf eval exited with {p.returncode}: "
                + " | ".join(tail)
            )
            return 1
        try:
            r = read_csv_samples(out)
        except (FormatError, UsageError) as e:
            print(f"FAIL: cannot read rrf's predictions: {e}")
            return 1
    N = pred.shape[0]
    if r.rgb.shape[0] != N:
        print(f"FAIL: rrf wrote {r.rgb.shape[0]} predictions for {N} samples")
        return 1
    if not np.array_equal(r.object_ids(), s.object_ids()):
        print("FAIL: rrf's predictions have other object ids than the samples")
        return 1
    if r.X.shape[1] < s.X.shape[1] or not np.array_equal(r.X[:, : s.X.shape[1]], s.X, equal_nan=True):
        print("FAIL: rrf's predictions have other inputs than the samples as this reader reads them")
        return 1
    rust = r.rgb.astype(np.float64)
    py = pred.astype(np.float64)
    d = np.abs(py - rust)
    scale = np.maximum(1.0, np.abs(rust))
    rel = d / scale
    rel = np.where(np.isnan(rel), np.inf, rel)
    worst = np.unravel_index(int(np.argmax(rel)), rel.shape)
    i, c = int(worst[0]), int(worst[1])
    line = f", line {s.lines[i]}" if s.lines else ""
    ok = bool((rel <= args.tolerance).all())
    n_bad = int((rel > args.tolerance).sum())
    print(
        f"{args.model} on {args.samples}: {N} samples, format {model.version}, "
        f"arith {args.arith}, rrf tanh {tanh}"
    )
    print(
        f"largest |py - rust| = {float(d.max()) if N else 0.0:.3e}; "
        f"largest |py - rust| / max(1, |rust|) = {float(rel.max()) if N else 0.0:.3e} "
        f"(tolerance {args.tolerance:g})"
    )
    if N:
        print(
            f"worst: sample #{i} (0-based){line}, object {int(s.object_ids()[i])}, {'rgb'[c]}: "
            f"py {float(py[i, c])!r} rust {float(rust[i, c])!r}"
        )
    print("OK" if ok else f"FAIL: {n_bad} components outside the tolerance")
    return 0 if ok else 1


TANH_HELP = (
    "exact: numpy.tanh in float64 (rounded to f32 in the f32 modes); libm: the C "
    "library's tanhf through ctypes, f32 modes only (reproduces Rust bit for bit "
    "where Rust's f32::tanh is the same tanhf)"
)


def _check_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="read_model.py --check", description="compare this reader's evaluation with `rrf eval`"
    )
    p.add_argument("--check", action="store_true", required=True)
    p.add_argument("--model", required=True)
    p.add_argument("--samples", required=True)
    p.add_argument("--rrf", required=True, help="path to the rrf binary")
    p.add_argument("--tolerance", type=float, default=1e-6)
    p.add_argument("--arith", choices=["f32", "f32-fma", "f64"], default="f32")
    p.add_argument("--tanh", choices=["exact", "libm"], default="exact", help=TANH_HELP)
    p.add_argument("--timeout", type=float, default=600.0, help="seconds allowed to rrf eval")
    return p


def _main_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="read_model.py",
        description="Independent reader of RRF model files, from docs/model-format.md. "
        "Also: read_model.py --check --model M --samples S --rrf RRF [--tolerance T].",
    )
    sub = p.add_subparsers(dest="cmd", required=True)
    pi = sub.add_parser("inspect", help="describe a model file")
    pi.add_argument("model")
    pe = sub.add_parser("eval", help="evaluate a model on a sample file")
    pe.add_argument("--model", required=True)
    pe.add_argument("--samples", required=True)
    pe.add_argument("--out")
    pe.add_argument(
        "--arith",
        choices=["f32", "f32-fma", "f64"],
        default="f32",
        help="f32 rounding after every operation with separate (default) or fused "
        "multiply-adds, or float64",
    )
    pe.add_argument("--tanh", choices=["exact", "libm"], default="exact", help=TANH_HELP)
    return p


def main(argv: list | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        if "--check" in argv:
            args = _check_parser().parse_args(argv)
        else:
            args = _main_parser().parse_args(argv)
        if getattr(args, "tanh", "exact") == "libm" and args.arith == "f64":
            raise UsageError("--tanh libm is for the f32 modes (--arith f32 or f32-fma)")
        if "--check" in argv:
            return cmd_check(args)
        return cmd_inspect(args) if args.cmd == "inspect" else cmd_eval(args)
    except (FormatError, UsageError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except MemoryError:
        print("error: out of memory", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # e.g. `inspect ... | head`
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except OSError:
            pass
        return 1
    except Exception as e:  # never a traceback for a bad file
        print(f"error: internal error of the reader ({type(e).__name__}: {e})", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
