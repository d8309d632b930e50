"""Independent per-frame checks of a crawl plan (no planner code is used here).

For every frame of a plan, from the frame's ``q`` alone (Pinocchio forward kinematics on the
robot model), the terrain and the stability module:
    * the stance contacts lie on the terrain, with the terrain's normal and friction, and the
      robot's stance feet (sphere centre minus radius times the normal) are on them;
    * stance feet do not move between consecutive frames in which they are down;
    * the whole-body CoM recomputed with Pinocchio from ``q`` equals the frame's ``com``, and
      lies inside the exact feasible region of the stance contacts, computed afresh from the
      terrain, with at least the plan's margin; a force witness (an SOCP of its own) exists;
    * the joints are within the robot's limits;
    * the swing foot's sphere does not dip into the terrain.
The regions are computed with the exact method; the polygon it returns lies inside the true
region, so a margin measured on it is a lower bound of the true margin. Four-foot frames are
first bounded by the hull of exact 3-foot regions (inside the 4-foot region). When an exact
region takes more than ``REGION_BUDGET`` s of CPU (the conic fallback on some curved regions), the
margin is proved point-wise instead: the vertices of a polygon circumscribing the disc of the
promised margin around the CoM are each held by the exact cones (SOCP), so by convexity the
disc is inside the region.
"""

from __future__ import annotations

import signal
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from stability import Contact, feasible_region, force_witness, is_feasible
from stability.geometry import convex_hull, signed_distance

FOOT_TOL = 5e-5  #: m, foot on its contact (the planner's IK is exact to ~1e-5)
STILL_TOL = 5e-5  #: m, stance foot motion between frames
COM_TOL = 1e-6  #: m, recomputed CoM vs the frame's
TERRAIN_TOL = 1e-7  #: m, contact height on the terrain
JOINT_TOL = 1e-6  #: rad
#: rad/s: the fastest joint motion between consecutive frames a real motor could follow (a knee
#: that flips to its other bend between two frames moves at 50-90 rad/s)
MAX_JOINT_SPEED = 30.0
PENETRATION_TOL = 2e-4  #: m, swing sphere below the terrain surface
#: s of this process's CPU time (not wall time: the machine is shared); an exact region slower
#: than this is replaced by the disc proof
REGION_BUDGET = 2.0


@dataclass
class FrameReport:
    """What the checks found over a plan: violations (text) and the smallest margins (m)."""

    violations: list[str] = field(default_factory=list)
    min_margin: float = np.inf
    min_margin_frame: int = -1
    frames: int = 0
    margins: list[float] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.violations


def _foot_centres(robot, q: np.ndarray, data) -> dict[str, np.ndarray]:
    model = robot.model
    pin.framesForwardKinematics(model, data, q)
    out = {}
    for leg, fid in robot.foot_frame_ids.items():
        oMf = data.oMf[fid]
        out[leg] = oMf.rotation @ np.asarray(robot.foot_offset[leg]) + oMf.translation
    return out


def _sphere_gap(terrain, centre: np.ndarray, radius: float) -> float:
    rings = [np.zeros((1, 2))]
    for k in range(1, 5):
        a = np.linspace(0, 2 * np.pi, 16, endpoint=False)
        rings.append(radius * k / 4 * np.column_stack((np.cos(a), np.sin(a))))
    off = np.vstack(rings)
    depth = np.sqrt(np.maximum(radius**2 - np.sum(off**2, axis=1), 0.0))
    pts = centre[:2] + off
    h = np.asarray(terrain.height(pts[:, 0], pts[:, 1]), dtype=float)
    return float(np.min(centre[2] - depth - h))


def _key(contacts) -> tuple:
    return tuple(
        (tuple(np.round(c.position, 9)), tuple(np.round(c.normal, 9)), c.mu) for c in contacts
    )


class _SlowRegion(Exception):
    pass


_WARM: list[bool] = [False]


