"""Drawing a whole replay into a meshcat Visualizer (an ``HtmlRecorder`` or a live server).

The scene tree is ``planner.replay.scene``'s. Animated things and how: robot parts, CoM and
force-arrow nodes get position/quaternion keyframes; force-arrow shafts a ``scale`` property
track (keyframes carry no scale) and heads a ``position`` track; stances, regions, the CoM colour
and the swing marker ``visible`` tracks with keys only where they change.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.replay.animation import FPS, animate
from planner.replay.frame import (
    ReplayFrame,
    RobotTrack,
    validate_edges,
    validate_frames,
    validate_track,
)
from planner.replay.overlays import (
    PlanMarks,
    draw_blocks,
    draw_footholds,
    draw_keepouts,
    draw_route,
)
from planner.replay.prepare import Prepared, prepare
from planner.replay.robot import RobotVisual, load_robot_visual
from planner.replay.scene import (
    ROOT,
    arrow_pose,
    draw_actuation_region,
    draw_com,
    draw_force_arrow,
    draw_region,
    draw_robot,
    draw_stance,
    draw_swing,
    draw_terrain,
    setup_view,
)
from stability.errors import InputError

FloatArray = NDArray[np.float64]
__all__ = ["FPS", "draw_replay"]


def draw_replay(
    vis,
    robot_name: str,
    terrain: Any,
    frames: Sequence[ReplayFrame],
    polyhedral_edges: Sequence[int] = (8,),
    color_by: str = "height",
    *,
    tracks: Sequence[RobotTrack] | None = None,
    marks: PlanMarks | None = None,
) -> dict[str, Any]:
    """Draw the whole replay into a meshcat Visualizer; returns a small summary dict.

    ``tracks``: the robots drawn, each along its own timeline (default: one solid robot at
    ``ROOT/robot`` following the frames' q). ``marks``: the plan's route and footholds. The
    terrain's ``blocks`` and ``keepouts`` are drawn when it has them.
    """
    frames = validate_frames(frames)
    edges = validate_edges(polyhedral_edges)
    if color_by not in ("height", "friction"):
        raise InputError(f"color_by must be 'height' or 'friction', got {color_by!r}")
    terrain = _as_terrain(terrain)
    rv = load_robot_visual(robot_name)
    for i, fr in enumerate(frames):
        if np.asarray(fr.q).size != rv.model.nq:
            raise InputError(
                f"frames[{i}].q: expected {rv.model.nq} values for {robot_name}, "
                f"got {np.asarray(fr.q).size}"
            )
    if tracks is None:
        qs = np.array([np.asarray(fr.q, dtype=float) for fr in frames])
        tracks = [RobotTrack("robot", [fr.t for fr in frames], qs)]
    checked = [(tr, *validate_track(tr, rv.model.nq)) for tr in tracks]
    prep = prepare(frames, edges, rv.mass)

    placements0 = [rv.placements(np.asarray(fr.q, dtype=float)) for fr in frames]
    pts = [np.asarray(fr.com, dtype=float) for fr in frames]
    pts += [c.position for st in prep.stances for c in st]
    pts += [P[:3, 3] for P in placements0[0]]
    pts += [q[:3] for _, _, qs in checked for q in qs]
    if marks is not None and marks.route is not None:
        z = float(np.asarray(frames[0].com, dtype=float)[2])
        pts += [np.array([x, y, z]) for x, y in marks.route]
    pts_a = np.array(pts)
    allparts = np.vstack([P[:3, 3] for pl in placements0 for P in pl])
    lo = np.minimum(pts_a.min(axis=0), allparts.min(axis=0))
    hi = np.maximum(pts_a.max(axis=0), allparts.max(axis=0))
    # The robot's mesh extent in the first frame sets the scale of markers and camera.
    verts0 = np.vstack(
        [
            (P[:3, :3] @ p.vertices.T).T + P[:3, 3]
            for p, P in zip(rv.parts, placements0[0], strict=True)
        ]
    )
    body_lo, body_hi = verts0.min(axis=0), verts0.max(axis=0)
    size = max(float(np.linalg.norm(body_hi - body_lo)), 0.2)
    margin = 0.6 * size
    window = (lo[0] - margin, hi[0] + margin, lo[1] - margin, hi[1] + margin)
    window = _clip_window(window, terrain)

    setup_view(
        vis,
        target=np.array(
            [
                0.5 * (lo[0] + hi[0]),
                0.5 * (lo[1] + hi[1]),
                0.5 * (body_lo[2] + body_hi[2]),
            ]
        ),
        distance=0.62 * size + 0.5 * float(np.linalg.norm(hi[:2] - lo[:2])),
    )
    draw_terrain(vis, terrain, window, color_by)
    r_marker = 0.025 * size + 0.004
    n_blocks = draw_blocks(vis, ROOT, terrain, window)
    n_keepouts = draw_keepouts(vis, ROOT, terrain, window)
    if marks is not None:
        if marks.route is not None:
            draw_route(vis, ROOT, terrain, marks.route, 0.25 * r_marker)
        if marks.footholds:
            draw_footholds(vis, ROOT, marks, 0.8 * r_marker)
    visuals = []
    for tr, _, _ in checked:
        tv = rv if tr.face_budget is None else load_robot_visual(robot_name, tr.face_budget)
        opacity = None if tr.opacity >= 1.0 else tr.opacity
        draw_robot(vis, tv, tr.path, opacity, tr.tint)
        visuals.append(tv)

    markers = _draw_markers(vis, frames, prep, terrain, size, r_marker)
    legs, force_scale, has_swing, contact_sets = markers
    ground_z = _ground_under(terrain, np.array([np.asarray(fr.com, float) for fr in frames]))
    states = [
        _frame_state(i, frames, prep, contact_sets, legs, force_scale, ground_z[i], has_swing)
        for i in range(len(frames))
    ]
    sources = [([fr.t for fr in frames], states)]
    for (tr, times, qs), tv in zip(checked, visuals, strict=True):
        sources.append((list(times), [_robot_state(tv, tr.path, q) for q in qs]))
    for _, src_states in sources:
        _apply_state(vis, src_states[0])
    animated = len(frames) > 1 or any(len(times) > 1 for _, times, _ in checked)
    reduced = animate(vis, sources) if animated else {}
    return {
        "frames": frames,
        "terrain_spec": getattr(terrain, "spec", "terrain"),
        "stances": len(prep.stances),
        "regions": len(prep.regions),
        "inside": prep.inside,
        "window": window,
        "size": size,
        "blocks": n_blocks,
        "keepouts": n_keepouts,
        "tracks": reduced,
    }


def _draw_markers(vis, frames, prep: Prepared, terrain, size: float, r_marker: float):
    """Stances, regions, force arrows, the CoM and the swing marker (all then animated)."""
    root = ROOT
    com_z = np.array([float(np.asarray(fr.com)[2]) for fr in frames])
    # Each distinct contact once (a foot stays put over several stances), shown while the
    # frame's stance has it.
    contacts, contact_sets = _distinct_contacts(prep.stances)
    for j, c in enumerate(contacts):
        draw_stance(vis, f"{root}/stance/c{j}", [c], 0.2 * size, 0.35 * r_marker)
    for k, poly in enumerate(prep.regions):
        used = [i for i, r in enumerate(prep.region_of) if r == k]
        stance_idx = prep.stance_of[used[0]]
        heights = np.asarray(terrain.height(poly[:, 0], poly[:, 1]), dtype=float).reshape(-1)
        z_ground = min(float(heights.min()), min(c.position[2] for c in prep.stances[stance_idx]))
        draw_region(
            vis,
            f"{root}/region/r{k}",
            poly,
            prep.polyhedral[stance_idx],
            z_bottom=z_ground - 0.02,
            z_top=float(com_z[used].max()) + 0.15 * size,
            z_outline=float(np.median(com_z[used])),
            tube_radius=0.12 * r_marker,
        )
    for k, poly in enumerate(prep.actuation):
        used = [i for i, a in enumerate(prep.actuation_of) if a == k]
        z_ground = min(min(c.position[2] for c in prep.stances[prep.stance_of[i]]) for i in used)
        draw_actuation_region(
            vis, f"{root}/actuation/a{k}", poly, z_ground - 0.02,
            float(com_z[used].max()) + 0.15 * size,
            float(np.median(com_z[used])) + 0.24 * r_marker, 0.12 * r_marker,
        )  # fmt: skip
    # Polyhedral outlines of stances whose exact region failed still appear.
    for s in prep.polyhedral_only:
        used = [i for i in range(len(frames)) if prep.stance_of[i] == s]
        draw_region(
            vis, f"{root}/region/p{s}", None, prep.polyhedral[s], 0, 0,
            float(np.median(com_z[used])), 0.12 * r_marker,
        )  # fmt: skip
    legs = sorted({leg for f in prep.forces for leg in f})
    fmax = max((float(np.linalg.norm(v)) for f in prep.forces for v in f.values()), default=0.0)
    force_scale = (0.45 * size / fmax) if fmax > 0 else 0.0
    for leg in legs:
        draw_force_arrow(vis, f"{root}/forces/{leg}", 0.18 * r_marker)
    draw_com(vis, r_marker)
    has_swing = any(fr.swing_foot is not None for fr in frames)
    if has_swing:
        draw_swing(vis, 0.6 * r_marker)
    return legs, force_scale, has_swing, contact_sets


def _distinct_contacts(stances: list[list[Any]]) -> tuple[list[Any], list[set[int]]]:
    """The distinct contacts of all stances and, per stance, the indices of its contacts."""
    index: dict[tuple, int] = {}
    out: list[Any] = []
    sets: list[set[int]] = []
    for st in stances:
        s = set()
        for c in st:
            key = (c.name, *np.round(c.position, 6), *np.round(c.normal, 6), round(c.mu, 6))
            if key not in index:
                index[key] = len(out)
                out.append(c)
            s.add(index[key])
        sets.append(s)
    return out, sets


# ---------------------------------------------------------------------------- frame states


def _frame_state(
    i: int,
    frames: Sequence[ReplayFrame],
    prep: Prepared,
    contact_sets: list[set[int]],
    legs: list[str],
    force_scale: float,
    ground_z: float,
    has_swing: bool,
) -> dict[str, tuple[str, Any]]:
    """Everything a frame shows: {path: (kind, value)} with kind 'T' (4x4), 'visible', 'scale',
    'position'."""
    fr = frames[i]
    st: dict[str, tuple[str, Any]] = {}
    here = contact_sets[prep.stance_of[i]]
    for j in range(max((max(s) for s in contact_sets if s), default=-1) + 1):
        st[f"{ROOT}/stance/c{j}"] = ("visible", j in here)
    for k in range(len(prep.regions)):
        st[f"{ROOT}/region/r{k}"] = ("visible", prep.region_of[i] == k)
    for s in prep.polyhedral_only:
        st[f"{ROOT}/region/p{s}"] = ("visible", prep.stance_of[i] == s)
    for k in range(len(prep.actuation)):
        st[f"{ROOT}/actuation/a{k}"] = ("visible", prep.actuation_of[i] == k)
    com = np.asarray(fr.com, dtype=float)
    T = np.eye(4)
    T[:3, 3] = com
    st[f"{ROOT}/com"] = ("T", T)
    inside = prep.inside[i]
    st[f"{ROOT}/com/inside"] = ("visible", inside)
    st[f"{ROOT}/com/line_inside"] = ("visible", inside)
    st[f"{ROOT}/com/outside"] = ("visible", not inside)
    st[f"{ROOT}/com/line_outside"] = ("visible", not inside)
    length = max(float(com[2] - ground_z), 1e-4)
    st[f"{ROOT}/com/line_inside:scale"] = ("scale", [1.0, 1.0, length])
    st[f"{ROOT}/com/line_outside:scale"] = ("scale", [1.0, 1.0, length])
    contacts = {c.name: c for c in prep.stances[prep.stance_of[i]]}
    for leg in legs:
        f = prep.forces[i].get(leg)
        path = f"{ROOT}/forces/{leg}"
        if f is None or leg not in contacts or force_scale == 0:
            st[path] = ("visible", False)
            continue
        P, length = arrow_pose(contacts[leg].position, f, force_scale)
        st[path] = ("visible", True)
        st[path + ":T"] = ("T", P)
        st[f"{path}/shaft:scale"] = ("scale", [1.0, 1.0, length])
        st[f"{path}/head:position"] = ("position", [0.0, 0.0, length])
    if has_swing:
        sw = fr.swing_foot
        st[f"{ROOT}/swing"] = ("visible", sw is not None)
        if sw is not None:
            T = np.eye(4)
            T[:3, 3] = np.asarray(sw, dtype=float)
            st[f"{ROOT}/swing:T"] = ("T", T)
    return st


def _apply_state(vis: Any, state: dict[str, tuple[str, Any]]) -> None:
    for key, (kind, value) in state.items():
        path = key.split(":")[0]
        if kind == "T":
            vis[path].set_transform(value)
        elif kind == "visible":
            vis[path].set_property("visible", bool(value))
        else:
            vis[path].set_property(kind, [float(x) for x in value])


def _robot_state(rv: RobotVisual, path: str, q: FloatArray) -> dict[str, tuple[str, Any]]:
    return {
        f"{ROOT}/{path}/{part.name}": ("T", P)
        for part, P in zip(rv.parts, rv.placements(q), strict=True)
    }


def _as_terrain(terrain: Any) -> Any:
    if isinstance(terrain, str):
        from planner.terrain import terrain_from_spec

        return terrain_from_spec(terrain)
    for attr in ("height", "friction"):
        if not callable(getattr(terrain, attr, None)):
            raise InputError(f"terrain: expected a Terrain or a spec string, got {terrain!r}")
    return terrain


def _clip_window(window, terrain):
    b = getattr(terrain, "bounds", None)
    if b is None:
        return window
    xmin, xmax, ymin, ymax = window
    bx0, bx1, by0, by1 = (float(v) for v in b)
    clipped = (max(xmin, bx0), min(xmax, bx1), max(ymin, by0), min(ymax, by1))
    if clipped[0] >= clipped[1] or clipped[2] >= clipped[3]:
        return window
    return clipped


def _ground_under(terrain, com: FloatArray) -> FloatArray:
    return np.asarray(terrain.height(com[:, 0], com[:, 1]), dtype=float).reshape(-1)
