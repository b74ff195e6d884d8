"""Longest import chain among the project's own modules (saa_core, study, reports), read from the source with ast.

    python scripts/import_depth.py [REPO_ROOT]

Every import counts, at module level or inside a function (a deferred import is still a dependency); a package's
``__init__`` is not a step. Prints the chain and any pair of modules that import each other. Issue #13 measured
10 edges with the aircraft/autopilot cycle at commit 1843474, 9 edges and no cycle after it."""

import ast
import sys
from functools import cache
from pathlib import Path

ROOT = Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
PACKAGES = ("saa_core", "study", "reports")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


modules = {module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def resolve(name: str) -> str | None:
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def imports(mod: str) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(modules[mod].read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        else:
            continue
        for n in names:
            r = resolve(n)
            if r and r != mod and not modules[r].name == "__init__.py":
                out.add(r)
    return out


graph = {m: imports(m) for m in modules}
cycles = []


@cache
def chain(mod: str, stack: tuple = ()) -> tuple:
    best = (mod,)
    for dep in graph[mod]:
        if dep in stack or dep == mod:
            cycles.append((mod, dep))
            continue
        c = chain(dep, stack + (mod,))
        if len(c) + 1 > len(best):
            best = (mod,) + c
    return best


longest = max((chain(m) for m in modules), key=len)
print(f"{ROOT.name}: longest import chain {len(longest)} modules ({len(longest) - 1} edges)")
print("  " + " -> ".join(longest))
cyc = sorted({tuple(sorted(c)) for c in cycles})
print(f"  import cycles (module pairs): {cyc}")
