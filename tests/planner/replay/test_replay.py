"""Replay scenes and HTML without a browser: meshes, recorder bookkeeping, embedded commands."""

from __future__ import annotations

import html.parser
import json

import meshcat
import meshcat.geometry as mg
import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from replay_support import (
    WavyTerrain,
    decode_commands,
    flat_stance,
    linear_at,
    peer_placements,
    plan_dict,
    pose_errors,
    support_polygon,
    track_keys,
    walk_frames,
)

import robots
from planner.replay import ReplayFrame, replay_plan_html, write_html
from planner.replay import meshes as viz_mesh
from planner.replay.draw import draw_replay
from planner.replay.html_recorder import HtmlRecorder
from planner.replay.keyframes import ANGLE_TOLERANCE_DEG, POSITION_TOLERANCE
from planner.replay.robot import load_robot_visual

# ----------------------------------------------------------------------------- meshes


@settings(max_examples=25, deadline=None)
@given(cell=st.floats(0.002, 0.2), subdiv=st.integers(1, 3))
def test_decimate_stays_near_the_surface(cell, subdiv):
    sphere = trimesh.creation.icosphere(subdivisions=subdiv, radius=0.3)
    v, f = viz_mesh.decimate(sphere.vertices, sphere.faces, cell)
    assert len(f) <= len(sphere.faces)
    assert f.min() >= 0 and f.max() < len(v)
    assert np.all((f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2]))
    # Each merged vertex is the mean of original vertices inside one cell of side `cell`.
    d = np.linalg.norm(v[:, None, :] - sphere.vertices[None, :, :], axis=2).min(axis=1)
    assert d.max() <= cell * np.sqrt(3) + 1e-12
    # ... and stays within that distance of the sphere surface.
    assert np.abs(np.linalg.norm(v, axis=1) - 0.3).max() <= cell * np.sqrt(3) + 1e-9


def test_decimate_welds_a_mesh_split_per_face_like_trimesh():
    # A per-face (unwelded) mesh, as multi-material .dae files load; trimesh welds it as peer.
    box = trimesh.creation.box(extents=[0.3, 0.2, 0.1])
    split = box.vertices[box.faces].reshape(-1, 3)
    faces = np.arange(len(split)).reshape(-1, 3)
    v, f = viz_mesh.decimate(split, faces, 1e-6)
    welded = trimesh.Trimesh(split, faces, process=True)
    assert len(v) == len(welded.vertices) == 8
    assert len(f) == len(welded.faces) == 12
    assert trimesh.Trimesh(v, f).is_watertight
    assert trimesh.Trimesh(v, f).volume == pytest.approx(0.3 * 0.2 * 0.1, rel=1e-9)


@settings(max_examples=30, deadline=None)
@given(
    n=st.integers(3, 12),
    r=st.floats(0.05, 1.0),
    z0=st.floats(-1, 1),
    h=st.floats(0.01, 2.0),
)
def test_prism_volume_is_area_times_height(n, r, z0, h):
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
    poly = r * np.column_stack([np.cos(ang), np.sin(ang)])
    v, f = viz_mesh.prism(poly, z0, z0 + h)
    mesh = trimesh.Trimesh(v, f, process=False)
    area = 0.5 * n * r * r * np.sin(2 * np.pi / n)  # regular polygon, closed form
    assert mesh.is_watertight
    assert abs(mesh.volume) == pytest.approx(area * h, rel=1e-9)


@settings(max_examples=30, deadline=None)
@given(
    d=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
        lambda d: np.linalg.norm(d) > 1e-3
    ),
    mu=st.floats(0.1, 1.5),
)
def test_cone_opens_along_the_normal_with_half_angle_atan_mu(d, mu):
    n = np.array(d) / np.linalg.norm(d)
    apex = np.array([0.1, -0.2, 0.3])
    v, _ = viz_mesh.cone(apex, n, np.arctan(mu), 0.1, sides=16)
    rim = v[1:-1] - apex
    along = rim @ n
    radial = np.linalg.norm(rim - along[:, None] * n, axis=1)
    assert np.allclose(along, 0.1)
    assert np.allclose(radial / along, mu)
    R = viz_mesh.rotation_z_to(n)
    assert np.allclose(R @ [0, 0, 1], n) and np.allclose(R.T @ R, np.eye(3))


