"""``crawlstance region``: outputs and error paths, through the real entry point."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from planner.cli import main
from stability import FeasibleRegion

ROOT = Path(__file__).resolve().parents[3]
STANCES = sorted((ROOT / "examples" / "stances").glob("*.json"))


def run(args, capsys):
    code = main(["region", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


def write(tmp_path, text, name="s.json"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("method", ["exact", "polyhedral", "outer"])
def test_json_output_is_a_valid_region(method, capsys):
    stance = ROOT / "examples" / "stances" / "iii_uneven_mu0.6.json"
    code, out, err = run([stance, "--json", "--method", method], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert set(data) >= {"method", "empty", "vertices", "area", "tolerance", "seconds"}
    region = FeasibleRegion.from_json(out)
    assert region.method.startswith(method)
    assert region.area == pytest.approx(data["area"])
    assert not region.is_empty and region.area > 0


def test_summary_and_plot_on_every_public_stance(tmp_path, capsys):
    # Flat ground, as a new user would try first, plus every public stance.
    for stance in STANCES:
        png = tmp_path / f"{stance.stem}.png"
        code, out, err = run([stance, "--plot", png], capsys)
        assert code == 0, err
        assert "area" in out and f"{stance}" in out
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_flat_stance_summary_gives_the_triangle_area(capsys):
    code, out, _ = run([ROOT / "examples" / "stances" / "i_flat.json"], capsys)
    assert code == 0
    # support triangle (0,0), (0.5,0.05), (0.15,0.45): area 0.10875 m^2
    assert "area 0.108750 m^2" in out


@pytest.mark.parametrize(
    "text,field",
    [
        ("{not json", "not valid JSON"),
        ("[]", "expected a JSON object"),
        ('{"feet": []}', "contacts"),
        ('{"contacts": []}', "contacts"),
        ('{"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1]}]}', "mu"),
        ('{"contacts": [{"position": [0, 0], "normal": [0, 0, 1], "mu": 0.5}]}', "position"),
        ('{"contacts": [{"position": "here", "normal": [0, 0, 1], "mu": 0.5}]}', "position"),
        ('{"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 0], "mu": 0.5}]}', "normal"),
        ('{"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1], "mu": -1}]}', "mu"),
        ('{"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1], "mu": "a"}]}', "mu"),
        ('{"contacts": [{"position": [NaN, 0, 0], "normal": [0, 0, 1], "mu": 0.5}]}', "position"),
        ('{"contacts": [5]}', "contacts[0]"),
    ],
)
def test_bad_stance_files_give_one_line_and_exit_2(tmp_path, capsys, text, field):
    code, out, err = run([write(tmp_path, text)], capsys)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("crawlstance region: error:")
    assert field in err


def test_missing_file(tmp_path, capsys):
    code, _, err = run([tmp_path / "nope.json"], capsys)
    assert code == 2 and err.count("\n") == 1 and "nope.json" in err


@pytest.mark.parametrize(
    "extra,field",
    [
        (["--method", "fast"], "--method"),
        (["--method", "polyhedral", "--edges", "2"], "--edges"),
        (["--method", "outer", "--edges", "eight"], "--edges"),
        (["--tolerance", "1e-9"], "--tolerance"),
        (["--tolerance", "nan"], "--tolerance"),
        (["--tolerance", "small"], "--tolerance"),
    ],
)
def test_bad_values_give_one_line_and_exit_2(capsys, extra, field):
    stance = ROOT / "examples" / "stances" / "i_flat.json"
    code, out, err = run([stance, *extra], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and field in err


def test_collinear_stance_is_a_user_error(tmp_path, capsys):
    cs = [{"position": [x, 0.0, 0.0], "normal": [0, 0, 1], "mu": 0.5} for x in (0, 0.3, 0.6)]
    code, _, err = run([write(tmp_path, json.dumps({"contacts": cs}))], capsys)
    assert code == 2 and "collinear" in err and err.count("\n") == 1


def test_empty_region_is_an_answer(tmp_path, capsys):
    n = [np.sin(0.6), 0.0, np.cos(0.6)]
    cs = [{"position": p, "normal": n, "mu": 0.2} for p in ([0, 0, 0], [0.5, 0, 0], [0, 0.5, 0])]
    path = write(tmp_path, json.dumps({"contacts": cs}))
    code, out, _ = run([path, "--json"], capsys)
    assert code == 0
    r = FeasibleRegion.from_json(out)
    assert r.is_empty and json.loads(out)["empty"] is True
    code, out, _ = run([path, "--plot", tmp_path / "e.png"], capsys)
    assert code == 0 and "empty" in out


def test_console_script_runs_as_a_subprocess(tmp_path):
    exe = Path(sys.executable).with_name("crawlstance")
    if not exe.exists():
        pytest.skip("console script not installed in this environment")
    stance = ROOT / "examples" / "stances" / "iv_slope25_mu0.7.json"
    ok = subprocess.run([exe, "region", stance, "--json"], capture_output=True, text=True)
    assert ok.returncode == 0
    assert FeasibleRegion.from_json(ok.stdout).area == pytest.approx(0.10875, abs=1e-4)
    bad = subprocess.run([exe, "region", tmp_path / "x.json"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr


# --- hostile input (issue 11) ---------------------------------------------------------------

FLAT = ROOT / "examples" / "stances" / "i_flat.json"


def test_plot_to_a_directory_is_refused(tmp_path, capsys):
    # `--plot DIR` wrote DIR.png and printed "plot written to DIR".
    target = tmp_path / "plots"
    target.mkdir()
    code, out, err = run([FLAT, "--plot", target], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "is a directory" in err
    assert not (tmp_path / "plots.png").exists() and list(target.iterdir()) == []


def test_plot_writes_exactly_the_path_given(tmp_path, capsys):
    target = tmp_path / "region-plot"
    code, out, err = run([FLAT, "--plot", target], capsys)
    assert code == 0, err
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (tmp_path / "region-plot.png").exists()
    assert f"plot written to {target}" in out


def test_plot_over_the_stance_file_is_refused(tmp_path, capsys):
    stance = write(tmp_path, FLAT.read_text())
    before = stance.read_bytes()
    code, _, err = run([stance, "--plot", stance], capsys)
    assert code == 2 and "input" in err and err.count("\n") == 1
    assert stance.read_bytes() == before


def test_binary_stance_file_names_the_file(tmp_path, capsys):
    # "'utf-8' codec can't decode byte 0xff", with no file named.
    p = tmp_path / "s.json"
    p.write_bytes(b"\xff\xd8\xff\xe0 not a stance")
    code, _, err = run([p], capsys)
    assert code == 2 and err.count("\n") == 1
    assert str(p) in err and "UTF-8" in err


def test_a_bug_prints_its_traceback_and_says_so(monkeypatch, capsys):
    # Every ValueError, bugs included, became a one-line user error with exit status 2.
    def broken(self):
        raise ValueError("an internal inconsistency")

    monkeypatch.setattr(FeasibleRegion, "to_json", broken)
    code, _, err = run([FLAT, "--json"], capsys)
    assert code == 1
    assert "Traceback" in err and "an internal inconsistency" in err
    assert "this is a bug in crawlstance, please report it" in err
