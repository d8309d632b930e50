"""Run every benchmark script in benchmarks/ (each ``bench_*.py``) one after the other.

    .venv/bin/python benchmarks/run_all.py [name ...]     # e.g. run_all.py stability robots

Each script runs in its own process (imports and caches do not leak between them) and prints
markdown; this runner prints a header per script and exits non-zero if any script failed.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv: list[str]) -> int:
    scripts = sorted(HERE.glob("bench_*.py"))
    if argv:
        wanted = {a.removeprefix("bench_").removesuffix(".py") for a in argv}
        scripts = [s for s in scripts if s.stem.removeprefix("bench_") in wanted]
        if not scripts:
            print(f"no benchmark matches {' '.join(argv)}", file=sys.stderr)
            return 2
    failed = []
    for script in scripts:
        print(f"\n<!-- {script.name} -->\n", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call([sys.executable, str(script)], cwd=HERE.parent)
        print(f"\n<!-- {script.name}: exit {rc}, {time.perf_counter() - t0:.0f} s -->", flush=True)
        if rc != 0:
            failed.append(script.name)
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
