"""Sweeps: many plans over a grid or a sample of robots, terrains, goals, margins and region
methods, on local processes or a Ray cluster, into one Parquet table (docs/sweep.md)."""

from planner.sweep.cell import CellOptions, prepare, run_cell
from planner.sweep.run import SweepResult, run_sweep
from planner.sweep.spec import Cell, SweepSpec, cell_id, load_spec, parse_spec
from planner.sweep.table import COLUMNS, TIMING, ResultTable, read_results, schema
from planner.sweep.verify import Verification, verify_plan

__all__ = [
    "COLUMNS",
    "TIMING",
    "Cell",
    "CellOptions",
    "ResultTable",
    "SweepResult",
    "SweepSpec",
    "Verification",
    "cell_id",
    "load_spec",
    "parse_spec",
    "prepare",
    "read_results",
    "run_cell",
    "run_sweep",
    "schema",
    "verify_plan",
]