def _warm_kernels() -> None:
    """Load (or compile) both exact algorithms' kernels once per process before any budget runs:
    a budget that fires inside numba's compile or cache write would count the compilation as
    the region's time and interrupt the cache write."""
    if _WARM[0]:
        return
    tilted = [
        Contact([0.3, 0.0, 0.05], [0.2, 0.0, 1.0], 0.6),
        Contact([-0.2, 0.25, 0.0], [0.0, -0.1, 1.0], 0.6),
        Contact([-0.2, -0.25, -0.03], [-0.1, 0.1, 1.0], 0.6),
    ]
    for algorithm in ("critical", "socp"):
        feasible_region(tilted, "exact", exact_algorithm=algorithm)
    _WARM[0] = True


def _region(contacts, regions, tol, budget: float | None = None):
    """The exact region (cached); ``None`` when it takes more than ``budget`` seconds of CPU
    time (the caller then proves the margin point-wise instead)."""
    key = _key(contacts)
    if key in regions:
        return regions[key]
    reg = None
    if budget is None or not hasattr(signal, "setitimer"):
        reg = feasible_region(contacts, "exact", tolerance=tol)
    else:
        _warm_kernels()
        done = [False]  # an alarm after the region is back must not raise (in `finally`)

        def _stop(signum, frame):
            if not done[0]:
                raise _SlowRegion

        old = signal.signal(signal.SIGPROF, _stop)
        signal.setitimer(signal.ITIMER_PROF, budget)
        try:
            reg = feasible_region(contacts, "exact", tolerance=tol)
            done[0] = True
        except _SlowRegion:
            reg = None
        finally:
            done[0] = True
            signal.setitimer(signal.ITIMER_PROF, 0)
            signal.signal(signal.SIGPROF, old)
    regions[key] = reg
    return reg


def disc_inside(contacts, xy, radius, k: int = 24) -> bool:
    """True when the disc of ``radius`` around ``xy`` lies in the exact region: the vertices of
    the regular k-gon circumscribing the disc are all feasible (exact cones, one SOCP each),
    and the region is convex, so it contains the k-gon and hence the disc."""
    a = np.linspace(0.0, 2 * np.pi, k, endpoint=False)
    r = radius / np.cos(np.pi / k)
    pts = xy + r * np.column_stack((np.cos(a), np.sin(a)))
    return all(is_feasible(contacts, p) for p in pts)


def _margin(contacts, xy, regions, tol, m_req) -> float:
    """Margin of ``xy`` in the exact region of the contacts (a lower bound for four feet).

    Four feet: the hull of the four exact 3-foot regions lies inside the 4-foot region (mixing
    two equilibria mixes their CoMs), so the margin in that hull is a lower bound; when it is
    below ``m_req`` the 4-foot region itself is computed (conic method, slower).
    """
    if len(contacts) == 3:
        reg = _region(contacts, regions, tol, budget=REGION_BUDGET)
        if reg is not None:
            return float(reg.margin(xy))
        return m_req if disc_inside(contacts, xy, m_req) else -np.inf
    subsets = [[c for i, c in enumerate(contacts) if i != k] for k in range(len(contacts))]
    pts = []
    for cached_only in (True, False):  # the subsets already computed first (cheap)
        for sub in subsets:
            key = _key(sub)
            if cached_only != (key in regions):
                continue
            reg = _region(sub, regions, tol, budget=REGION_BUDGET)
            if reg is not None and len(reg.vertices):
                pts.append(reg.vertices)
        if len(pts):
            hull = convex_hull(np.vstack(pts))
            m = float(signed_distance(hull, xy[None, :])[0])
            if m >= m_req:
                return m
    return m_req if disc_inside(contacts, xy, m_req) else -np.inf


