#!/usr/bin/env python3
"""Fails if the modules of a library crate import each other in a circle.

For every `.rs` file of each crate's `src/` (tests excluded: everything from the first
`#[cfg(test)]` on), the modules it names through `crate::a::b` or `super::a` outside comments
are its dependencies; a module's own ancestors and descendants do not count (a parent declares
its children, a child may use its parent's items). A circle of two or more modules (a strongly
connected component of that graph) is an error, listed with the files.

Usage: scripts/check_module_cycles.py [CRATE_SRC_DIR ...] (default: every workspace crate's src/).
"""

import os
import re
import sys
from pathlib import Path

CRATES = ["models/src", "plant/src", "control/src", "sim/src", "scripting/src", "recorder/src", "plot/src",
          "fmu/src", "fmu/fmus/src", "cli/src", "python/src", "testutil/src", "tests/src"]


def modules(src: Path) -> dict[str, Path]:
    """Module path (`a::b`; the crate root is "") of every .rs file below `src`."""
    found = {}
    for path in sorted(src.rglob("*.rs")):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] in ("mod", "lib", "main"):
            parts = parts[:-1]
        found["::".join(parts)] = path
    return found


def code_of(path: Path) -> str:
    text = path.read_text()
    cut = text.find("#[cfg(test)]")
    text = text if cut < 0 else text[:cut]
    return "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("//"))


def related(a: str, b: str) -> bool:
    return a == "" or b == "" or a.startswith(b + "::") or b.startswith(a + "::")


def graph(src: Path) -> tuple[dict[str, set[str]], dict[str, Path]]:
    mods = modules(src)
    edges = {}
    for m, path in mods.items():
        code, deps = code_of(path), set()
        for ref in re.findall(r"\bcrate::([a-z_][a-z0-9_]*(?:::[a-z_][a-z0-9_]*)*)", code):
            parts = ref.split("::")
            for k in range(len(parts), 0, -1):
                if "::".join(parts[:k]) in mods:
                    deps.add("::".join(parts[:k]))
                    break
        parent = "::".join(m.split("::")[:-1])
        for name in re.findall(r"\bsuper::([a-z_][a-z0-9_]*)", code):
            sibling = f"{parent}::{name}" if parent else name
            if sibling in mods:
                deps.add(sibling)
        edges[m] = {d for d in deps if not related(m, d)}
    return edges, mods


def circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    sys.setrecursionlimit(10_000)

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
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

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def main() -> int:
    root = Path(__file__).resolve().parent.parent
    dirs = [Path(d) for d in sys.argv[1:]] or [root / c for c in CRATES]
    failed = False
    for src in dirs:
        if not src.is_dir():
            print(f"check_module_cycles: no such directory {src}", file=sys.stderr)
            return 2
        edges, mods = graph(src)
        for comp in circles(edges):
            failed = True
            files = ", ".join(os.path.relpath(mods[m], root) for m in comp)
            uses = "; ".join(f"{m} uses {', '.join(sorted(edges[m] & set(comp)))}" for m in comp)
            print(f"import circle in {os.path.relpath(src, root)}: {files} ({uses})", file=sys.stderr)
    if not failed:
        print(f"no import circles in {len(dirs)} crates")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
