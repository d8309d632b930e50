"""Stance scenes and animated replays in meshcat: self-contained HTML or a live local server.

``write_html(robot_name, terrain, frames, path)`` draws the robot, the terrain, the contacts and
their friction cones, the force-witness arrows, the feasible prism with its exact and polyhedral
cross-sections, and the CoM (green inside the region, red outside) for a sequence of
``ReplayFrame``; with more than one frame the changes are a meshcat animation (play control in
the page's "Animations" menu). ``replay_plan_html`` does the same for a plan JSON
(docs/CONTRACTS.md). ``show_live`` draws the same scene into a meshcat server bound to
127.0.0.1 (``viz_server``).

Animated things and how: robot parts, CoM and force-arrow nodes get position/quaternion
keyframes; force-arrow shafts a ``scale`` property track (keyframes carry no scale) and heads a
``position`` track; stances, regions, the CoM colour and the swing marker ``visible`` tracks
with keys only where they change.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stability import Contact, FeasibleRegion

FloatArray = NDArray[np.float64]
FPS = 30  # meshcat animation frames per second (keyframe times are frame numbers / FPS)


@dataclass
class ReplayFrame:
    """One instant of a replay (world frame, metres, seconds, newtons).

    Attributes:
        t: time (s), increasing along the sequence.
        q: robot configuration (nq,), base quaternion x y z w.
        contacts: the stance's contacts (their ``name`` is the leg).
        com: whole-body CoM (3,).
        region: the exact feasible region of the stance; computed when None.
        forces: force witness per leg (N), or None (computed when the stability package offers
            ``force_witness``; otherwise no arrows).
        swing_foot: the swing foot's position (3,) or None.
    """

    t: float
    q: ArrayLike
    contacts: list[Contact]
    com: ArrayLike
    region: FeasibleRegion | None = None
    forces: Mapping[str, ArrayLike] | None = None
    swing_foot: ArrayLike | None = None
    label: str = field(default="", compare=False)


@dataclass
class _Prepared:
    frames: list[ReplayFrame]
    stance_of: list[int]  # frame -> stance index
    stances: list[list[Contact]]
    region_of: list[int]  # frame -> region index (-1: none)
    regions: list[FloatArray]
    polyhedral: list[dict[int, FloatArray]]  # per stance
    inside: list[bool]
    forces: list[dict[str, FloatArray]]
    polyhedral_only: list[int]  # stances with polyhedral outlines but no exact region drawn


def write_html(
    robot_name: str,
    terrain: Any,
    frames: Sequence[ReplayFrame],
    path: str | Path,
    polyhedral_edges: Sequence[int] = (8,),
    color_by: str = "height",
    title: str | None = None,
    caption: str = "",
) -> Path:
    """Write a self-contained HTML page (no server, no network) of the frames.

    Args:
        robot_name: a name ``robots.load`` knows (for example ``"solo12"``).
        terrain: a ``planner.terrain.base.Terrain`` or a terrain spec string.
        frames: one frame for a still scene, several for an animation (times increasing).
        path: output file.
        polyhedral_edges: pyramid sizes whose polyhedral cross-sections are outlined.
        color_by: ``"height"`` or ``"friction"`` for the terrain colours.
    Returns:
        The path written.
    """
    import meshcat

    from planner.replay.html_recorder import HtmlRecorder

    rec = HtmlRecorder()
    vis = meshcat.Visualizer(window=rec)
    info = draw_replay(vis, robot_name, terrain, frames, polyhedral_edges, color_by)
    name = title or f"crawlstance: {robot_name} on {info['terrain_spec']}"
    text = caption or f"{robot_name} | {info['terrain_spec']} | {len(info['frames'])} frame(s)"
    return rec.write(path, title=name, caption=text)


def show_live(
    robot_name: str,
    terrain: Any,
    frames: Sequence[ReplayFrame],
    polyhedral_edges: Sequence[int] = (8,),
    color_by: str = "height",
    seconds: float | None = None,
    open_browser: bool = False,
    announce: Callable[[str], Any] = print,
) -> None:
    """Draw the frames into a meshcat server bound to 127.0.0.1, print its URL and block for
    ``seconds`` (None: until Ctrl-C); the server process is stopped on the way out (normal
    end, Ctrl-C, SIGTERM or an error)."""
    import contextlib
    import io
    import signal

    import meshcat

    from planner.replay.live_server import local_server, wait

    def _terminate(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    import zmq
    from meshcat.visualizer import ViewerWindow

    # Sockets made after this never block the interpreter's exit on unsent messages once the
    # server is gone (meshcat's class-wide context uses zmq's default infinite linger).
    ViewerWindow.context.setsockopt(zmq.LINGER, 0)
    previous = signal.signal(signal.SIGTERM, _terminate)
    # A shell starts background jobs with SIGINT ignored, and Python then keeps it ignored: ask
    # for Ctrl-C explicitly so the promise "Ctrl-C stops the server" holds everywhere.
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with local_server() as server:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL too
                vis = meshcat.Visualizer(zmq_url=server.zmq_url)
            draw_replay(vis, robot_name, terrain, frames, polyhedral_edges, color_by)
            announce(f"meshcat: {server.web_url}  (zmq {server.zmq_url}; Ctrl-C to stop)")
            if open_browser:
                import webbrowser

                webbrowser.open(server.web_url, new=2)
            wait(seconds)
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)


def draw_replay(
    vis,
    robot_name: str,
    terrain: Any,
    frames: Sequence[ReplayFrame],
    polyhedral_edges: Sequence[int] = (8,),
    color_by: str = "height",
) -> dict[str, Any]:
    """Draw the whole replay into a meshcat Visualizer; returns a small summary dict."""
    from planner.replay import scene
    from planner.replay.robot import load_robot_visual

    frames = _validate_frames(frames)
    edges = _validate_edges(polyhedral_edges)
    if color_by not in ("height", "friction"):
        raise ValueError(f"color_by must be 'height' or 'friction', got {color_by!r}")
    terrain = _as_terrain(terrain)
    rv = load_robot_visual(robot_name)
    for i, fr in enumerate(frames):
        if np.asarray(fr.q).size != rv.model.nq:
            raise ValueError(
                f"frames[{i}].q: expected {rv.model.nq} values for {robot_name}, "
                f"got {np.asarray(fr.q).size}"
            )
    prep = _prepare(frames, edges, rv.mass)

    placements0 = [rv.placements(np.asarray(fr.q, dtype=float)) for fr in frames]
    pts = [np.asarray(fr.com, dtype=float) for fr in frames]
    pts += [c.position for st in prep.stances for c in st]
    pts += [P[:3, 3] for P in placements0[0]]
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

    scene.setup_view(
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
    scene.draw_terrain(vis, terrain, window, color_by)
    scene.draw_robot(vis, rv)

    root = scene.ROOT
    com_z = np.array([float(np.asarray(fr.com)[2]) for fr in frames])
    r_marker = 0.025 * size + 0.004
    for k, st in enumerate(prep.stances):
        scene.draw_stance(vis, f"{root}/stance/s{k}", st, 0.2 * size, 0.35 * r_marker)
    for k, poly in enumerate(prep.regions):
        used = [i for i, r in enumerate(prep.region_of) if r == k]
        stance_idx = prep.stance_of[used[0]]
        heights = np.asarray(terrain.height(poly[:, 0], poly[:, 1]), dtype=float).reshape(-1)
        z_ground = min(float(heights.min()), min(c.position[2] for c in prep.stances[stance_idx]))
        scene.draw_region(
            vis,
            f"{root}/region/r{k}",
            poly,
            prep.polyhedral[stance_idx],
            z_bottom=z_ground - 0.02,
            z_top=float(com_z[used].max()) + 0.15 * size,
            z_outline=float(np.median(com_z[used])),
            tube_radius=0.12 * r_marker,
        )
    # Polyhedral outlines of stances whose exact region failed still appear.
    for s in prep.polyhedral_only:
        used = [i for i in range(len(frames)) if prep.stance_of[i] == s]
        scene.draw_region(
            vis, f"{root}/region/p{s}", None, prep.polyhedral[s], 0, 0,
            float(np.median(com_z[used])), 0.12 * r_marker,
        )  # fmt: skip
    legs = sorted({leg for f in prep.forces for leg in f})
    fmax = max((float(np.linalg.norm(v)) for f in prep.forces for v in f.values()), default=0.0)
    force_scale = (0.45 * size / fmax) if fmax > 0 else 0.0
    for leg in legs:
        scene.draw_force_arrow(vis, f"{root}/forces/{leg}", 0.18 * r_marker)
    scene.draw_com(vis, r_marker)
    has_swing = any(fr.swing_foot is not None for fr in frames)
    if has_swing:
        scene.draw_swing(vis, 0.6 * r_marker)

    ground_z = _ground_under(terrain, np.array([np.asarray(fr.com, float) for fr in frames]))
    states = [
        _frame_state(i, frames, prep, rv, placements0[i], legs, force_scale, ground_z[i], has_swing)
        for i in range(len(frames))
    ]
    _apply_state(vis, states[0])
    if len(frames) > 1:
        _animate(vis, frames, states)
    return {
        "frames": frames,
        "terrain_spec": getattr(terrain, "spec", "terrain"),
        "stances": len(prep.stances),
        "regions": len(prep.regions),
        "inside": prep.inside,
        "window": window,
        "size": size,
    }


# ---------------------------------------------------------------------------- frame states


def _frame_state(i, frames, prep, rv, placements, legs, force_scale, ground_z, has_swing):
    """Everything a frame shows: {path: (kind, value)} with kind 'T' (4x4), 'visible', 'scale',
    'position'."""
    from planner.replay.scene import ROOT, arrow_pose

    fr = frames[i]
    st: dict[str, tuple[str, Any]] = {}
    for part, P in zip(rv.parts, placements, strict=True):
        st[f"{ROOT}/robot/{part.name}"] = ("T", P)
    for k in range(len(prep.stances)):
        st[f"{ROOT}/stance/s{k}"] = ("visible", prep.stance_of[i] == k)
    for k in range(len(prep.regions)):
        st[f"{ROOT}/region/r{k}"] = ("visible", prep.region_of[i] == k)
    for s in prep.polyhedral_only:
        st[f"{ROOT}/region/p{s}"] = ("visible", prep.stance_of[i] == s)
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


def _apply_state(vis, state) -> None:
    for key, (kind, value) in state.items():
        path = key.split(":")[0]
        if kind == "T":
            vis[path].set_transform(value)
        elif kind == "visible":
            vis[path].set_property("visible", bool(value))
        else:
            vis[path].set_property(kind, [float(x) for x in value])


def _animate(vis, frames, states) -> None:
    """One meshcat animation: keyframes every frame for transforms and scales, visibility keys
    only where it changes (discrete tracks)."""
    from meshcat.animation import Animation

    anim = Animation(default_framerate=FPS)
    last: dict[str, Any] = {}
    n = len(frames)
    for i, (fr, st) in enumerate(zip(frames, states, strict=True)):
        with anim.at_frame(vis, float(fr.t) * FPS) as af:
            for key, (kind, value) in st.items():
                path = key.split(":")[0]
                node = af[path]
                if kind == "T":
                    node.set_transform(value)
                elif kind == "visible":
                    v = bool(value)
                    if last.get(key) != v or i == n - 1:
                        node.set_property("visible", "boolean", v)
                        last[key] = v
                else:
                    node.set_property(kind, "vector3", [float(x) for x in value])
    vis.set_animation(anim, play=True, repetitions=np.inf)


# ---------------------------------------------------------------------------- preparation


def _prepare(frames: list[ReplayFrame], edges: tuple[int, ...], mass: float) -> _Prepared:
    from stability import feasible_region

    stances: list[list[Contact]] = []
    keys: dict[tuple, int] = {}
    stance_of = []
    for fr in frames:
        key = _stance_key(fr.contacts)
        if key not in keys:
            keys[key] = len(stances)
            stances.append(list(fr.contacts))
        stance_of.append(keys[key])

    exact_cache: dict[int, FeasibleRegion | None] = {}
    regions: list[FloatArray] = []
    region_keys: dict[bytes, int] = {}
    region_of = []
    inside = []
    for i, fr in enumerate(frames):
        reg = fr.region
        s = stance_of[i]
        if reg is None:
            if s not in exact_cache:
                exact_cache[s] = _try_region(feasible_region, stances[s], "exact", 8)
            reg = exact_cache[s]
        com_xy = np.asarray(fr.com, dtype=float)[:2]
        if reg is None or reg.is_empty or len(reg.vertices) < 3:
            region_of.append(-1)
            inside.append(False)
            continue
        v = np.round(np.asarray(reg.vertices, dtype=float), 9)
        rk = v.tobytes()
        if rk not in region_keys:
            region_keys[rk] = len(regions)
            regions.append(v)
        region_of.append(region_keys[rk])
        inside.append(bool(reg.contains(com_xy)))

    polyhedral: list[dict[int, FloatArray]] = []
    for st in stances:
        d: dict[int, FloatArray] = {}
        for e in edges:
            r = _try_region(feasible_region, st, "polyhedral", e)
            if r is not None and len(r.vertices) >= 3:
                d[e] = np.asarray(r.vertices, dtype=float)
        polyhedral.append(d)

    forces = [_frame_forces(fr, stances[stance_of[i]], mass) for i, fr in enumerate(frames)]
    with_region = {stance_of[i] for i in range(len(frames)) if region_of[i] >= 0}
    polyhedral_only = [s for s, d in enumerate(polyhedral) if d and s not in with_region]
    return _Prepared(
        frames, stance_of, stances, region_of, regions, polyhedral, inside, forces, polyhedral_only
    )


def _frame_forces(fr: ReplayFrame, contacts: list[Contact], mass: float) -> dict[str, FloatArray]:
    if fr.forces is not None:
        out = {}
        for leg, f in fr.forces.items():
            a = np.asarray(f, dtype=float).reshape(-1)
            if a.shape != (3,) or not np.all(np.isfinite(a)):
                raise ValueError(f"forces[{leg!r}]: expected 3 finite newtons, got {f!r}")
            out[str(leg)] = a
        return out
    try:
        from stability import force_witness  # type: ignore[attr-defined]
    except ImportError:
        return {}
    try:
        w = force_witness(contacts, np.asarray(fr.com, dtype=float)[:2], mass=mass)
    except Exception as exc:  # a display aid: never fail the replay on it
        warnings.warn(f"replay: no force witness ({exc})", stacklevel=3)
        return {}
    if w is None:
        return {}
    return {c.name or f"c{i}": np.asarray(w.forces[i], dtype=float) for i, c in enumerate(contacts)}


def _try_region(feasible_region, contacts, method: str, edges: int) -> FeasibleRegion | None:
    try:
        return feasible_region(contacts, method=method, edges=edges)
    except Exception as exc:  # a display aid: draw what we can, say what we could not
        warnings.warn(f"replay: no {method} region for this stance ({exc})", stacklevel=3)
        return None


def _stance_key(contacts: Sequence[Contact]) -> tuple:
    return tuple(
        (c.name, *np.round(c.position, 6).tolist(), *np.round(c.normal, 6).tolist(), round(c.mu, 6))
        for c in contacts
    )


def _validate_frames(frames: Sequence[ReplayFrame]) -> list[ReplayFrame]:
    out = list(frames)
    if not out:
        raise ValueError("frames: need at least one ReplayFrame, got none")
    prev = -np.inf
    for i, fr in enumerate(out):
        if not isinstance(fr, ReplayFrame):
            raise ValueError(f"frames[{i}]: expected a ReplayFrame, got {type(fr).__name__}")
        t = float(fr.t)
        if not np.isfinite(t) or t < prev:
            raise ValueError(
                f"frames[{i}].t: times must be finite and non-decreasing, got {fr.t!r}"
            )
        prev = t
        com = np.asarray(fr.com, dtype=float).reshape(-1)
        if com.shape != (3,) or not np.all(np.isfinite(com)):
            raise ValueError(f"frames[{i}].com: expected 3 finite numbers, got {fr.com!r}")
        if not fr.contacts:
            raise ValueError(f"frames[{i}].contacts: need at least one contact")
        if fr.swing_foot is not None and np.asarray(fr.swing_foot, dtype=float).size != 3:
            raise ValueError(f"frames[{i}].swing_foot: expected 3 numbers, got {fr.swing_foot!r}")
    return out


def _validate_edges(edges: Sequence[int]) -> tuple[int, ...]:
    out = []
    for e in edges:
        if isinstance(e, bool) or not isinstance(e, (int, np.integer)) or e < 3:
            raise ValueError(f"polyhedral_edges: each must be an integer >= 3, got {e!r}")
        out.append(int(e))
    return tuple(out)


def _as_terrain(terrain: Any) -> Any:
    if isinstance(terrain, str):
        from planner.terrain.base import terrain_from_spec  # type: ignore[import-not-found]

        return terrain_from_spec(terrain)
    for attr in ("height", "friction"):
        if not callable(getattr(terrain, attr, None)):
            raise ValueError(f"terrain: expected a Terrain or a spec string, got {terrain!r}")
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


# ---------------------------------------------------------------------------- plans


def frames_from_plan(plan: dict[str, Any]) -> list[ReplayFrame]:
    """ReplayFrames from a plan dict (docs/CONTRACTS.md); errors name the bad field."""
    if not isinstance(plan, dict):
        raise ValueError(f"plan: expected a JSON object, got {type(plan).__name__}")
    raw = plan.get("frames")
    if not isinstance(raw, list) or not raw:
        raise ValueError("plan.frames: expected a non-empty list")
    frames = []
    for i, f in enumerate(raw):
        where = f"plan.frames[{i}]"
        if not isinstance(f, dict):
            raise ValueError(f"{where}: expected an object")
        for key in ("t", "q", "contacts", "com"):
            if key not in f:
                raise ValueError(f"{where}.{key}: missing")
        contacts = []
        for j, c in enumerate(f["contacts"]):
            try:
                contacts.append(Contact(c["position"], c["normal"], c["mu"], name=c.get("leg", "")))
            except (KeyError, TypeError) as exc:
                raise ValueError(f"{where}.contacts[{j}]: bad contact ({exc})") from None
        forces = f.get("forces")
        frames.append(
            ReplayFrame(
                t=float(f["t"]),
                q=np.asarray(f["q"], dtype=float),
                contacts=contacts,
                com=np.asarray(f["com"], dtype=float),
                forces=forces if isinstance(forces, dict) else None,
                swing_foot=f.get("swing_foot"),
                label=str(f.get("phase", "")),
            )
        )
    return frames


def replay_plan_html(plan: Any, path: str | Path, **kwargs: Any) -> Path:
    """Write the HTML replay of a plan (a dict, a ``planner.plan.Plan`` or a path to its JSON,
    validated by ``planner.plan.load_plan``); keyword arguments go to ``write_html``."""
    from planner.plan import load_plan

    d = load_plan(plan).to_dict()
    frames = frames_from_plan(d)
    status = d.get("status", "?")
    reason = f" ({d['reason']})" if d.get("reason") else ""
    caption = kwargs.pop(
        "caption", f"{d['robot']} | {d['terrain']} | {len(frames)} frames | {status}{reason}"
    )
    return write_html(d["robot"], d["terrain"], frames, path, caption=caption, **kwargs)