def check_frames(
    plan, robot, terrain, margin: float | None = None, every: int = 1, region_tol: float = 1e-4
) -> FrameReport:
    """Check the frames of ``plan`` (a ``planner.plan.Plan``) for ``robot`` on ``terrain``.

    ``margin`` defaults to the plan's promised margin; ``every`` checks every n-th frame's CoM
    region (all frames get the kinematic checks). Returns a ``FrameReport``.
    """
    m_req = plan.margin if margin is None else margin
    data = robot.model.createData()
    lower, upper = robot.joint_limits
    report = FrameReport()
    regions: dict[tuple, object] = {}
    prev_feet: dict[str, np.ndarray] | None = None
    prev_stance: set[str] = set()
    deferred: list = []
    prev_q: tuple[float, np.ndarray] | None = None
    for i, fr in enumerate(plan.frames):
        report.frames += 1
        q = np.asarray(fr.q, dtype=float)
        where = f"frame {i} (t={fr.t:.2f}, {fr.phase})"
        if q.shape != (robot.nq,):
            report.violations.append(f"{where}: q has {q.size} entries, robot has {robot.nq}")
            continue
        qj = q[7:]
        if prev_q is not None and fr.t > prev_q[0]:
            speed = float(np.max(np.abs(qj - prev_q[1]))) / (fr.t - prev_q[0])
            if speed > MAX_JOINT_SPEED:
                report.violations.append(f"{where}: a joint moves at {speed:.1f} rad/s")
        prev_q = (fr.t, qj.copy())
        if np.any(qj < lower - JOINT_TOL) or np.any(qj > upper + JOINT_TOL):
            worst = float(max(np.max(lower - qj), np.max(qj - upper)))
            report.violations.append(f"{where}: joint limits exceeded by {worst:.2e} rad")
        centres = _foot_centres(robot, q, data)
        contacts = []
        feet_now = {}
        for c in fr.contacts:
            x, y, z = c.position
            h = float(terrain.height(x, y))
            n_t = np.asarray(terrain.normal(x, y), dtype=float).reshape(3)
            mu_t = float(terrain.friction(x, y))
            if abs(z - h) > TERRAIN_TOL:
                report.violations.append(f"{where}: {c.leg} contact {z - h:+.2e} m off the terrain")
            # The planned mu is the lowest within the foot radius + 12 mm (a rolling sphere
            # foot's contact reaches that far: planner/crawl/footholds.py), so it lies between
            # the lowest friction on that disc, sampled densely here, and the point's.
            lowest = _lowest_friction_on_disc(terrain, x, y, robot.foot_radius[c.leg] + 0.012)
            if np.linalg.norm(n_t - c.normal) > 1e-6 or not (lowest - 1e-9 <= c.mu <= mu_t + 1e-9):
                report.violations.append(f"{where}: {c.leg} normal/mu differ from the terrain's")
            foot = centres[c.leg] - robot.foot_radius[c.leg] * n_t
            err = float(np.linalg.norm(foot - np.asarray(c.position)))
            if err > FOOT_TOL:
                report.violations.append(f"{where}: {c.leg} foot {err * 1000:.3f} mm from contact")
            feet_now[c.leg] = foot
            contacts.append(Contact((x, y, h), n_t, mu_t, name=c.leg))
        if prev_feet is not None:
            for leg in prev_stance & set(feet_now):
                d = float(np.linalg.norm(feet_now[leg] - prev_feet[leg]))
                if d > STILL_TOL:
                    report.violations.append(f"{where}: stance foot {leg} moved {d * 1000:.3f} mm")
        prev_feet, prev_stance = feet_now, set(feet_now)
        for leg in set(centres) - set(feet_now):
            gap = _sphere_gap(terrain, centres[leg], robot.foot_radius[leg])
            if gap < -PENETRATION_TOL:
                report.violations.append(
                    f"{where}: swing foot {leg} {-gap * 1000:.2f} mm into terrain"
                )
        com = np.array(pin.centerOfMass(robot.model, data, q, False))
        if np.linalg.norm(com - np.asarray(fr.com)) > COM_TOL:
            report.violations.append(
                f"{where}: frame com differs from Pinocchio's by "
                f"{np.linalg.norm(com - fr.com):.2e} m"
            )
        if i % every and i != len(plan.frames) - 1:
            continue
        if len(contacts) != 3:
            deferred.append((i, where, contacts, com))
            continue
        _check_margin(report, i, where, contacts, com, regions, region_tol, m_req)
    # Four-foot frames last: their lower bound uses the 3-foot regions computed above.
    for i, where, contacts, com in deferred:
        _check_margin(report, i, where, contacts, com, regions, region_tol, m_req)
    return report


