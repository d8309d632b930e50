"""The ``crawlstance`` command line: ``main`` and one module a sub-command."""

from planner.cli.main import main

__all__ = ["main"]
