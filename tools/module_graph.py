#!/usr/bin/env python3
"""Module dependency loops inside a Rust crate.

Two levels are checked:

- the crate's top-level modules: every `crate::…` path (in `use`
  declarations and in code, outside `#[cfg(test)]` blocks; `super::` in a
  top-level module means the same) is resolved to the top-level module that
  defines the item, directly (`crate::kernel::Isa`) or through a re-export
  in the crate root (`crate::Leaf`, `crate::model::Leaf`);
- inside every directory module (`src/a/mod.rs` or `src/a.rs` with `src/a/`):
  its children and the parent file itself. A child depends on a sibling it
  names (`super::sibling::…`, or an item the parent re-exports from it) and
  on the parent for items the parent defines; the parent depends on a child
  its own code uses (re-exporting a child's items, as a crate root does, is
  not a dependency).

It prints the strongly connected components of more than one module at
either level: the module loops. Exit status 0 when there is none, 1 when
there is, 2 on bad input. The crate root (`lib.rs` or `main.rs`) is not a
node: it only declares and re-exports.

    python3 tools/module_graph.py rrf-core/src [--print]

`--print` also prints every edge. Standard library only; `.ci/run` runs it
for every crate. It is a text scan, not a Rust parser: macros that build
paths, or `crate::` in strings, are not seen.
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
    lib = next((src / n for n in ("lib.rs", "main.rs") if (src / n).is_file()), None)
    if lib is None:
        print(f"{src}: no lib.rs or main.rs", file=sys.stderr)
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
    loops = [f"{src}: module loop: {' <-> '.join(c)}" for c in cycles(sorted(modules), edges)]
    inner_modules = inner_edges = 0
    for parent, children, inner in nested(src, lib):
        inner_modules += len(children)
        inner_edges += sum(len(e) for e in inner.values())
        if args.print:
            for a in sorted(inner):
                print(f"{parent}::{a} -> {', '.join(sorted(inner[a]))}")
        loops += [f"{src}: module loop in {parent}: {' <-> '.join(c)}" for c in cycles(children, inner)]
    for line in loops:
        print(line)
    if not loops:
        print(
            f"{src}: {len(modules)} modules, {sum(len(e) for e in edges.values())} dependencies, "
            f"{inner_modules} submodules, {inner_edges} dependencies among them, no loop"
        )
    return 1 if loops else 0


def cycles(nodes, edges):
    """The strongly connected components of more than one node (Tarjan)."""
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
    for v in nodes:
        if v not in index:
            visit(v)
    return [sorted(c) for c in comps if len(c) > 1]


def nested(src, root):
    """(parent path, nodes, edges) for every directory module under src."""
    for d in sorted(p for p in src.rglob("*") if p.is_dir()):
        parent = d / "mod.rs" if (d / "mod.rs").is_file() else d.with_suffix(".rs")
        if not parent.is_file():
            continue
        kids = {}
        for p in d.iterdir():
            if p.suffix == ".rs" and p.name != "mod.rs":
                kids[p.stem] = p
            elif p.is_dir() and ((p / "mod.rs").is_file() or p.with_suffix(".rs").is_file()):
                kids.setdefault(p.name, p / "mod.rs" if (p / "mod.rs").is_file() else p.with_suffix(".rs"))
        if not kids:
            continue
        ptext = without_tests(strip_comments(parent.read_text()))
        # Items the parent re-exports from a child: name -> child.
        reexported = {}
        for m in re.finditer(r"\buse\s+(?:self::)?([a-z_][a-z0-9_]*)::([^;]+);", ptext):
            if m.group(1) in kids:
                for path in expand("", m.group(2).replace("\n", " ")):
                    reexported[path.split("::")[-1]] = m.group(1)
        defined = set(re.findall(r"\b(?:fn|struct|enum|const|static|type|trait)\s+([A-Za-z_][A-Za-z0-9_]*)", ptext))
        edges = {}
        code = re.sub(r"(?m)^\s*(?:pub(?:\([a-z]+\))?\s+)?(?:use|mod)\b[^;]*;", "", ptext)
        for kid in kids:
            if re.search(r"(?<![A-Za-z0-9_:])" + kid + r"::", code):
                edges.setdefault("mod", set()).add(kid)
        for kid, path in kids.items():
            text = without_tests(strip_comments(path.read_text()))
            names = set()
            for m in re.finditer(r"\bsuper::((?:[A-Za-z_][A-Za-z0-9_]*::)*[A-Za-z_][A-Za-z0-9_]*)", text):
                names.add(m.group(1))
            for m in re.finditer(r"\buse\s+super::\{([^;]*)\};", text):
                names.update(p for p in expand("", m.group(1).replace("\n", " ")))
            for n in names:
                first, last = n.split("::")[0], n.split("::")[-1]
                if first in kids and first != kid:
                    edges.setdefault(kid, set()).add(first)
                elif last in reexported and reexported[last] != kid:
                    edges.setdefault(kid, set()).add(reexported[last])
                elif last in defined or first in defined:
                    edges.setdefault(kid, set()).add("mod")
        yield parent.relative_to(src), ["mod"] + sorted(kids), edges


if __name__ == "__main__":
    sys.exit(main())
