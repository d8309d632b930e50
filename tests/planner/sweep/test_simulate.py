"""A sweep with the whole-robot simulation on (`crawlstance sweep --simulate`): the row carries
the simulated columns, and they agree with running the cell's plan through
``planner.sim.execute.simulate_plan`` directly, here, outside the sweep's worker."""

from __future__ import annotations

import pytest

from planner.cli.main import main
from planner.sim.execute import simulate_plan
from planner.sweep import read_results
from stability.io import read_json


@pytest.mark.slow
def test_a_simulated_sweep_row_agrees_with_simulate_plan(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text('robots = ["solo12"]\ngoals = [[0.1, 0.0]]\n')  # one flat 0.1 m walk
    out = tmp_path / "out"
    args = ["sweep", str(spec), "--out", str(out), "--simulate", "--plans", "--workers", "1"]
    assert main([*args, "--quiet", "--no-summary"]) == 0
    (row,) = read_results(out).to_pylist()
    assert row["status"] == "reached" and row["error"] is None, row
    assert row["simulated"] is True and row["sim_seconds"] > 0
    report = simulate_plan(read_json(out / row["plan_file"]))
    assert row["sim_fell"] is report.fell
    assert row["sim_max_slip_mm"] == pytest.approx(max(report.max_slip_mm.values()), rel=1e-9)
    assert report.fell is False  # a 0.1 m crawl on flat ground walks
