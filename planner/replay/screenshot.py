"""Screenshots of replay pages in headless Chromium (Debian's package, driven by Playwright).

Used by the browser tests and to make the pictures in docs/img. Never downloads a browser:
``find_chromium()`` looks for a system chromium and returns None when there is none.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

CHROMIUM_ARGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def find_chromium() -> str | None:
    """Path of a system chromium, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


@contextmanager
def browser(executable: str | None = None) -> Iterator[Any]:
    """A headless Chromium (Playwright ``Browser``) with a fresh profile, closed on exit."""
    from playwright.sync_api import sync_playwright

    exe = executable or find_chromium()
    if exe is None:
        raise RuntimeError("no chromium found (install Debian's chromium package)")
    with tempfile.TemporaryDirectory(prefix="crawlstance-chromium-") as profile:
        with sync_playwright() as pw:
            # A persistent context is how Playwright takes a --user-data-dir.
            ctx = pw.chromium.launch_persistent_context(
                profile,
                executable_path=exe,
                headless=True,
                args=list(CHROMIUM_ARGS),
                viewport={"width": 960, "height": 640},
            )
            try:
                yield ctx
            finally:
                ctx.close()


def open_replay(ctx: Any, html: str | Path, timeout_ms: float = 60_000) -> Any:
    """Open a replay page from file:// and wait until every command is applied."""
    page = ctx.new_page()
    page.goto(Path(html).resolve().as_uri(), timeout=timeout_ms)
    page.wait_for_function("window.crawlstanceReady === true", timeout=timeout_ms)
    return page


def shoot(page: Any, path: str | Path, t: float | None = None, hide: Sequence[str] = ()) -> Path:
    """Screenshot the page at animation time ``t`` (seconds; None: as it is), with the scene
    paths in ``hide`` made invisible (for example ``/meshcat/crawlstance/robot``)."""
    for p in hide:
        page.evaluate(
            "p => { viewer.set_property(p.split('/').filter(s => s), 'visible', false); }", p
        )
    if t is not None:
        page.evaluate("t => window.crawlstanceSeek(t)", t)
    page.evaluate("() => { viewer.render(); }")
    page.wait_for_timeout(100)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(out))
    for p in hide:
        page.evaluate(
            "p => { viewer.set_property(p.split('/').filter(s => s), 'visible', true); }", p
        )
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m planner.replay.screenshot page.html out.png [--t SECONDS] [--size WxH]``."""
    import argparse

    p = argparse.ArgumentParser(
        prog="python -m planner.replay.screenshot", description=main.__doc__
    )
    p.add_argument("html")
    p.add_argument("png")
    p.add_argument("--t", type=float, default=None, help="animation time (s); default: as loaded")
    p.add_argument("--size", default="960x640", help="viewport WxH in pixels")
    args = p.parse_args(argv)
    w, h = (int(v) for v in args.size.lower().split("x"))
    with browser() as ctx:
        page = open_replay(ctx, args.html)
        page.set_viewport_size({"width": w, "height": h})
        page.evaluate("() => { window.dispatchEvent(new Event('resize')); }")
        errors = page.evaluate("window.crawlstanceErrors")
        shoot(page, args.png, args.t)
    print(f"wrote {args.png}" + (f" ({len(errors)} commands failed: {errors})" if errors else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
