"""go2's swinging foot, as the URDF's collision geometry (not the planner's sphere), stays out
of the terrain on stairs: every foot mesh vertex placed by Pinocchio at each swing frame's q,
against the terrain height under it, in the air and landed. The planner plans the foot sphere;
go2's foot mesh is no ball (its heel 26.3 mm from the frame, its sole 22.9 mm below it), so the
sphere is the mesh's enclosing ball (robots/catalog.py). With the 23 mm sphere on the frame it
had before, 11 of the 12 touchdowns put the mesh 0.26 to 2.55 mm into the stairs (the shin
pitched 40 to 72 degrees at touchdown)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
from planner.crawl import CrawlPlanner
from planner.terrain import terrain_from_spec
from robots.collision import geometry_points

SPEC = "stairs:rise=0.05,run=0.3,start=0.35"
TOL = 2e-4  #: m, as frame_checks.PENETRATION_TOL for the sphere
RESTING = 1e-4  #: m, a foot sphere this close to the terrain under its centre rests on it


@pytest.fixture(scope="module")
def go2_gaps() -> dict[str, list[tuple[float, int, str]]]:
    """(mesh gap m, frame, leg) of every swing frame's swinging foot, airborne or resting."""
    robot = robots.load("go2")
    terrain = terrain_from_spec(SPEC)
    plan = CrawlPlanner(robot, terrain).plan([0.0, 0.0], [0.4, 0.0])
    assert plan.status == "reached", plan.reason
    model = robot.model
    data = model.createData()
    gmodel = pin.buildGeomFromUrdf(
        model, robot.urdf_path, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
    )
    gdata = pin.GeometryData(gmodel)
    feet = {}
    for leg in robots.LEGS:
        joint = model.frames[robot.foot_frame_ids[leg]].parentJoint
        ids = [i for i, go in enumerate(gmodel.geometryObjects)
               if go.parentJoint == joint and "foot" in go.name]  # fmt: skip
        assert ids, f"{leg}: no foot collision geometry"
        feet[leg] = [(i, geometry_points(gmodel.geometryObjects[i].geometry)) for i in ids]
    out: dict[str, list[tuple[float, int, str]]] = {"airborne": [], "resting": []}
    for k, fr in enumerate(plan.frames):
        if fr.phase != "swing":
            continue
        q = np.asarray(fr.q, dtype=float)
        pin.framesForwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, gmodel, gdata)
        for leg in set(robots.LEGS) - set(fr.stance):
            centre = data.oMf[robot.foot_frame_ids[leg]].act(robot.foot_offset[leg])
            sphere = float(centre[2] - robot.foot_radius[leg] - terrain.height(*centre[:2]))
            gap = np.inf
            for i, pts in feet[leg]:
                m = gdata.oMg[i]
                p = pts @ np.asarray(m.rotation).T + np.asarray(m.translation)
                gap = min(gap, float(np.min(p[:, 2] - terrain.height(p[:, 0], p[:, 1]))))
            out["resting" if sphere < RESTING else "airborne"].append((gap, k, leg))
    return out


def test_go2_airborne_swing_foot_geometry_stays_out_of_the_stairs(go2_gaps):
    gaps = go2_gaps["airborne"]
    assert len(gaps) > 100
    worst = min(gaps)
    assert worst[0] >= -TOL, f"frame {worst[1]}, {worst[2]}: foot mesh {-worst[0] * 1e3:.2f} mm in"


def test_go2_landed_foot_geometry_stays_out_of_the_stairs(go2_gaps):
    gaps = go2_gaps["resting"]
    assert gaps
    worst = min(gaps)
    assert worst[0] >= -TOL, f"frame {worst[1]}, {worst[2]}: foot mesh {-worst[0] * 1e3:.2f} mm in"