def _check_margin(report, i, where, contacts, com, regions, region_tol, m_req) -> None:
    m = _margin(contacts, com[:2], regions, region_tol, m_req)
    report.margins.append(m)
    if m < report.min_margin:
        report.min_margin, report.min_margin_frame = m, i
    if m < m_req - 1e-9:
        report.violations.append(
            f"{where}: CoM margin {m:.5f} m in the exact region < promised {m_req:.5f} m"
        )
    if len(contacts) == 3 and force_witness(contacts, com[:2]) is None:
        report.violations.append(f"{where}: no force witness holds the CoM")


# ---------------------------------------------------------------------------------------------
# Collisions: the URDF's collision geometry (Pinocchio's geometry model, meshes read by coal)
# sampled densely on its surface, against the terrain height and the keep-out areas. No code
# of the planner or of robots.collision is used.

SURFACE_SPACING = 0.004  #: m, largest gap between surface samples of a collision element
LINK_TOL = 2e-4  #: m, a link point below the terrain surface
STANCE_SHIN_ZONE = 2.0  #: foot radii around a stance foot's sphere centre (the lower shin)
STANCE_SHIN_DIP = 0.5  #: foot radii the lower shin of a stance foot may dip into the terrain


def _sphere_points(r: float) -> np.ndarray:
    n = max(64, int(4 * np.pi * r * r / SURFACE_SPACING**2))
    k = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * k / n)
    theta = np.pi * (1 + 5**0.5) * k
    return r * np.column_stack(
        (np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi))
    )


def _cylinder_points(r: float, hl: float) -> np.ndarray:
    na = max(24, int(np.ceil(2 * np.pi * r / SURFACE_SPACING)))
    nz = max(2, int(np.ceil(2 * hl / SURFACE_SPACING)) + 1)
    a = np.linspace(0, 2 * np.pi, na, endpoint=False)
    z = np.linspace(-hl, hl, nz)
    aa, zz = np.meshgrid(a, z)
    side = np.column_stack((r * np.cos(aa).ravel(), r * np.sin(aa).ravel(), zz.ravel()))
    caps = []
    for rho in np.linspace(0, r, max(2, int(np.ceil(r / SURFACE_SPACING)) + 1)):
        for zc in (-hl, hl):
            caps.append(np.column_stack((rho * np.cos(a), rho * np.sin(a), np.full(na, zc))))
    return np.vstack([side, *caps])


def _box_points(half: np.ndarray) -> np.ndarray:
    out = []
    for axis in range(3):
        u, v = [i for i in range(3) if i != axis]
        nu = max(2, int(np.ceil(2 * half[u] / SURFACE_SPACING)) + 1)
        nv = max(2, int(np.ceil(2 * half[v] / SURFACE_SPACING)) + 1)
        gu, gv = np.meshgrid(np.linspace(-half[u], half[u], nu), np.linspace(-half[v], half[v], nv))
        for sign in (-1, 1):
            p = np.zeros((gu.size, 3))
            p[:, u], p[:, v], p[:, axis] = gu.ravel(), gv.ravel(), sign * half[axis]
            out.append(p)
    return np.vstack(out)


def _mesh_points(geom) -> np.ndarray:
    """Vertices, points along every edge and area-proportional points inside every triangle
    (seeded), at most ``SURFACE_SPACING`` apart along the edges."""
    v = np.asarray(geom.vertices(), dtype=float).reshape(-1, 3)
    tris = np.array([[geom.tri_indices(i)[k] for k in range(3)] for i in range(geom.num_tris)])
    out = [v]
    if not len(tris):
        return v
    rng = np.random.default_rng(0)
    a, b, c = v[tris[:, 0]], v[tris[:, 1]], v[tris[:, 2]]
    for p0, p1 in ((a, b), (b, c), (c, a)):
        n = np.ceil(np.linalg.norm(p1 - p0, axis=1) / SURFACE_SPACING).astype(int)
        for k in np.unique(n[n >= 2]):
            sel = n == k
            t = np.arange(1, k) / k
            out.append(
                (p0[sel, None, :] + t[None, :, None] * (p1 - p0)[sel, None, :]).reshape(-1, 3)
            )
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    count = np.floor(area / SURFACE_SPACING**2 + rng.random(len(area))).astype(int)
    idx = np.repeat(np.arange(len(tris)), count)
    if len(idx):
        u, w = rng.random(len(idx)), rng.random(len(idx))
        flip = u + w > 1
        u, w = np.where(flip, 1 - u, u), np.where(flip, 1 - w, w)
        out.append(a[idx] + u[:, None] * (b - a)[idx] + w[:, None] * (c - a)[idx])
    return np.vstack(out)


