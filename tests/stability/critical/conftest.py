"""The tests of the exact method run the compiled kernels synchronously (compiling them when
needed) instead of the default background compilation, so that they test the compiled path."""

from __future__ import annotations

import os

os.environ.setdefault("CRAWLSTANCE_NUMBA", "sync")
