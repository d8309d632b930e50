"""The ``crawlstance`` command line: ``main`` and one module a sub-command."""

from planner.cli.main import UserError, main

__all__ = ["UserError", "main"]