_SURFACES: dict[str, tuple] = {}


def collision_surfaces(robot):
    """The robot's collision geometry (Pinocchio geometry model from its URDF) and, per
    element, surface points in the element's frame and its leg ("" for the trunk)."""
    key = f"{robot.source}:{id(robot)}"
    if key in _SURFACES:
        return _SURFACES[key]
    gm = pin.buildGeomFromUrdf(
        robot.model, robot.urdf_path, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
    )
    leg_of = {}
    for leg, names in robot.leg_joint_names.items():
        for n in names:
            leg_of[int(robot.model.getJointId(n))] = leg
    pts, legs = [], []
    for go in gm.geometryObjects:
        g = go.geometry
        kind = type(g).__name__
        if kind == "Sphere":
            p = _sphere_points(float(g.radius))
        elif kind == "Cylinder":
            p = _cylinder_points(float(g.radius), float(g.halfLength))
        elif kind == "Box":
            p = _box_points(np.asarray(g.halfSide, dtype=float))
        else:
            p = _mesh_points(g)
        pts.append(p)
        legs.append(leg_of.get(int(go.parentJoint), ""))
    _SURFACES[key] = (gm, pts, legs)
    return _SURFACES[key]


def link_violations(robot, terrain, q, stance) -> list[str]:
    """What is wrong with ``q``: link surface points below the terrain (the lower shin of a
    ``stance`` leg may dip ``STANCE_SHIN_DIP`` foot radii, its foot rests on the terrain)
    and any point over a keep-out area of ``terrain.keepouts``."""
    gm, pts, legs = collision_surfaces(robot)
    gd = gm.createData()
    data = robot.model.createData()
    q = np.asarray(q, dtype=float)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, gm, gd)
    centres = _foot_centres(robot, q, data)
    out = []
    keepouts = list(getattr(terrain, "keepouts", ()) or ())
    for i, go in enumerate(gm.geometryObjects):
        m = gd.oMg[i]
        w = pts[i] @ m.rotation.T + m.translation
        depth = np.asarray(terrain.height(w[:, 0], w[:, 1]), dtype=float) - w[:, 2]
        allowed = np.full(len(w), LINK_TOL)
        leg = legs[i]
        if leg in stance:
            rf = robot.foot_radius[leg]
            near = np.linalg.norm(w - centres[leg], axis=1) <= STANCE_SHIN_ZONE * rf
            allowed = np.where(near, STANCE_SHIN_DIP * rf, allowed)
            # The foot itself rests on the terrain: points within the foot sphere grown by
            # 2 mm are in contact, not in collision.
            on_foot = np.linalg.norm(w - centres[leg], axis=1) <= rf + 0.002
            allowed = np.where(on_foot, np.inf, allowed)
        bad = depth > allowed
        if np.any(bad):
            j = int(np.argmax(np.where(bad, depth - allowed, -np.inf)))
            out.append(
                f"{go.name} ({leg or 'trunk'}) {depth[j] * 1000:.2f} mm inside the terrain at "
                f"({w[j, 0]:.3f}, {w[j, 1]:.3f}, {w[j, 2]:.3f})"
            )
        for k, (x0, y0, x1, y1) in enumerate(_rectangle(ko) for ko in keepouts):
            inside = (w[:, 0] > x0) & (w[:, 0] < x1) & (w[:, 1] > y0) & (w[:, 1] < y1)
            if np.any(inside):
                j = int(np.flatnonzero(inside)[0])
                out.append(
                    f"{go.name} ({leg or 'trunk'}) over keep-out {k} at "
                    f"({w[j, 0]:.3f}, {w[j, 1]:.3f})"
                )
    return out


