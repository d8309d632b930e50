"""One meshcat animation from timed scene states, with only the key frames the picture needs.

A *state* is ``{key: (kind, value)}`` as ``planner.replay.draw`` builds it: ``key`` is a scene
path (a ``:suffix`` tells two properties of one node apart), ``kind`` is ``"T"`` (a 4x4 world
placement: a position and a quaternion track), ``"visible"`` (a step track), ``"scale"`` or
``"position"`` (vector3 tracks). Several sources, each with its own times (s), go into one
animation (the simulated robot's times need not be the plan's). Continuous tracks are reduced
by ``planner.replay.keyframes`` (``POSITION_TOLERANCE``, ``ANGLE_TOLERANCE_DEG``), step tracks
keep only their changes.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from planner.replay.keyframes import (
    ANGLE_TOLERANCE_DEG,
    POSITION_TOLERANCE,
    continuous_quaternions,
    reduce_discrete,
    reduce_linear,
    reduce_slerp,
)

FPS = 30  # meshcat animation frames per second (keyframe times are frame numbers / FPS)

State = dict[str, tuple[str, Any]]
#: One track: (node path, property, three.js type) -> (times (s), values).
Tracks = dict[tuple[str, str, str], tuple[list[float], list[Any]]]


def quaternion_xyzw(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w: three.js's order) of rotation matrices (..., 3, 3)."""
    from scipy.spatial.transform import Rotation

    return np.asarray(Rotation.from_matrix(np.asarray(R, dtype=float)).as_quat())


def collect_tracks(sources: Sequence[tuple[Sequence[float], Sequence[State]]]) -> Tracks:
    """Every track of the states, unreduced: one key per state that sets it."""
    tracks: Tracks = {}

    def add(path: str, prop: str, jstype: str, t: float, value: Any) -> None:
        times, values = tracks.setdefault((path, prop, jstype), ([], []))
        times.append(t)
        values.append(value)

    for times, states in sources:
        for t, st in zip(times, states, strict=True):
            for key, (kind, value) in st.items():
                path = key.split(":")[0]
                if kind == "T":
                    P = np.asarray(value, dtype=float)
                    add(path, "position", "vector3", float(t), P[:3, 3].copy())
                    add(path, "quaternion", "quaternion", float(t), P[:3, :3].copy())
                elif kind == "visible":
                    add(path, "visible", "boolean", float(t), bool(value))
                else:
                    add(path, kind, "vector3", float(t), np.asarray(value, dtype=float))
    return tracks


def reduce_track(prop: str, times: list[float], values: list[Any]) -> tuple[list[float], list]:
    """The kept keys of one track (times, values as plain lists for msgpack)."""
    if prop == "visible":
        keep = reduce_discrete(values)
        return [times[k] for k in keep], [bool(values[k]) for k in keep]
    if prop == "quaternion":  # the values are rotation matrices until here
        q = continuous_quaternions(quaternion_xyzw(np.array(values)))
        idx = reduce_slerp(times, q, np.radians(ANGLE_TOLERANCE_DEG))
        return [times[k] for k in idx], [[float(x) for x in q[k]] for k in idx]
    v = np.array(values, dtype=float)
    idx = reduce_linear(times, v, POSITION_TOLERANCE)
    return [times[k] for k in idx], [[float(x) for x in v[k]] for k in idx]


def animate(vis: Any, sources: Sequence[tuple[Sequence[float], Sequence[State]]]) -> Tracks:
    """Set one looping animation on ``vis`` from the sources; returns the reduced tracks."""
    from meshcat.animation import Animation, AnimationClip, AnimationTrack

    anim = Animation(default_framerate=FPS)
    reduced: Tracks = {}
    for (path, prop, jstype), (times, values) in collect_tracks(sources).items():
        kt, kv = reduce_track(prop, times, values)
        reduced[(path, prop, jstype)] = (kt, kv)
        node = vis[path].path
        clip = anim.clips.setdefault(node, AnimationClip(fps=FPS))
        frames = [float(t) * FPS for t in kt]
        clip.tracks[prop] = AnimationTrack(prop, jstype, frames, kv)
    vis.set_animation(anim, play=True, repetitions=np.inf)
    return reduced