# ----------------------------------------------------------------------------- recorder


def test_recorder_keeps_meshcat_tree_semantics():
    rec = HtmlRecorder()
    vis = meshcat.Visualizer(window=rec)
    vis["a/b"].set_object(mg.Box([1, 1, 1]))
    vis["a/b"].set_property("visible", False)
    vis["a/b"].set_object(mg.Sphere(0.1))  # replaces the object and drops its properties
    vis["a/c"].set_object(mg.Box([1, 2, 3]))
    vis["a/c"].set_transform(np.eye(4))
    vis["a/c"].delete()
    cmds = _decoded(rec)
    kinds = [(c["type"], c["path"]) for c in cmds]
    assert kinds == [("set_object", "/meshcat/a/b")]
    assert cmds[0]["object"]["geometries"][0]["type"] == "SphereGeometry"


def _decoded(rec):
    import umsgpack

    return [_jsonable(umsgpack.unpackb(b)) for _label, b in rec.commands()]


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_jsonable(v) for v in x]
    if isinstance(x, (bytes, bytearray)) or type(x).__name__ == "Ext":
        return "<bytes>"
    return x


# ----------------------------------------------------------------------------- scenes


class _Refs(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs = []
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        for k, v in attrs:
            if k in ("src", "href") and v:
                self.refs.append((tag, k, v))


@pytest.fixture(scope="module")
def solo_scene(tmp_path_factory):
    robot = robots.load("solo12")
    q = np.array(robot.q_standing)
    contacts = flat_stance(robot, q)
    frame = ReplayFrame(0.0, q, contacts, robot.com(q), region=support_polygon(contacts))
    path = write_html("solo12", WavyTerrain(), [frame], tmp_path_factory.mktemp("s") / "s.html")
    return robot, path


def test_scene_html_is_small_self_contained_and_has_no_network_refs(solo_scene):
    _, path = solo_scene
    assert path.stat().st_size <= 5e6
    text = path.read_text()
    p = _Refs()
    p.feed(text)
    assert p.refs == [], f"external references: {p.refs}"
    assert "script" in p.tags
    assert "MeshCat.Viewer" in text


def test_scene_embeds_the_visual_model_and_never_the_collision_model(solo_scene):
    import example_robot_data

    _, path = solo_scene
    cmds = decode_commands(path)
    robot_parts = {
        c["path"].rsplit("/", 1)[-1]
        for c in cmds
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/crawlstance/robot/")
    }
    peer = example_robot_data.load("solo12")  # independent load of the same robot
    visual = {g.name for g in peer.visual_model.geometryObjects}
    collision = {g.name for g in peer.collision_model.geometryObjects}
    assert robot_parts == visual
    assert not (robot_parts & (collision - visual))
    assert not any("collision" in c["path"] for c in cmds)


def test_scene_draws_stance_region_and_com_in_the_right_places(solo_scene):
    robot, path = solo_scene
    cmds = decode_commands(path)
    paths = {c["path"] for c in cmds if c["type"] == "set_object"}
    for leg in ("LF", "RF", "LH", "RH"):
        assert any(p.startswith("/meshcat/crawlstance/stance/c") and p.endswith(f"/{leg}/cone")
                   for p in paths)  # fmt: skip
    assert "/meshcat/crawlstance/region/r0/prism" in paths
    assert "/meshcat/crawlstance/com/inside" in paths
    # The CoM node sits at the robot's CoM (pinocchio, through robots).
    T = next(
        c for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat/crawlstance/com"
    )
    m = np.array(T["matrix"]).reshape(4, 4).T
    assert np.allclose(m[:3, 3], robot.com(robot.q_standing), atol=1e-6)
    vis = {
        c["path"]: c["value"]
        for c in cmds
        if c["type"] == "set_property" and c["property"] == "visible"
    }
    assert vis["/meshcat/crawlstance/com/inside"] is True
    assert vis["/meshcat/crawlstance/com/outside"] is False
    # The prism's cross-section is the region: its vertices' xy are the support polygon's.
    prism = next(c for c in cmds if c["path"] == "/meshcat/crawlstance/region/r0/prism")
    arr = prism["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    xyz = np.frombuffer(arr.data if hasattr(arr, "data") else arr, dtype=np.float32).reshape(-1, 3)
    feet = np.array([c.position[:2] for c in flat_stance(robot, robot.q_standing)])
    for p in xyz[:, :2]:
        assert np.min(np.linalg.norm(feet - p, axis=1)) < 1e-5


@pytest.mark.parametrize("name", ["solo12", "anymal", "go2"])
def test_visual_meshes_touch_the_ground_when_standing(name):
    """robots puts the lowest foot point on z = 0 at q_standing; the decimated visual meshes,
    placed by pinocchio, must reach z = 0 too (checks mesh scale and placements)."""
    robot = robots.load(name)
    rv = load_robot_visual(name)
    zs = [
        (P[:3, :3] @ part.vertices.T + P[:3, 3:4])[2].min()
        for part, P in zip(rv.parts, rv.placements(np.array(robot.q_standing)), strict=True)
    ]
    assert min(zs) == pytest.approx(0.0, abs=0.012)


def test_com_outside_region_is_red(tmp_path):
    robot = robots.load("solo12")
    q = np.array(robot.q_standing)
    contacts = flat_stance(robot, q, legs=["LF", "RF", "LH"])  # RH lifted: the CoM is on the edge
    com = robot.com(q) + np.array([-0.1, -0.1, 0.0])  # moved well outside the LF-RF-LH triangle
    frame = ReplayFrame(0.0, q, contacts, com, region=support_polygon(contacts))
    cmds = decode_commands(write_html("solo12", WavyTerrain(), [frame], tmp_path / "r.html"))
    vis = {
        c["path"]: c["value"]
        for c in cmds
        if c["type"] == "set_property" and c["property"] == "visible"
    }
    assert vis["/meshcat/crawlstance/com/outside"] is True
    assert vis["/meshcat/crawlstance/com/inside"] is False


def test_bad_input_names_the_field(tmp_path):
    robot = robots.load("solo12")
    q = np.array(robot.q_standing)
    good = ReplayFrame(0.0, q, flat_stance(robot, q), robot.com(q))
    with pytest.raises(ValueError, match=r"frames\[0\]\.q"):
        write_html(
            "solo12",
            WavyTerrain(),
            [ReplayFrame(0.0, q[:-1], good.contacts, good.com)],
            tmp_path / "x.html",
        )
    with pytest.raises(ValueError, match=r"frames\[1\]\.t"):
        write_html(
            "solo12",
            WavyTerrain(),
            [good, ReplayFrame(-1.0, q, good.contacts, good.com)],
            tmp_path / "x.html",
        )
    with pytest.raises(ValueError, match="frames"):
        write_html("solo12", WavyTerrain(), [], tmp_path / "x.html")
    with pytest.raises(ValueError, match="polyhedral_edges"):
        write_html("solo12", WavyTerrain(), [good], tmp_path / "x.html", polyhedral_edges=(2,))
    with pytest.raises(ValueError, match="color_by"):
        write_html("solo12", WavyTerrain(), [good], tmp_path / "x.html", color_by="rainbow")


# ----------------------------------------------------------------------------- animation


@pytest.fixture(scope="module")
def solo_anim(tmp_path_factory):
    robot = robots.load("solo12")
    frames = walk_frames(robot)
    path = write_html("solo12", WavyTerrain(), frames, tmp_path_factory.mktemp("a") / "a.html")
    return robot, frames, path


def test_animation_tracks_stances_forces_and_robot(solo_anim):
    _, frames, path = solo_anim
    cmds = decode_commands(path)
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1 and cmds[-1]["type"] == "set_animation"
    clips = {a["path"]: a["clip"] for a in anims[0]["animations"]}
    fps = clips["/meshcat/crawlstance/com"]["fps"]

    def track(path, name):
        t = next(t for t in clips[path]["tracks"] if t["name"] == "." + name)
        return [(k["time"] / fps, k["value"]) for k in t["keys"]]

    # The RH contact (four-leg stance) is shown until RH lifts; LF's throughout (the same foot
    # point in both stances, drawn once).
    cmds_paths = {c["path"] for c in cmds if c["type"] == "set_object"}

    def contact_node(leg):
        (p,) = [p for p in cmds_paths if p.endswith(f"/{leg}/cone")]
        return p[: -len(f"/{leg}/cone")]

    rh = track(contact_node("RH"), "visible")
    lf = track(contact_node("LF"), "visible")
    t_switch = frames[len(frames) // 2].t
    assert rh[0] == (0.0, True) and all(v for _, v in lf)
    assert any((not v) and abs(t - t_switch) < 1e-5 for t, v in rh)
    # Force-arrow shafts: lengths proportional to the force norms (one scale for the scene), at
    # every frame time once the kept keys are interpolated (within the key-frame tolerance).
    times = np.array([fr.t for fr in frames])
    kt, kv = track_keys(clips["/meshcat/crawlstance/forces/LF/shaft"], "scale")
    lengths = linear_at(kt, kv, times)[:, 2]
    norms = np.array([np.linalg.norm(fr.forces["LF"]) for fr in frames])
    scale = kv[0, 2] / norms[0]  # the first key is always kept
    assert np.abs(lengths - scale * norms).max() <= POSITION_TOLERANCE + 1e-6
    # RH has no force after lift-off: its arrow is hidden.
    rh = track("/meshcat/crawlstance/forces/RH", "visible")
    assert rh[-1][1] is False
    # Every robot part follows q at every frame time (example-robot-data's own placements),
    # within the key-frame tolerance.
    want = peer_placements("solo12", [fr.q for fr in frames])
    err_p, err_deg = pose_errors(clips, "/meshcat/crawlstance/robot", times, want)
    assert err_p <= POSITION_TOLERANCE + 1e-6 and err_deg <= ANGLE_TOLERANCE_DEG + 1e-4


def test_plan_replay_from_plan_json(tmp_path):
    robot = robots.load("solo12")
    frames = walk_frames(robot, n=6)
    plan = plan_dict(frames)
    src = tmp_path / "plan.json"
    src.write_text(json.dumps(plan))
    out = replay_plan_html(src, tmp_path / "plan.html")
    cmds = decode_commands(out)
    anim = next(c for c in cmds if c["type"] == "set_animation")
    com = next(a for a in anim["animations"] if a["path"] == "/meshcat/crawlstance/com")
    kt, kv = track_keys(com["clip"], "position")
    got = linear_at(kt, kv, np.array([fr.t for fr in frames]))
    want = np.array([robot.com(fr.q) for fr in frames])  # pinocchio, through robots
    assert np.linalg.norm(got - want, axis=1).max() <= POSITION_TOLERANCE + 1e-6
    with pytest.raises(ValueError, match="frames"):
        replay_plan_html({**plan, "frames": []}, tmp_path / "bad.html")


@pytest.mark.parametrize("name", ["solo12", "go1"])
def test_part_placements_match_pinocchio_geometry_placements(name):
    """Peer: example-robot-data's own visual GeometryModel through updateGeometryPlacements."""
    import example_robot_data
    import pinocchio as pin

    peer = example_robot_data.load(name)
    rv = load_robot_visual(name)
    rng = np.random.default_rng(3)
    q = np.array(robots.load(name).q_standing)
    q[7:] += rng.uniform(-0.3, 0.3, q.size - 7)
    q[:3] += [0.1, -0.2, 0.05]
    q[3:7] = np.array([0.1, -0.05, 0.2, 1.0]) / np.linalg.norm([0.1, -0.05, 0.2, 1.0])
    data = peer.model.createData()
    gdata = pin.GeometryData(peer.visual_model)
    pin.forwardKinematics(peer.model, data, q)
    pin.updateGeometryPlacements(peer.model, data, peer.visual_model, gdata)
    for part, P in zip(rv.parts, rv.placements(q), strict=True):
        assert peer.visual_model.geometryObjects[part.index].name == part.name
        assert np.allclose(P, gdata.oMg[part.index].homogeneous, atol=1e-9)


@pytest.mark.slow
def test_every_known_robot_fits_in_10_mb(tmp_path):
    for name in robots.KNOWN:
        robot = robots.load(name)
        q = np.array(robot.q_standing)
        frame = ReplayFrame(0.0, q, flat_stance(robot, q), robot.com(q))
        path = write_html(name, WavyTerrain(), [frame], tmp_path / f"{name}.html")
        assert path.stat().st_size <= 10e6, f"{name}: {path.stat().st_size / 1e6:.1f} MB"


def test_recorder_tree_equals_meshcat_servers_tree():
    """Peer: meshcat's own server bookkeeping (ZMQWebSocketBridge.handle_zmq), fed the same
    commands through a stand-in socket, must build the same scene tree."""
    import umsgpack
    from meshcat.servers.tree import SceneTree, walk
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class Socket:
        def send(self, _msg):
            pass

    bridge = object.__new__(ZMQWebSocketBridge)  # no ports: only its tree logic runs
    bridge.tree = SceneTree()
    bridge.zmq_socket = Socket()
    bridge.websocket_pool = set()

    class Both:
        def __init__(self):
            self.rec = HtmlRecorder()

        def send(self, command):
            self.rec.send(command)
            data = command.lower()
            bridge.handle_zmq([data["type"].encode(), data["path"].encode(), umsgpack.packb(data)])

    both = Both()
    vis = meshcat.Visualizer(window=both)
    frames = walk_frames(robots.load("solo12"), n=4)

    draw_replay(vis, "solo12", WavyTerrain(), frames)
    vis["extra/a"].set_object(mg.Box([1, 1, 1]))
    vis["extra/a"].set_property("visible", False)
    vis["extra/a"].set_object(mg.Sphere(0.2))
    vis["extra/b"].set_object(mg.Box([1, 1, 1]))
    vis["extra/b"].delete()

    def flatten(tree):
        out = []
        for node in walk(tree):
            out.append((node.object, tuple(node.properties), node.transform, node.animation))
        return out

    assert flatten(both.rec.tree) == flatten(bridge.tree)


def test_failed_exact_region_warns_and_still_draws_polyhedral_outline(tmp_path, monkeypatch):
    import stability

    real = stability.feasible_region

    def exact_fails(contacts, method="exact", **kw):
        if method == "exact":
            raise RuntimeError("solver down")
        return real(contacts, method=method, **kw)

    monkeypatch.setattr(stability, "feasible_region", exact_fails)
    robot = robots.load("solo12")
    q = np.array(robot.q_standing)
    frame = ReplayFrame(0.0, q, flat_stance(robot, q), robot.com(q))
    with pytest.warns(UserWarning, match="no exact region"):
        out = write_html("solo12", WavyTerrain(), [frame], tmp_path / "p.html")
    paths = {c["path"] for c in decode_commands(out) if c["type"] == "set_object"}
    assert "/meshcat/crawlstance/region/p0/polyhedral8" in paths
    assert not any(p.endswith("/prism") for p in paths)


def test_mesh_cache_of_a_described_robot_stays_in_the_cache_folder(tmp_path, monkeypatch):
    """A robot description's path as the robot name must not send the mesh cache next to the
    description file (it did: an absolute name replaced the cache folder)."""
    from pathlib import Path

    from planner.replay.robot import _cache_file

    desc = Path(__file__).resolve().parents[3] / "examples" / "descriptions" / "vision60.toml"
    assert desc.is_file()
    monkeypatch.setenv("CRAWLSTANCE_CACHE", str(tmp_path))
    path = _cache_file(str(desc), str(desc), 1000)
    assert tmp_path in path.parents