def assert_no_collisions(robot, terrain, plan, every: int = 1) -> None:
    """No robot link inside the terrain (blocks and stair edges included) or over a keep-out
    area in any frame of ``plan`` (every ``every``-th frame and the last), checked on the
    URDF's collision geometry sampled densely (``link_violations``)."""
    found = []
    frames = plan.frames
    for i, fr in enumerate(frames):
        if i % every and i != len(frames) - 1:
            continue
        for text in link_violations(robot, terrain, fr.q, set(fr.stance)):
            found.append(f"frame {i} (t={fr.t:.2f}, {fr.phase}): {text}")
    assert not found, f"{len(found)} link collisions, first: " + "; ".join(found[:3])


def check_frame_dynamics(
    plan,
    robot,
    every: int = 1,
    disc: bool = True,
    disc_phases=("shift", "stand"),
    disc_every: int = 3,
) -> FrameReport:
    """Do the frames of ``plan`` hold with their own CoM accelerations (finite differences of
    the frames' CoMs)? An independent SOCP per frame (``tests/planner/sim/dynamic_checks.py``):
    contact forces inside the true cones producing ``m (a - g)`` at the CoM with no change of
    angular momentum exist; the ZMP shift ``h |a~| / g`` stays below the plan's margin; with
    ``disc``, the disc of the margin around the CoM is held with the same acceleration (in the
    frames of ``disc_phases``, every ``disc_every``-th checked frame; "swing" too for the 3-foot
    phases; a 24-gon circumscribing the disc, so slightly more than the disc is asked). The
    report's ``margins`` are the ZMP shifts (m), ``min_margin`` the smallest cone margin."""
    from tests.planner.sim.dynamic_checks import plan_dynamics

    d = plan.to_dict() if hasattr(plan, "to_dict") else plan
    report = FrameReport()
    for row in plan_dynamics(
        d,
        robot.mass,
        every=every,
        disc=tuple(disc_phases) if disc else False,
        disc_every=disc_every,
    ):
        i = row["frame"]
        where = f"frame {i} ({row['phase']}, |a| {np.linalg.norm(row['acceleration']):.2f} m/s^2)"
        report.frames += 1
        report.margins.append(row["zmp_shift"])
        if row["cone_margin"] < report.min_margin:
            report.min_margin, report.min_margin_frame = row["cone_margin"], i
        if row["cone_margin"] <= 0.0:
            report.violations.append(f"{where}: no forces hold the CoM with its acceleration")
        if row["zmp_shift"] >= d["margin"]:
            report.violations.append(
                f"{where}: ZMP shift {row['zmp_shift'] * 1000:.1f} mm >= margin "
                f"{d['margin'] * 1000:.1f} mm"
            )
        if disc and row.get("disc_held") is False:
            report.violations.append(f"{where}: the disc of the margin is not held")
    return report


def _rectangle(ko) -> tuple[float, float, float, float]:
    """A keep-out's x0, y0, x1, y1: the terrain's ``Keepout`` or a plain sequence."""
    if hasattr(ko, "x0"):
        return (float(ko.x0), float(ko.y0), float(ko.x1), float(ko.y1))
    return tuple(float(v) for v in ko[:4])  # type: ignore[return-value]


def _lowest_friction_on_disc(terrain: object, x: float, y: float, radius: float) -> float:
    """The lowest terrain friction on the disc of ``radius`` (m) around (x, y): 8 rings of 48
    points (every 7.5 degrees) and the centre, a superset of the planner's two rings."""
    r = np.repeat(np.linspace(radius / 8, radius, 8), 48)
    a = np.tile(np.linspace(0.0, 2 * np.pi, 48, endpoint=False), 8)
    px = np.concatenate([[x], x + r * np.cos(a)])
    py = np.concatenate([[y], y + r * np.sin(a)])
    return float(np.min(np.asarray(terrain.friction(px, py), dtype=float)))  # type: ignore[attr-defined]
