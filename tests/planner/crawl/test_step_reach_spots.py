"""``StepReach.spots`` with the search radius (``within``) samples only the rows and columns
that can hold a kept spot: the spots it returns are, bit for bit and in the same order, those
of the full square lattice (the reference below, the sampler as it was) that lie within the
leg's reach and within the search radius of the nominal point."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.crawl import footholds_kernels
from planner.crawl.kinematics import StepReach
from planner.crawl.reach_lattice import disc_spots_numpy
from planner.terrain import terrain_from_spec

TERRAINS = {
    "flat": terrain_from_spec("flat"),
    "rough": terrain_from_spec("rough:seed=3,amplitude=0.04,flat=0.3"),
    "stairs": terrain_from_spec("stairs:rise=0.05,run=0.3,start=0.35"),
    "stones": terrain_from_spec("stones:size=0.15,gap=0.05,start=0.3"),
}


def square_lattice_spots(reach: StepReach, anchor: np.ndarray, step: float, terrain) -> np.ndarray:
    """The full square lattice around ``anchor`` kept within the reach disc (the reference)."""
    centre = reach.hip[:2]
    with np.errstate(invalid="ignore"):
        zs = np.asarray(terrain.height([anchor[0], centre[0]], [anchor[1], centre[1]]))
    r = reach.horizontal_reach(max([reach.ground, *zs[np.isfinite(zs)].tolist()]))
    k = int(np.ceil((r + float(np.linalg.norm(centre - anchor))) / step))
    g = np.arange(-k, k + 1) * step
    gx, gy = np.meshgrid(g, g, indexing="ij")
    xy = anchor + np.column_stack((gx.ravel(), gy.ravel()))
    return xy[np.linalg.norm(xy - centre, axis=1) <= r]


@settings(max_examples=150, deadline=None)
@given(
    name=st.sampled_from(sorted(TERRAINS)),
    hip=st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0), st.floats(0.15, 0.7)),
    off=st.tuples(st.floats(-0.4, 0.4), st.floats(-0.4, 0.4)),
    hi=st.floats(0.15, 0.6),
    radius=st.floats(0.02, 0.4),
    step=st.sampled_from([0.01, 0.0137, 0.02, 0.031]),
)
def test_spots_within_the_radius_are_the_square_lattice_spots_kept(
    name, hip, off, hi, radius, step
):
    terrain = TERRAINS[name]
    reach = StepReach(np.array(hip), 0.02, 0.3 * hi, hi)
    anchor = np.array(hip[:2]) + np.array(off)
    ref = square_lattice_spots(reach, anchor, step, terrain)
    ref = ref[np.linalg.norm(ref - anchor, axis=1) <= radius + 1e-12]
    got = reach.spots(anchor, step, terrain, within=radius)
    assert got.shape == ref.shape
    assert np.array_equal(got, ref)  # the same floats, in the same order
    whole = reach.spots(anchor, step, terrain)
    assert np.array_equal(whole, square_lattice_spots(reach, anchor, step, terrain))


def test_a_radius_edge_node_is_kept_as_before():
    """A node at exactly the search radius (nominal on the lattice, radius a multiple of the
    step) is kept by both, and the reach disc cuts the same nodes."""
    terrain = TERRAINS["flat"]
    reach = StepReach(np.array([0.05, 0.0, 0.3]), 0.02, 0.05, 0.35)
    anchor = np.array([0.0, 0.0])
    ref = square_lattice_spots(reach, anchor, 0.01, terrain)
    ref = ref[np.linalg.norm(ref - anchor, axis=1) <= 0.1 + 1e-12]
    got = reach.spots(anchor, 0.01, terrain, within=0.1)
    assert np.array_equal(got, ref)
    assert np.any(np.isclose(np.linalg.norm(got, axis=1), 0.1))


@settings(max_examples=100, deadline=None)
@given(
    anchor=st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)),
    off=st.tuples(st.floats(-0.4, 0.4), st.floats(-0.4, 0.4)),
    r=st.floats(0.0, 0.6),
    within=st.floats(0.0, 0.4),
    step=st.sampled_from([0.01, 0.0137, 0.02, 0.031]),
)
def test_the_compiled_disc_lattice_is_the_numpy_one(anchor, off, r, within, step):
    """``CRAWLSTANCE_NUMBA=off`` answers with ``disc_spots_numpy``: the same floats."""
    a = np.array(anchor)
    c = a + np.array(off)
    ref = disc_spots_numpy(a, c, r, step, within)
    k = int(np.ceil((r + float(np.linalg.norm(c - a))) / step))
    got = footholds_kernels.disc_spots(a[0], a[1], c[0], c[1], r, step, within, k)
    assert got.shape == ref.shape and np.array_equal(got, ref)
