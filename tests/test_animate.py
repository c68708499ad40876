"""The animation page, tested in a real browser (headless Debian Chromium driven by Playwright):
the link poses in the page's three.js scene graph are Pinocchio's forward kinematics."""

from __future__ import annotations

import os
import re
import struct
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from reactionless.animate import load_motion, read_mesh, scene_data, write_html, write_video
from reactionless.animate.browser import CHROMIUM, launch, open_animation
from reactionless.animate.meshes import MeshError
from reactionless.animate.scene import urdf_visuals
from reactionless.errors import ReactionlessError
from reactionless.execute import simulate_execution
from reactionless.planfile import read_plan, write_plan
from reactionless.planner import ImageSpaceRRT
from reactionless.scenario import load_scenario

TOL = 1e-6  # [m] and rotation-matrix entries: the page's matrixWorld vs Pinocchio


@pytest.fixture(scope="module")
def plan_path(tmp_path_factory) -> Path:
    sc = load_scenario("symmetric")
    res = ImageSpaceRRT(sc.system(), sc.options).plan(sc.q_init, sc.desired_features, seed=0)
    path = tmp_path_factory.mktemp("animate") / "plan.npz"
    write_plan(path, res, sc.robot, sc.mounts, sc.options, sc.data)
    return path


def write_execution_file(path: Path, plan_path: Path, q: np.ndarray, t: np.ndarray) -> Path:
    """An execution file in the layout of ``reactionless execute`` (docs/execution.md): the
    executed motion under the plan-file names, ``meta.format`` "reactionless-execution"."""
    import json

    plan = read_plan(plan_path)
    meta = {
        "format": "reactionless-execution",
        "version": 1,
        "plan_file": plan_path.name,
        "joint_names": plan.meta["joint_names"],
        "feature_names": plan.meta["feature_names"],
    }
    np.savez_compressed(
        path,
        time=t,
        base_position=q[:, :3],
        base_quaternion=q[:, 3:7],
        joint_positions=q[:, 7:],
        meta=np.array(json.dumps(meta)),
    )
    return path


@pytest.fixture(scope="module")
def exec_path(plan_path) -> Path:
    """A synthetic execution file: the plan's joint rates re-simulated with 4 samples per plan
    interval (another rate than the plan's), then an offset on joint 1 growing to 0.3 rad so
    that it differs visibly from the plan."""
    plan = read_plan(plan_path)
    robot = plan.robot()
    dt = plan.meta["dt"]
    rates = np.repeat(plan["joint_velocities"], 4, axis=0)[3:]  # row i held over (t_i-1, t_i]
    ex = simulate_execution(robot, plan.configurations()[0], rates, dt / 4)
    q = ex.q.copy()
    q[:, 7] += np.linspace(0.0, 0.3, len(q))
    t = np.arange(len(q)) * dt / 4
    return write_execution_file(plan_path.with_name("exec.npz"), plan_path, q, t)


