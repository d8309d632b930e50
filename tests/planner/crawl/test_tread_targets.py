"""A foot left below a stair rim gets its target on the tread above (``targets.tread_along``)
rather than one stride ahead, short of the riser.

The truth is the staircase's construction (its risers at ``START + k RUN``), not the
function's own numbers: the target lies on the first tread above the foot, ``EDGE`` off both
of its rims, at the nominal target where that lies on the tread and at the tread's middle
otherwise; where no rim rises in the way (flat ground, a riser below ``min_rise``, a stride
that crosses the rim by itself, a tread out of reach) the step stays one stride long."""

from __future__ import annotations

import numpy as np
import pytest

from planner.crawl.targets import TREAD_REACH, tread_along
from planner.terrain import terrain_from_spec

RISE = 0.10  #: m
RUN = 0.20  #: m, tread depth
START = 0.40  #: m, the first riser's x
STRIDE = 0.16  #: m
EDGE = 0.028  #: m, the foothold search's edge radius for a 16 mm foot
H = np.array([1.0, 0.0])
SAMPLE = 0.01  #: m, the rim search's sample spacing (the rims are known to within it)
REACH = TREAD_REACH * STRIDE
LO, HI = START + EDGE, START + RUN - EDGE  #: tread 1's usable part


def _stairs():
    return terrain_from_spec(f"stairs:rise={RISE},run={RUN},start={START}")


def _x(foot_x: float, along: float, **kw) -> float:
    return foot_x + tread_along(_stairs(), np.array([foot_x, 0.0]), 0.0, H, along, STRIDE,
                                EDGE, **kw)  # fmt: skip


@pytest.mark.parametrize("foot_x", [0.22, 0.24, 0.26])
def test_a_nominal_target_on_the_tread_is_kept(foot_x):
    nominal = 0.45  # on tread 1 (0.40 to 0.60), more than a stride ahead
    assert STRIDE < nominal - foot_x <= REACH and foot_x + STRIDE < LO
    assert _x(foot_x, nominal - foot_x) == pytest.approx(nominal, abs=1e-9)


def test_a_target_on_the_tread_is_cut_at_the_reach():
    foot_x = 0.21  # the nominal target 0.50 lies 0.29 ahead, past the reach
    assert 0.50 - foot_x > REACH
    x = _x(foot_x, 0.50 - foot_x)
    assert x == pytest.approx(foot_x + REACH, abs=1e-9)
    assert LO <= x <= HI


@pytest.mark.parametrize("nominal", [0.62, 0.70, 0.75])
def test_a_target_past_the_tread_lands_on_its_middle(nominal):
    foot_x = 0.265
    assert foot_x + REACH >= 0.5 * (LO + HI)
    x = _x(foot_x, nominal - foot_x)
    assert LO - 1e-9 <= x <= HI + 1e-9
    assert x == pytest.approx(0.5 * (LO + HI), abs=SAMPLE)


def test_a_stride_that_crosses_the_rim_stays_a_stride():
    foot_x = 0.30  # one stride ahead (0.46) already lies on the tread's usable part
    assert _x(foot_x, 0.30) == pytest.approx(foot_x + STRIDE)


def test_no_rim_a_low_rim_or_a_far_tread_keep_one_stride():
    flat = terrain_from_spec("flat")
    assert tread_along(flat, np.array([0.25, 0.0]), 0.0, H, 0.3, STRIDE, EDGE) == STRIDE
    # the same riser counted as too low to matter
    assert _x(0.25, 0.25, min_rise=RISE + 0.01) == pytest.approx(0.25 + STRIDE)
    # the tread's usable part farther than the reach from the foot
    foot_x = LO - REACH - 0.02
    assert _x(foot_x, 0.5) == pytest.approx(foot_x + STRIDE)


def test_a_foot_on_a_tread_aims_at_the_next_one():
    # the foot on tread 1 (z = RISE): the next riser, at START + RUN, is the one in the way
    foot_x = 0.45
    x = foot_x + tread_along(_stairs(), np.array([foot_x, 0.0]), RISE, H, 0.45, STRIDE, EDGE)
    assert START + RUN + EDGE - 1e-9 <= x <= START + 2 * RUN - EDGE + 1e-9
    assert x <= foot_x + REACH + 1e-9
