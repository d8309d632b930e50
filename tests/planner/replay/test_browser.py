"""Replay pages in a real headless Chromium (Debian's package driven by Playwright).

The pages open from file:// with no server; the tests wait until the page says every command
is applied, then compare screenshots: not blank, the robot where the camera looks (against the
same view with the robot hidden), different pictures at two animation times, no request
leaving file:// and data:, and one broken mesh (ANYmal B's base .dae, which three.js's
ColladaLoader throws on) not stopping the rest of the scene.
"""

from __future__ import annotations

import glob
import os

import numpy as np
import pytest
from PIL import Image
from replay_support import walk_frames

import robots
from planner.replay import ReplayFrame, write_html
from planner.replay.screenshot import browser, find_chromium, open_replay, shoot

pytestmark = pytest.mark.browser

CHROMIUM = find_chromium()
if CHROMIUM is None:
    pytest.skip(
        "no chromium found: install Debian's chromium package (apt-get install chromium; "
        "`make test` does it as root) to run the browser tests",
        allow_module_level=True,
    )

ROBOT_PATH = "/meshcat/crawlstance/robot"


@pytest.fixture(scope="module")
def ctx():
    with browser(CHROMIUM) as context:
        yield context


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    from planner.replay.stance import stance_frame, standing_q
    from planner.terrain import terrain_from_spec

    out = tmp_path_factory.mktemp("pages")
    robot = robots.load("solo12")
    terrain = terrain_from_spec("rough:seed=3,amplitude=0.05")
    frame = stance_frame(robot, terrain, standing_q(robot, terrain))
    scene = write_html("solo12", terrain, [frame], out / "scene.html")
    frames = walk_frames(robot)
    anim = write_html("solo12", "flat", frames, out / "anim.html")
    return {"scene": scene, "anim": anim, "frames": frames, "out": out}


def _img(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.int16)


def _changed(a: np.ndarray, b: np.ndarray, threshold: int = 24) -> np.ndarray:
    return np.abs(a - b).max(axis=2) > threshold


