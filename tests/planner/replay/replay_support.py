"""Helpers for the replay tests: a stand-in terrain, stances and decoding of replay HTML."""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import numpy as np
import umsgpack

from planner.replay import ReplayFrame
from stability import Contact, FeasibleRegion


class WavyTerrain:
    """A smooth stand-in terrain (the Terrain contract: height, normal, friction, contact)."""

    def __init__(self, amplitude: float = 0.03, mu: float = 0.6, bounds=(-3.0, 3.0, -3.0, 3.0)):
        self.amplitude = amplitude
        self.mu = mu
        self.bounds = bounds
        self.spec = f"wavy:amplitude={amplitude}"

    def height(self, x, y):
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        return self.amplitude * np.sin(6 * x) * np.cos(5 * y)

    def normal(self, x, y):
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        a = self.amplitude
        gx = 6 * a * np.cos(6 * x) * np.cos(5 * y)
        gy = -5 * a * np.sin(6 * x) * np.sin(5 * y)
        n = np.stack([-gx, -gy, np.ones_like(gx)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def friction(self, x, y):
        x = np.asarray(x, dtype=float)
        return np.where(x > 0, self.mu, 0.8 * self.mu) + 0 * np.asarray(y, dtype=float)

    def contact(self, x, y, name=""):
        return Contact(
            [x, y, float(self.height(x, y))], self.normal(x, y), float(self.friction(x, y)), name
        )


def flat_stance(robot, q, legs=None, mu=0.6):
    """Contacts under the feet of ``robot`` at ``q`` (upward normals)."""
    pts = robot.contact_points(q)
    legs = legs or list(pts)
    return [Contact(pts[leg], [0, 0, 1], mu, name=leg) for leg in legs]


def support_polygon(contacts) -> FeasibleRegion:
    """The convex hull of the contacts' xy: the exact region of coplanar horizontal contacts
    with enough friction (a closed form, independent of the stability solvers)."""
    from scipy.spatial import ConvexHull

    xy = np.array([c.position[:2] for c in contacts])
    hull = ConvexHull(xy)
    return FeasibleRegion(xy[hull.vertices], method="support-polygon")


def decode_commands(html_path: str | Path) -> list[dict]:
    """The meshcat commands embedded in a replay page, decoded independently of the recorder."""
    text = Path(html_path).read_text(encoding="utf-8")
    m = re.search(
        r'<script id="crawlstance-commands" type="application/json">(.*?)</script>', text, re.S
    )
    assert m, "no embedded command block"
    items = json.loads(m.group(1).replace("<\\/", "</"))
    return [umsgpack.unpackb(base64.b64decode(b64)) for _label, b64 in items]


def walk_frames(robot, n=12):
    """Base slides forward 6 cm with the feet fixed; in the second half RH is lifted 4 cm: two
    stances, changing forces (made up, newtons), a swing marker while RH is up."""
    q0 = np.array(robot.q_standing)
    feet = robot.contact_points(q0)
    frames = []
    for i in range(n):
        s = i / (n - 1)
        base, rpy = robot.base_pose(q0)
        base = base + np.array([0.06 * s, 0, 0])
        lifted = i >= n // 2
        targets = dict(feet)
        if lifted:  # RH swings: up 4 cm
            targets["RH"] = feet["RH"] + np.array([0.0, 0.0, 0.04])
        q = robot.leg_ik(base, rpy, targets).q
        legs = ["LF", "RF", "LH"] if lifted else ["LF", "RF", "LH", "RH"]
        contacts = [c for c in flat_stance(robot, q0) if c.name in legs]
        w = robot.mass * 9.81
        forces = {c.name: np.array([0.02 * i, 0.0, w * (0.5 + s) / len(legs)]) for c in contacts}
        swing = feet["RH"] + np.array([0.0, 0.0, 0.04]) if lifted else None
        frames.append(
            ReplayFrame(0.1 * i, q, contacts, robot.com(q), region=support_polygon(contacts),
                        forces=forces, swing_foot=swing)
        )  # fmt: skip
    return frames


def plan_dict(frames, robot="solo12", terrain="flat", status="reached", reason=None) -> dict:
    """A plan JSON object (docs/CONTRACTS.md) made of replay frames."""

    def contact(c):
        return {"leg": c.name, "position": c.position.tolist(), "normal": c.normal.tolist(),
                "mu": c.mu}  # fmt: skip

    return {
        "robot": robot,
        "terrain": terrain,
        "margin": 0.02,
        "dt": 0.1,
        "start": [0.0, 0.0],
        "goal": [0.06, 0.0],
        "status": status,
        "reason": reason,
        "frames": [
            {
                "t": fr.t,
                "q": np.asarray(fr.q).tolist(),
                "phase": "shift" if len(fr.contacts) == 4 else "swing",
                "stance": [c.name for c in fr.contacts],
                "contacts": [contact(c) for c in fr.contacts],
                "com": np.asarray(fr.com).tolist(),
                "margin": 0.03,
            }
            for fr in frames
        ],
        "steps": [],
    }


# ----------------------------------------------------------------------------- animation tracks


def animation_clips(cmds) -> dict:
    """{node path: clip} of the page's one animation (decoded commands)."""
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1
    return {a["path"]: a["clip"] for a in anims[0]["animations"]}


def track_keys(clip, name):
    """(times in s, values (k, d)) of one track of a clip."""
    t = next(t for t in clip["tracks"] if t["name"] == "." + name)
    times = np.array([k["time"] for k in t["keys"]], dtype=float) / clip["fps"]
    return times, np.array([k["value"] for k in t["keys"]], dtype=float)


def linear_at(times, values, at):
    """A linearly interpolated track at times ``at`` (held before the first / after the last
    key, as three.js does)."""
    return np.column_stack([np.interp(at, times, values[:, j]) for j in range(values.shape[1])])


def slerp_at(times, quats_xyzw, at):
    """A slerp-interpolated rotation track at times ``at`` (scipy's Slerp, an implementation
    independent of the replay's); returns scipy Rotations."""
    from scipy.spatial.transform import Rotation, Slerp

    if len(times) == 1:
        return Rotation.from_quat(np.repeat(quats_xyzw, len(at), axis=0))
    at = np.clip(at, times[0], times[-1])
    return Slerp(times, Rotation.from_quat(quats_xyzw))(at)


def peer_placements(robot_name, qs):
    """Per q, {geometry name: 4x4 world placement} from example-robot-data's own visual model
    through pinocchio's updateGeometryPlacements (independent of planner.replay.robot)."""
    import example_robot_data
    import pinocchio as pin

    peer = example_robot_data.load(robot_name)
    data = peer.model.createData()
    gdata = pin.GeometryData(peer.visual_model)
    names = [g.name for g in peer.visual_model.geometryObjects]
    assert len(set(names)) == len(names)
    out = []
    for q in qs:
        pin.forwardKinematics(peer.model, data, np.asarray(q, dtype=float))
        pin.updateGeometryPlacements(peer.model, data, peer.visual_model, gdata)
        out.append({n: np.array(gdata.oMg[i].homogeneous) for i, n in enumerate(names)})
    return out


def pose_errors(clips, prefix, times, placements):
    """Largest position (m) and rotation (deg) error, over every node under ``prefix`` and
    every time, between the interpolated keys and the given placements ({name: 4x4} per time)."""
    from scipy.spatial.transform import Rotation

    worst_p, worst_a, n = 0.0, 0.0, 0
    for path, clip in clips.items():
        if not path.startswith(prefix + "/"):
            continue
        name = path[len(prefix) + 1 :]
        want = np.array([pl[name] for pl in placements])
        kt, kv = track_keys(clip, "position")
        got_p = linear_at(kt, kv, times)
        worst_p = max(worst_p, float(np.linalg.norm(got_p - want[:, :3, 3], axis=1).max()))
        qt, qv = track_keys(clip, "quaternion")
        got_r = slerp_at(qt, qv, times)
        diff = (got_r.inv() * Rotation.from_matrix(want[:, :3, :3])).magnitude()
        worst_a = max(worst_a, float(np.degrees(diff).max()))
        n += 1
    assert n > 0, f"no animated node under {prefix}"
    return worst_p, worst_a
