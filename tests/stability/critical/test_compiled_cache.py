"""The loader and the kernel cache: a cold cache never makes a call wait (the numpy reference
answers the same certified region while the kernels compile in a background process, after
which the compiled kernels answer); the kernels depend on no numpy-reference module; the exact
method's modules and the kernel modules import each other in no circle."""

from __future__ import annotations

import ast
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from stability.errors import InputError
from stability.geometry import hausdorff

ROOT = Path(__file__).resolve().parents[3]
STANCE = ROOT / "examples" / "stances" / "ii_uneven_mu0.2.json"

_CALL = f"""
import json, sys, time
t0 = time.perf_counter()
from stability import load_stance
from stability.critical import critical_region
from stability._numba import loader
r = critical_region(load_stance({str(STANCE)!r}), 1e-5)
print(json.dumps({{"seconds": time.perf_counter() - t0, "method": r.method,
                  "tolerance": r.tolerance, "vertices": r.vertices.tolist(),
                  "compiled": loader.critical_pipeline() is not None}}))
"""


def _call(env: dict[str, str]) -> tuple[dict, str]:
    out = subprocess.run(
        [sys.executable, "-c", _CALL], env=env, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1]), out.stderr


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def test_cold_cache_answers_at_once_and_compiles_in_the_background(tmp_path):
    """First call on an empty numba cache: the numpy reference answers (far sooner than the
    compilation takes), a background ``python -m stability._numba.warm`` compiles; once it is
    done, the next process answers with the compiled pipeline. Both regions are certified and
    within the sum of their tolerances of each other and of the conic method's region."""
    from stability import load_stance
    from stability.socp import socp_region

    env = {k: v for k, v in os.environ.items() if k != "CRAWLSTANCE_NO_NUMBA"}
    env.update(NUMBA_CACHE_DIR=str(tmp_path), CRAWLSTANCE_NUMBA="background")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH", "")) if p)
    cold, err = _call(env)
    locks = list(tmp_path.rglob("crawlstance-warm.lock"))
    pid = int(locks[0].read_text() or 0) if locks else 0
    try:
        assert not cold["compiled"]
        assert cold["method"] == "exact-critical" and cold["tolerance"] <= 1e-5
        assert cold["seconds"] < 30.0  # compiling takes minutes of CPU on this machine
        assert locks, "no background compilation was started"
        assert "in the background" in err
        assert pid > 0
        deadline = time.monotonic() + 1200.0
        while _alive(pid) and time.monotonic() < deadline:
            time.sleep(2.0)
        assert not _alive(pid), "the background compilation did not finish"
        assert not locks[0].exists(), "the background compilation failed (its lock is kept)"
    finally:
        if pid and _alive(pid):
            os.kill(pid, signal.SIGTERM)  # (the warm process this test started)
    assert list(tmp_path.rglob("crawlstance-warm.sha1")), "no warm marker written"
    warm, err = _call(env)
    assert warm["compiled"], err
    assert warm["method"] == "exact-critical" and warm["tolerance"] <= 1e-5
    a, b = np.array(cold["vertices"]), np.array(warm["vertices"])
    assert hausdorff(a, b) <= cold["tolerance"] + warm["tolerance"] + 1e-12
    ref = socp_region(load_stance(STANCE), 1e-6)
    for r in (cold, warm):
        assert hausdorff(np.array(r["vertices"]), ref.vertices) <= r["tolerance"] + 1e-6 + 1e-9


def test_modes(monkeypatch):
    from stability._numba import loader

    monkeypatch.setenv("CRAWLSTANCE_NUMBA", "off")
    assert loader.critical_pipeline() is None and loader.polyhedral_kernels() is None
    monkeypatch.setenv("CRAWLSTANCE_NUMBA", "sometimes")
    with pytest.raises(InputError, match="CRAWLSTANCE_NUMBA"):
        loader.mode()
    monkeypatch.setenv("CRAWLSTANCE_NUMBA", "sync")
    monkeypatch.setenv("CRAWLSTANCE_NO_NUMBA", "1")
    assert loader.mode() == "off"


def _imports(path: Path) -> set[str]:
    """Every module a file imports, at any level (function-level imports count)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return out


def _module(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


AREA = sorted((ROOT / "stability" / "critical").glob("*.py")) + sorted(
    (ROOT / "stability" / "_numba").glob("*.py")
)


def test_kernels_import_only_the_constants_and_their_siblings():
    """Editing the numpy reference keeps numba's cache: the kernels depend on no other module
    of the package (numba checks a cached kernel against its own file only)."""
    for name in ("linalg", "critical_kernels", "critical_setup", "critical_pipeline"):
        path = ROOT / "stability" / "_numba" / f"{name}.py"
        ours = {m for m in _imports(path) if m.startswith("stability")}
        allowed = {
            m
            for m in ours
            if m.startswith(("stability.critical.constants", "stability._numba."))
            or m == "stability._numba"
        }
        assert ours == allowed, (name, ours - allowed)
        deps = {m.split(".")[2] for m in ours if m.startswith("stability._numba.")}
        from stability._numba.cache import KERNEL_MODULES

        assert deps <= set(KERNEL_MODULES) | {"cache"}, (name, deps)


def test_no_import_circles_in_the_exact_method_and_the_kernels():
    modules = {_module(p): p for p in AREA}
    graph = {}
    for mod, path in modules.items():
        deps = set()
        for m in _imports(path):
            while m and m not in modules:
                m = m.rpartition(".")[0]
            if m and m != mod:
                deps.add(m)
        graph[mod] = deps
    # A package's __init__ importing its own sub-modules is not a circle.
    state: dict[str, int] = {}

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for n in graph[m]:
            if m.startswith(n + ".") or n.startswith(m + "."):
                continue  # package <-> its own module
            if state.get(n) == 1:
                raise AssertionError(" -> ".join([*stack, m, n]))
            if n not in state:
                visit(n, [*stack, m])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [])


def test_no_module_over_700_lines_and_no_function_over_150():
    """(The exact method and the kernel machinery; the polyhedral kernels are another area's.)"""
    for path in (p for p in AREA if p.name != "polyhedral.py"):
        text = path.read_text()
        assert len(text.splitlines()) <= 700, path.name
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = (node.end_lineno or node.lineno) - node.lineno + 1
                assert n <= 150, (path.name, node.name, n)
