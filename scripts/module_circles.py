#!/usr/bin/env python3
"""Import circles between the modules of each crate (issue 33; docs/design.md#crates-issue-33).

Cargo already forbids a circle between crates; inside a crate only this check does. For every
workspace crate it reads the non-test code of each module (a file's text before its first
`#[cfg(test)]`, comment lines left out), takes every `crate::a::b` and `super::a` path as an
arrow to the longest module it names, and prints the modules, the arrows and each strongly
connected component of more than one module. Exits 1 when a crate has one.

    python3 scripts/module_circles.py            # every crate of the workspace
    python3 scripts/module_circles.py io study   # some crates (their folders)
    python3 scripts/module_circles.py --root ../other-checkout pipeline fmu
"""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CRATES = ["core", "io", "study", "figures", "pipeline", "fmu", "python", "xtask"]


def module_name(src: str, path: str) -> str:
    parts = os.path.relpath(path, src)[: -len(".rs")].split(os.sep)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return "::".join(parts) or "crate"


def graph_of(root: str, crate: str):
    src = os.path.join(root, crate, "src")
    mods = {}
    for d, _, files in os.walk(src):
        for f in files:
            if f.endswith(".rs"):
                mods[module_name(src, os.path.join(d, f))] = os.path.join(d, f)
    graph = {m: set() for m in mods}
    for m, path in mods.items():
        text = open(path, encoding="utf-8").read().split("#[cfg(test)]")[0]
        code = "\n".join(l for l in text.split("\n") if not l.lstrip().startswith("//"))
        parent = m.rsplit("::", 1)[0] if "::" in m else ""
        refs = set(re.findall(r"crate::([a-z_0-9]+(?:::[a-z_0-9]+)*)", code))
        refs |= {f"{parent}::{r}" if parent else r for r in re.findall(r"super::([a-z_0-9]+)", code)}
        for r in refs:
            parts = r.split("::")
            for k in range(len(parts), 0, -1):
                target = "::".join(parts[:k])
                if target in mods:
                    # A module's own items and its parents' re-exports are not arrows.
                    if target != m and not m.startswith(target + "::"):
                        graph[m].add(target)
                    break
    return graph


def circles(graph):
    """Tarjan's strongly connected components with more than one module."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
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
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10_000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def main() -> int:
    args, root = sys.argv[1:], ROOT
    if args[:1] == ["--root"]:
        root, args = args[1], args[2:]
    found = 0
    for crate in args or CRATES:
        g = graph_of(root, crate)
        c = circles(g)
        found += len(c)
        arrows = sum(len(v) for v in g.values())
        shown = "; ".join(" ↔ ".join(x) for x in c) or "none"
        print(f"{crate}: {len(g)} modules, {arrows} arrows, circles: {shown}")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
