#!/usr/bin/env python3
"""Module dependency loops inside a Rust library crate.

Reads `SRC/lib.rs` and every module file under SRC, resolves each `crate::…`
path (in `use` declarations and in code, outside `#[cfg(test)]` blocks) to
the top-level module that defines the item — directly (`crate::kernel::Isa`)
or through a re-export in lib.rs (`crate::Leaf`, `crate::model::Leaf`) — and
prints the strongly connected components of more than one module of that
graph: the module loops. Exit status 0 when there is none, 1 when there is,
2 on bad input.

    python3 tools/module_graph.py rrf-core/src [--print]

`--print` also prints every edge. Standard library only; `.ci/run` runs it
for the library crates. It is a text scan, not a Rust parser: macros that
build paths, or `crate::` in strings, are not seen.
"""

import argparse
import re
import sys
from pathlib import Path


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(line.split("//")[0] for line in text.splitlines())


def without_tests(text):
    """Drops `#[cfg(test)]` items (a `mod tests { … }` block or one item)."""
    out, i = [], 0
    while True:
        j = text.find("#[cfg(test)]", i)
        if j < 0:
            out.append(text[i:])
            return "".join(out)
        out.append(text[i:j])
        k = text.find("{", j)
        semi = text.find(";", j)
        if k < 0 or (0 <= semi < k):
            i = semi + 1
            continue
        depth = 0
        for m in range(k, len(text)):
            if text[m] == "{":
                depth += 1
            elif text[m] == "}":
                depth -= 1
                if depth == 0:
                    i = m + 1
                    break
        else:
            return "".join(out)


def top_module(src, path):
    rel = path.relative_to(src)
    first = rel.parts[0]
    return first[:-3] if first.endswith(".rs") else first


def use_items(text):
    """(path, name) for every item of every `use crate::…;` (nested braces flattened)."""
    items = []
    for m in re.finditer(r"\bpub(?:\([a-z]+\))?\s+use\s+crate::([^;]+);|\buse\s+crate::([^;]+);", text):
        body = (m.group(1) or m.group(2)).replace("\n", " ")
        items.extend(expand("", body))
    return items


def expand(prefix, body):
    body = body.strip()
    if "{" not in body:
        path = prefix + body.split(" as ")[0].strip()
        return [path]
    head, rest = body.split("{", 1)
    inner = rest.rsplit("}", 1)[0]
    parts, depth, cur = [], 0, ""
    for c in inner:
        if c == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += c == "{"
        depth -= c == "}"
        cur += c
    parts.append(cur)
    out = []
    for p in parts:
        if p.strip():
            out.extend(expand(prefix + head.strip(), p))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", type=Path)
    ap.add_argument("--print", action="store_true", help="print every edge")
    args = ap.parse_args()
    src = args.src
    lib = src / "lib.rs"
    if not lib.is_file():
        print(f"{lib}: not found", file=sys.stderr)
        return 2
    files = [p for p in src.rglob("*.rs") if p != lib]
    modules = {top_module(src, p) for p in files}
    lib_text = strip_comments(lib.read_text())
    # Names re-exported by lib.rs, and by its inline modules: name -> defining module.
    exported = {}
    paths = use_items(lib_text)
    for m in re.finditer(r"\bpub\s+use\s+([a-z_][a-z0-9_]*)::([^;]+);", lib_text):
        if m.group(1) != "crate":
            paths.extend(expand(m.group(1) + "::", m.group(2).replace("\n", " ")))
    for path in paths:
        parts = path.split("::")
        if parts[0] in modules and parts[-1] != "self":
            exported[parts[-1]] = parts[0]
    edges = {}
    for p in files:
        here = top_module(src, p)
        text = without_tests(strip_comments(p.read_text()))
        if p.parent == src or p.name == "mod.rs" and p.parent.parent == src:
            # In a top-level module, `super::` is the crate root.
            text = re.sub(r"\bsuper::", "crate::", text)
        refs = set(re.findall(r"\bcrate::((?:[A-Za-z_][A-Za-z0-9_]*::)*[A-Za-z_][A-Za-z0-9_]*)", text))
        refs.update(use_items(text))
        for r in refs:
            parts = [x for x in r.split("::") if x and x != "self" and not x.startswith("{")]
            if not parts:
                continue
            if parts[0] in modules:
                target = parts[0]
            else:
                target = exported.get(parts[-1]) or exported.get(parts[0])
            if target and target != here:
                edges.setdefault(here, set()).add(target)
    if args.print:
        for a in sorted(edges):
            print(f"{a} -> {', '.join(sorted(edges[a]))}")
    # Tarjan's strongly connected components.
    index, low, stack, on, comps = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            comps.append(comp)

    sys.setrecursionlimit(10000)
    for v in sorted(modules):
        if v not in index:
            visit(v)
    loops = [sorted(c) for c in comps if len(c) > 1]
    for c in loops:
        print(f"{src}: module loop: {' <-> '.join(c)}")
    if not loops:
        print(f"{src}: {len(modules)} modules, {sum(len(e) for e in edges.values())} dependencies, no loop")
    return 1 if loops else 0


if __name__ == "__main__":
    sys.exit(main())
