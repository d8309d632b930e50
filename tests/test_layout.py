"""The architecture's rules, checked on the source tree (issue: one architecture step).

No import circles between modules (function-level imports count), no module over 700 lines, no
function over 150 lines, no private name imported from another module, no docstring or comment
citing a file the repository lacks, and the examples folder shadows no package.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("stability", "robots", "planner")
MAX_MODULE_LINES = 700
MAX_FUNCTION_LINES = 150


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, list[str]]]:
    """(module imported, names imported from it) for every import statement, nested ones too."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_pkg = path.name == "__init__.py"
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = name.split(".") if is_pkg else name.split(".")[:-1]
                pkg = pkg[: len(pkg) - (node.level - 1)]
                base = ".".join([*pkg, base] if base else pkg)
            out.append((base, [a.name for a in node.names]))
    return out


def _edges() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for name, path in MODULES.items():
        for base, names in _imports(name, path):
            targets = [f"{base}.{n}" for n in names if f"{base}.{n}" in MODULES]
            if len(targets) < len(names) or not names:
                targets.append(base)
            for t in targets:
                if t in MODULES and t != name:
                    graph[name].add(t)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_circles() -> None:
    # A package's __init__ re-exports its modules; an import of the package's public names from
    # outside it is an edge to the __init__ only, so only real module-to-module circles remain.
    graph = _edges()
    cycles = _cycles(graph)
    assert not cycles, "import circles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_layers() -> None:
    """stability imports neither robots nor planner; robots does not import planner or stability."""
    bad = []
    for name, path in MODULES.items():
        top = name.split(".")[0]
        for base, _ in _imports(name, path):
            other = base.split(".")[0]
            if top == "stability" and other in ("robots", "planner"):
                bad.append(f"{name} imports {base}")
            if top == "robots" and other in ("planner", "stability"):
                bad.append(f"{name} imports {base}")
    assert not bad, "; ".join(bad)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_and_function_sizes(name: str) -> None:
    path = MODULES[name]
    text = path.read_text(encoding="utf-8")
    assert text.count("\n") <= MAX_MODULE_LINES, f"{path}: over {MAX_MODULE_LINES} lines"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            n = (node.end_lineno or node.lineno) - node.lineno + 1
            assert n <= MAX_FUNCTION_LINES, f"{path}:{node.lineno} {node.name}: {n} lines"


def test_no_private_name_crosses_modules() -> None:
    bad = []
    for name, path in MODULES.items():
        for base, names in _imports(name, path):
            if base.split(".")[0] not in PACKAGES:
                continue
            for n in names:
                if n.startswith("_") and not n.startswith("__"):
                    bad.append(f"{name}: from {base} import {n}")
    assert not bad, "; ".join(bad)


def test_no_reference_to_files_outside_the_repository() -> None:
    pattern = re.compile(r"\b(MATH|DESIGN|NOTES|STYLE)\.md\b|\.\./shared")
    bad = []
    others = [
        *ROOT.glob("tests/**/*.py"),
        *ROOT.glob("benchmarks/*.py"),
        *ROOT.glob("examples/*.py"),
    ]
    for path in [*MODULES.values(), *others, *ROOT.glob("docs/*.md"), ROOT / "README.md"]:
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if pattern.search(line):
                bad.append(f"{path.relative_to(ROOT)}:{i}")
    assert not bad, "cites a file the repository lacks: " + ", ".join(bad)


def test_no_example_folder_is_named_like_a_package() -> None:
    clashes = [p.name for p in (ROOT / "examples").iterdir() if p.is_dir() and p.name in PACKAGES]
    assert not clashes, f"examples/{clashes[0]} shadows the {clashes[0]} package for the scripts"