def _chromium_or_skip(path: str = CHROMIUM) -> None:
    """Skip (outside CI) or fail (CI=true) when there is no browser at ``path``."""
    if Path(path).exists():
        return
    reason = f"no Chromium at {path} (apt-get install -y chromium)"
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI must run the browser test: {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def browser():
    _chromium_or_skip()
    try:
        from playwright import sync_api
    except ImportError:
        if os.environ.get("CI") == "true":
            pytest.fail("CI must run the browser test: pip install playwright (the test extra)")
        pytest.skip("playwright is not installed (pip install '.[test]')")
    with sync_api.sync_playwright() as p:
        b = launch(p)
        yield b
        b.close()


def open_page(browser, html: Path):
    return open_animation(browser, html)


def page_matrix(page, name: str) -> np.ndarray:
    """``matrixWorld`` of the scene-graph object ``name`` (three.js: column-major)."""
    el = page.evaluate(
        "(n) => { const o = window.scene.getObjectByName(n); o.updateWorldMatrix(true, false);"
        " return o ? Array.from(o.matrixWorld.elements) : null; }",
        name,
    )
    assert el is not None, f"no object {name!r} in the page's scene"
    return np.array(el).reshape(4, 4).T


def canvas_is_blank(page) -> bool:
    return page.evaluate(
        """() => { const c = document.querySelector('#view3d canvas');
        const gl = c.getContext('webgl2') || c.getContext('webgl');
        const px = new Uint8Array(c.width * c.height * 4);
        gl.readPixels(0, 0, c.width, c.height, gl.RGBA, gl.UNSIGNED_BYTE, px);
        let dark = 0; for (let i = 0; i < px.length; i += 4) if (px[i] < 200) dark++;
        return dark < 100; }"""
    )


def test_page_link_poses_are_pinocchio_forward_kinematics(browser, plan_path, tmp_path):
    html = write_html(load_motion(plan_path), tmp_path / "plan.html")
    page, errors, requests = open_page(browser, html)
    assert not canvas_is_blank(page)
    n = page.evaluate("window.animation.nFrames")
    page.locator("#slider").fill(str(n - 1))
    assert page.evaluate("window.animation.frame") == n - 1
    plan = read_plan(plan_path)
    robot = plan.robot()
    q_last = plan.configurations()[-1]
    assert n == len(plan.configurations())
    for link in ("arm1_camera", "arm2_link4", "base"):
        expected = robot.frame_placement(q_last, link).homogeneous
        got = page_matrix(page, f"planned:{link}")
        assert np.abs(got - expected).max() < TOL, link
    # and at the start the same link is elsewhere (the slider moved the scene)
    page.locator("#slider").fill("0")
    assert np.abs(page_matrix(page, "planned:arm1_camera") - expected).max() > 1e-3
    assert "base attitude drift" in page.locator("#readout").inner_text()
    assert not errors, errors
    assert all(u.startswith(("file:", "blob:", "data:")) for u in requests), requests
    page.close()


def test_page_cylinder_visual_lies_along_the_link(browser, plan_path, tmp_path):
    """URDF cylinders lie along z, three.js ones along y: the page turns them. The world bounding
    box of the page's cylinder of a link (every vertex) is that of the URDF's cylinder placed by
    Pinocchio (ends at z = 0 and 1 m of the link frame, radius 0.04 m)."""
    html = write_html(load_motion(plan_path), tmp_path / "plan.html")
    page, errors, _ = open_page(browser, html)
    plan = read_plan(plan_path)
    M = plan.robot().frame_placement(plan.configurations()[0], "arm1_link2")
    e0, e1 = M.act(np.zeros(3)), M.act(np.array([0.0, 0.0, 1.0]))
    axis = M.rotation[:, 2]
    r = 0.04 * np.sqrt(np.clip(1 - axis**2, 0, 1))
    lo_exp, hi_exp = np.minimum(e0, e1) - r, np.maximum(e0, e1) + r
    box = page.evaluate(
        "() => { const THREE_Box3 = window.animation.Box3;"
        " const o = window.scene.getObjectByName('planned:arm1_link2').children"
        ".find(c => c.isMesh); const b = new THREE_Box3().setFromObject(o, true);"
        " return [b.min.toArray(), b.max.toArray()]; }"
    )
    lo, hi = np.array(box)
    assert np.abs(lo - lo_exp).max() < 2e-3 and np.abs(hi - hi_exp).max() < 2e-3, (lo, lo_exp)
    assert not errors, errors
    page.close()


def test_page_shows_executed_motion_beside_the_plan(browser, exec_path, tmp_path):
    motion = load_motion(exec_path)
    assert motion.executed_q is not None
    html = write_html(motion, tmp_path / "exec.html")
    page, errors, _ = open_page(browser, html)
    n = page.evaluate("window.animation.nFrames")
    page.locator("#slider").fill(str(n - 1))
    robot = motion.plan.robot()
    executed = robot.frame_placement(motion.executed_q[-1], "arm1_camera").homogeneous
    planned = robot.frame_placement(motion.plan.configurations()[-1], "arm1_camera").homogeneous
    got = page_matrix(page, "executed:arm1_camera")
    assert np.abs(got - executed).max() < TOL
    assert np.abs(page_matrix(page, "planned:arm1_camera") - planned).max() < TOL
    assert np.abs(executed - planned).max() > 1e-2
    assert "executed" in page.locator("#readout").inner_text()
    assert not errors, errors
    page.close()


def test_page_is_self_contained(plan_path, tmp_path):
    html = write_html(load_motion(plan_path), tmp_path / "plan.html").read_text()
    assert "https://" not in html.split("three.js", 1)[0]  # nothing fetched from a CDN
    assert not re.search(r"<(script|img|iframe)[^>]*\ssrc=|<link\s[^>]*href=", html)
    assert "The MIT License" in html  # three.js's licence travels with it


def test_execution_file_needs_every_executed_key(exec_path, tmp_path):
    with np.load(exec_path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files if k != "base_quaternion"}
    bad = tmp_path / "bad.npz"
    np.savez(bad, **arrays)
    with pytest.raises(ReactionlessError, match="lacks base_quaternion"):
        load_motion(bad)


def test_execution_file_finds_its_plan_or_asks_for_it(exec_path, plan_path, tmp_path):
    moved = tmp_path / "elsewhere.npz"
    moved.write_bytes(exec_path.read_bytes())
    with pytest.raises(ReactionlessError, match="give it with --plan"):
        load_motion(moved)
    assert load_motion(moved, plan_path).executed_q is not None
    with pytest.raises(ReactionlessError, match="not an execution file"):
        load_motion(plan_path, plan_path)


def test_executed_samples_nearest_the_plan_times(exec_path):
    from reactionless.animate.scene import on_plan_times

    motion = load_motion(exec_path)
    idx = on_plan_times(motion)
    t = motion.plan["time"]
    assert np.allclose(motion.executed_time[idx], t)  # 4 executed samples per plan interval
    assert np.array_equal(idx, 4 * np.arange(len(t)))


def test_link_poses_follow_the_plan(plan_path):
    D = scene_data(load_motion(plan_path))
    plan = read_plan(plan_path)
    robot = plan.robot()
    j = D["links"].index("arm2_camera")
    for i in (0, len(D["planned"]["poses"]) // 2, -1):
        row = np.array(D["planned"]["poses"][i][7 * j : 7 * j + 7])
        M = robot.frame_placement(plan.configurations()[i], "arm2_camera")
        assert np.allclose(pin.XYZQUATToSE3(row).homogeneous, M.homogeneous, atol=1e-8)
    assert D["planned"]["drift_deg"][0] == 0.0
    assert D["status"] == "success" and D["executed"] is None


# -- meshes ---------------------------------------------------------------------------------------
TETRA = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
TRIS = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def write_binary_stl(path: Path) -> None:
    body = b"".join(struct.pack("<12fH", 0, 0, 0, *TETRA[t].ravel(), 0) for t in TRIS)
    path.write_bytes(b"\0" * 80 + struct.pack("<I", len(TRIS)) + body)


def test_stl_and_obj_meshes_are_read(tmp_path):
    write_binary_stl(tmp_path / "t.stl")
    v, f = read_mesh(tmp_path / "t.stl", (2, 2, 2))
    assert np.allclose(v[f], 2 * TETRA[TRIS])
    ascii_stl = (
        "solid t\n"
        + "".join(
            "facet normal 0 0 0\nouter loop\n"
            + "".join(f"vertex {x} {y} {z}\n" for x, y, z in TETRA[t])
            + "endloop\nendfacet\n"
            for t in TRIS
        )
        + "endsolid t\n"
    )
    (tmp_path / "a.stl").write_text(ascii_stl)
    v, f = read_mesh(tmp_path / "a.stl")
    assert np.allclose(v[f], TETRA[TRIS])
    obj = "".join(f"v {x} {y} {z}\n" for x, y, z in TETRA) + "f 1 2 3 4\n"  # a quad: 2 triangles
    (tmp_path / "q.obj").write_text(obj)
    v, f = read_mesh(tmp_path / "q.obj")
    assert f.tolist() == [[0, 1, 2], [0, 2, 3]]
    (tmp_path / "x.dae").write_text("<COLLADA/>")
    with pytest.raises(MeshError, match="only STL and OBJ"):
        read_mesh(tmp_path / "x.dae")


def test_urdf_mesh_visual_is_found_through_package_uri(tmp_path):
    (tmp_path / "meshes").mkdir()
    write_binary_stl(tmp_path / "meshes" / "link.stl")
    urdf = (
        '<robot name="r"><link name="base"><visual>'
        '<origin xyz="0 0 1" rpy="0 0 1.5707963267948966"/>'
        '<geometry><mesh filename="package://my_robot/meshes/link.stl" scale="0.5 0.5 0.5"/>'
        '</geometry><material name="m"><color rgba="1 0 0 1"/></material></visual></link></robot>'
    )
    (v,) = urdf_visuals(urdf, [tmp_path])
    assert v["type"] == "mesh" and v["color"] == [1.0, 0.0, 0.0, 1.0] and v["xyz"] == [0, 0, 1]
    assert np.allclose(v["quat"], [0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)])
    assert np.allclose(
        np.reshape(v["vertices"], (-1, 3))[np.reshape(v["faces"], (-1, 3))], 0.5 * TETRA[TRIS]
    )
    with pytest.raises(MeshError, match="not found"):
        urdf_visuals(urdf, [tmp_path / "elsewhere"])


# -- video ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("ext", ["gif", "mp4"])
def test_video_is_written_with_a_named_renderer(plan_path, tmp_path, ext):
    path, renderer = write_video(
        load_motion(plan_path), tmp_path / f"plan.{ext}", "matplotlib", max_frames=4
    )
    assert renderer == "matplotlib" and path.exists()
    data = path.read_bytes()
    if ext == "gif":
        from PIL import Image

        with Image.open(path) as im:
            assert im.n_frames == 4
    else:
        assert data[4:8] == b"ftyp"
    with pytest.raises(ReactionlessError, match="choose a .mp4 or .gif"):
        write_video(load_motion(plan_path), tmp_path / "plan.avi")


def _mujoco_frames_or_skip(D, idx, centre, radius):
    from reactionless.animate.mjvideo import RendererUnavailable, render_frames

    try:
        return render_frames(D, idx, centre, radius, width=320, height=240)
    except RendererUnavailable as exc:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must run the MuJoCo renderer (MUJOCO_GL=egl): {exc}")
        pytest.skip(f"no offscreen GL context for MuJoCo here: {exc}")


def test_mujoco_video_scene_carries_every_visual_and_plate(plan_path):
    """One mocap body per link, one geom per URDF visual (boxes at half their size) and one
    plate per camera target."""
    import mujoco

    from reactionless.animate.mjvideo import build_scene
    from reactionless.animate.scene import scene_data

    D = scene_data(load_motion(plan_path))
    model, mocap = build_scene(D, 320, 240)
    assert model.nmocap == len(D["links"]) == len(mocap)
    assert model.ngeom == len(D["visuals"]) + len(D["cameras"])
    boxes = [v for v in D["visuals"] if v["type"] == "box"]
    box_sizes = model.geom_size[model.geom_type == mujoco.mjtGeom.mjGEOM_BOX]
    for v in boxes:  # the plates are boxes too; every URDF box is among them at half size
        assert np.any(np.all(np.isclose(box_sizes, np.asarray(v["size"]) / 2), axis=1))


def test_mujoco_video_frames_follow_the_link_poses(plan_path):
    """The base box is drawn where the scene data puts the base: moving the base's pose in the
    data moves the rendered pixels, and the frames are not blank."""
    from reactionless.animate.scene import scene_data
    from reactionless.animate.video import _limits

    D = scene_data(load_motion(plan_path))
    centre, radius = _limits(D)
    (a,) = _mujoco_frames_or_skip(D, np.array([0]), centre, radius)
    assert a.shape == (240, 320, 3) and a.std() > 1.0
    base = D["links"].index(D["base_link"])
    row = list(D["planned"]["poses"][0])
    row[7 * base] += 1.5  # the base 1.5 m along x
    D["planned"]["poses"][0] = row
    (b,) = _mujoco_frames_or_skip(D, np.array([0]), centre, radius)
    assert np.abs(a.astype(int) - b.astype(int)).sum() > 1000


def test_auto_renderer_names_mujoco_or_says_why_not(plan_path, tmp_path):
    path, renderer = write_video(load_motion(plan_path), tmp_path / "v.gif", max_frames=2)
    assert path.exists()
    assert renderer == "mujoco" or renderer.startswith("matplotlib (mujoco unavailable")


def test_ci_does_not_skip_the_browser_test(monkeypatch):
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI must run"):
        _chromium_or_skip("/nonexistent/chromium")
    monkeypatch.setenv("CI", "false")
    with pytest.raises(pytest.skip.Exception, match="no Chromium"):
        _chromium_or_skip("/nonexistent/chromium")


# -- CLI ------------------------------------------------------------------------------------------
def test_cli_animate_says_which_files_it_wrote(plan_path, tmp_path):
    from conftest import run_cli

    out = tmp_path / "page.html"
    r = run_cli(
        "animate",
        str(plan_path),
        "--out",
        str(out),
        "--video",
        str(tmp_path / "v.gif"),
        "--max-frames",
        "2",
        "--renderer",
        "matplotlib",
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    assert f"wrote {out}" in r.stdout and "renderer: matplotlib" in r.stdout
    assert out.exists() and (tmp_path / "v.gif").exists()
    bad = run_cli("animate", str(plan_path), "--video", str(tmp_path / "v.avi"))
    assert bad.returncode == 2 and "choose a .mp4 or .gif" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_cli_robot_figure_says_which_file_it_wrote(tmp_path):
    from conftest import run_cli

    png = tmp_path / "model.png"
    r = run_cli("robot", "--figure", str(png))
    assert r.returncode == 0 and f"wrote {png}" in r.stdout and png.exists()


def test_page_draws_a_mesh_visual_where_pinocchio_puts_its_link(browser, plan_path, tmp_path):
    """A URDF <mesh> (binary STL next to the plan) becomes a triangle mesh in the page, child of
    its link, its vertices where the link's Pinocchio pose and the visual origin put them."""
    import json

    write_binary_stl(tmp_path / "tetra.stl")
    with np.load(plan_path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"]))
    visual = (
        '<visual><origin xyz="0.1 0.2 0.3" rpy="0 0 0"/><geometry>'
        '<mesh filename="tetra.stl" scale="0.5 0.5 0.5"/></geometry></visual>'
    )
    link = '<link name="arm2_link3">'
    assert link in meta["urdf"]
    meta["urdf"] = meta["urdf"].replace(link, link + visual, 1)
    arrays["meta"] = np.array(json.dumps(meta))
    plan_file = tmp_path / "mesh_plan.npz"
    np.savez_compressed(plan_file, **arrays)
    html = write_html(load_motion(plan_file), tmp_path / "mesh.html")
    page, errors, _ = open_page(browser, html)
    n = page.evaluate("window.animation.nFrames")
    page.locator("#slider").fill(str(n - 1))
    pts = page.evaluate(
        "() => { const o = window.scene.getObjectByName('visual:arm2_link3:mesh');"
        " const p = o.geometry.attributes.position; const out = [];"
        " for (let i = 0; i < p.count; i++) {"
        "   const v = new window.animation.Vector3().fromBufferAttribute(p, i)"
        ".applyMatrix4(o.matrixWorld); out.push(v.toArray()); } return out; }"
    )
    plan = read_plan(plan_file)
    M = plan.robot().frame_placement(plan.configurations()[-1], "arm2_link3")
    expected = (0.5 * TETRA[TRIS].reshape(-1, 3) + [0.1, 0.2, 0.3]) @ M.rotation.T + M.translation
    assert np.abs(np.array(pts) - expected).max() < 1e-6
    assert not errors, errors
    page.close()