def test_scene_shows_the_robot_where_the_camera_looks(ctx, pages):
    page = open_replay(ctx, pages["scene"])
    try:
        assert page.evaluate("window.crawlstanceErrors") == []
        full = _img(shoot(page, pages["out"] / "full.png"))
        hidden = _img(shoot(page, pages["out"] / "hidden.png", hide=[ROBOT_PATH]))
    finally:
        page.close()
    # Not blank: many colours and real contrast.
    assert len(np.unique(full.reshape(-1, 3), axis=0)) > 500
    assert full.std() > 20
    # The robot's pixels: what changes when only the robot is hidden.
    mask = _changed(full, hidden)
    h, w = mask.shape
    assert mask.mean() > 0.02, f"robot covers only {mask.mean():.2%} of the picture"
    ys, xs = np.nonzero(mask)
    # The camera looks at the robot: its pixels are centred in the picture.
    assert abs(xs.mean() - w / 2) < 0.15 * w and abs(ys.mean() - h / 2) < 0.2 * h
    centre = mask[h // 3 : 2 * h // 3, w // 3 : 2 * w // 3]
    assert centre.mean() > 0.1


def test_animation_shows_different_pictures_at_two_times(ctx, pages):
    frames = pages["frames"]
    page = open_replay(ctx, pages["anim"])
    try:
        assert page.evaluate("window.crawlstanceErrors") == []
        duration = page.evaluate("window.crawlstanceDuration")
        assert duration == pytest.approx(frames[-1].t, abs=1e-6)
        start = _img(shoot(page, pages["out"] / "t0.png", t=0.0))
        end = _img(shoot(page, pages["out"] / "t1.png", t=frames[-1].t))
        again = _img(shoot(page, pages["out"] / "t0b.png", t=0.0))
        # The same time gives the same picture (seeking is deterministic) ...
        assert _changed(start, again).mean() < 0.001
        # ... and the robot moved, RH lifted, the stance changed: a different picture.
        start_no_robot = _img(shoot(page, pages["out"] / "t0h.png", t=0.0, hide=[ROBOT_PATH]))
    finally:
        page.close()
    moved = _changed(start, end)
    assert moved.mean() > 0.005, f"only {moved.mean():.3%} of the pixels changed"
    # Part of the change is the robot itself (its pixels at t = 0).
    robot_px = _changed(start, start_no_robot)
    assert (moved & robot_px).sum() > 0.05 * robot_px.sum()


def test_pages_make_no_network_requests(ctx, pages):
    seen: list[str] = []
    page = ctx.new_page()
    page.on("request", lambda r: seen.append(r.url))
    try:
        page.goto(pages["anim"].resolve().as_uri())
        page.wait_for_function("window.crawlstanceReady === true", timeout=60_000)
        page.wait_for_timeout(300)
    finally:
        page.close()
    assert seen, "the page load itself should be seen"
    assert all(u.startswith(("file:", "data:", "blob:")) for u in seen), seen


def test_one_broken_mesh_does_not_stop_the_scene(ctx, tmp_path):
    """ANYmal B's base .dae (as meshcat would embed it) throws in the viewer's JavaScript; the
    scene drawn after it must still appear."""
    import meshcat
    import meshcat.geometry as mg

    from planner.replay.html_recorder import HtmlRecorder

    robot = robots.load("anymal")
    dae = glob.glob(os.path.join(robot.package_dirs[0], "**", "anymal_base.dae"), recursive=True)
    if not dae:
        pytest.skip("ANYmal B's anymal_base.dae not found in example-robot-data")
    rec = HtmlRecorder()
    vis = meshcat.Visualizer(window=rec)
    vis["bad"].set_object(mg.DaeMeshGeometry.from_file(dae[0]), mg.MeshLambertMaterial())
    vis["good"].set_object(mg.Box([0.6, 0.6, 0.6]), mg.MeshLambertMaterial(color=0xFF0000))
    path = rec.write(tmp_path / "bad.html")
    page = open_replay(ctx, path)
    try:
        errors = page.evaluate("window.crawlstanceErrors")
        img = _img(shoot(page, tmp_path / "bad.png"))
    finally:
        page.close()
    assert len(errors) == 1 and "/meshcat/bad" in errors[0]
    red = (img[..., 0] > 150) & (img[..., 1] < 60) & (img[..., 2] < 60)
    assert red.mean() > 0.01, "the box after the broken mesh was not drawn"


def test_anymal_scene_renders_without_errors(ctx, tmp_path):
    robot = robots.load("anymal")
    q = np.array(robot.q_standing)
    from replay_support import flat_stance

    frame = ReplayFrame(0.0, q, flat_stance(robot, q), robot.com(q))
    path = write_html("anymal", "flat", [frame], tmp_path / "anymal.html")
    page = open_replay(ctx, path)
    try:
        assert page.evaluate("window.crawlstanceErrors") == []
        full = _img(shoot(page, tmp_path / "a.png"))
        hidden = _img(shoot(page, tmp_path / "b.png", hide=[ROBOT_PATH]))
    finally:
        page.close()
    assert _changed(full, hidden).mean() > 0.02


def test_play_button_runs_the_animation(ctx, pages):
    page = open_replay(ctx, pages["anim"])
    try:
        page.evaluate("t => window.crawlstanceSeek(t)", 0.0)
        assert page.evaluate("viewer.animator.playing") is False
        page.click("#crawlstance-play")
        # Time advances while playing (wall clock; a loaded machine only makes it slower).
        page.wait_for_function(
            "viewer.animator.playing && viewer.animator.time > 0.1", timeout=20_000
        )
        page.click("#crawlstance-play")
        assert page.evaluate("viewer.animator.playing") is False
        assert "/ 1.10 s" in page.inner_text("#crawlstance-clock")
    finally:
        page.close()


@pytest.fixture(scope="module")
def sim_page(tmp_path_factory):
    """A simulated-run replay: the simulated robot 4 cm to the side of the plan (so both show)."""
    from replay_support import plan_dict

    from planner.replay import replay_simulation_html

    frames = walk_frames(robots.load("solo12"))
    plan = plan_dict(frames)
    traj = []
    for k, fr in enumerate(frames):
        q = np.array(fr.q, dtype=float)
        q[1] += 0.04 + 0.002 * k
        traj.append({"t": fr.t, "q": q.tolist(), "stance": [c.name for c in fr.contacts]})
    out = tmp_path_factory.mktemp("sim")
    path = replay_simulation_html(plan, {"trajectory": traj}, out / "sim.html")
    return {"path": path, "out": out, "frames": frames}


def _meshes(page, node):
    return page.evaluate(
        """p => { var n = viewer.scene_tree;
                  for (var s of p.split('/').filter(x => x)) {
                    n = n.children[s]; if (n === undefined) return -1; }
                  var k = 0; n.object.traverse(o => { if (o.isMesh) k++; }); return k; }""",
        node,
    )


def test_simulated_replay_shows_both_robots_and_plays_with_its_chart(ctx, sim_page):
    page = open_replay(ctx, sim_page["path"])
    out = sim_page["out"]
    try:
        assert page.evaluate("window.crawlstanceErrors") == []
        n_robot = _meshes(page, ROBOT_PATH)
        n_planned = _meshes(page, "/meshcat/crawlstance/planned")
        assert n_robot > 5 and n_planned == n_robot
        full = _img(shoot(page, out / "both.png", t=0.5))
        no_sim = _img(shoot(page, out / "no_sim.png", t=0.5, hide=[ROBOT_PATH]))
        ghost = ["/meshcat/crawlstance/planned"]
        no_plan = _img(shoot(page, out / "no_plan.png", t=0.5, hide=ghost))
        # Both robots are in the picture, each where the other is not.
        sim_px, plan_px = _changed(full, no_sim), _changed(full, no_plan)
        assert sim_px.mean() > 0.01 and plan_px.mean() > 0.005
        assert (plan_px & ~sim_px).mean() > 0.002
        # The chart drew its series (the base error line is orange: #ffb000).
        orange = page.evaluate(
            """() => { var c = document.getElementById('crawlstance-chart');
                       var d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                       var k = 0; for (var i = 0; i < d.length; i += 4)
                         if (d[i] > 200 && d[i+1] > 140 && d[i+1] < 210 && d[i+2] < 80) k++;
                       return k; }"""
        )
        assert orange > 50
        data = page.evaluate("window.crawlstanceChart")
        assert len(data["t"]) == len(sim_page["frames"])
        # Playing moves the animation and the chart's cursor with it.
        page.evaluate("t => window.crawlstanceSeek(t)", 0.0)
        page.click("#crawlstance-play")
        page.wait_for_function(
            "viewer.animator.playing && window.crawlstanceChartTime > 0.1", timeout=20_000
        )
        page.evaluate("viewer.animator.pause()")
    finally:
        page.close()
