"""Per-camera feature sets and the orientation feature through the whole stack: the J1 chain
with mixed specs, the null-space bound, the sampler, servoing through the +-pi/2 ambiguity of
alpha, and plan files that rebuild the exact system."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import random_configuration
from reactionless.errors import ModelError, PlanFileError
from reactionless.planfile import PlanFile, read_plan, write_plan
from reactionless.planner import FeatureSampler
from reactionless.planner.direct import DirectServo
from reactionless.scenario import load_scenario
from reactionless.servo import CameraMount, EyeInHandSystem
from reactionless.verify import verify_plan
from reactionless.vision import FeatureSpec, PlanarTarget
from test_chain import system_seeing_targets

MIXED = [FeatureSpec(orientation=True), FeatureSpec(2, orientation=True)]  # 4 + 6 = 10 features


def test_measured_feature_change_matches_J1_with_mixed_specs(robot):
    """The chain test of test_chain.py with a different feature list per camera, alpha in both."""
    rng = np.random.default_rng(23)
    worst = 0.0
    for _ in range(10):
        q = random_configuration(robot, rng)
        system = system_seeing_targets(robot, q, rng, MIXED)
        assert system.m == 10 and [s.stop - s.start for s in system.camera_slices()] == [4, 6]
        st = system.evaluate(q)
        assert st.visible
        td = rng.normal(size=14) * 0.05
        v = st.robot.velocity(td)
        h = 1e-5
        fp = system.features(robot.integrate(q, v, h), st.features)
        fm = system.features(robot.integrate(q, v, -h), st.features)
        pred = st.J1 @ td
        scale = np.abs(st.J1).max(axis=1) * np.linalg.norm(td)
        worst = max(worst, float((np.abs((fp - fm) / (2 * h) - pred) / scale).max()))
    assert worst < 1e-6, worst


def test_feature_count_is_bounded_by_the_reactionless_null_space(robot):
    rng = np.random.default_rng(3)
    q = robot.home()
    full = FeatureSpec(0, orientation=True)
    with pytest.raises(ModelError, match=r"^12 features exceed the 11 dimensions .*14 joints - 3"):
        system_seeing_targets(robot, q, rng, [full, full])
    assert system_seeing_targets(robot, q, rng, [full, FeatureSpec(0)]).m == 11  # at the bound


def test_one_spec_for_all_cameras_still_works(robot):
    rng = np.random.default_rng(4)
    q = robot.home()
    shared = system_seeing_targets(robot, q, np.random.default_rng(4), FeatureSpec(1))
    listed = system_seeing_targets(robot, q, rng, [FeatureSpec(1)] * 2)
    assert shared.specs == listed.specs and shared.feature_names == listed.feature_names
    assert shared.spec == FeatureSpec(1) and shared.per_camera == 5
    with pytest.raises(ModelError, match="one FeatureSpec per camera"):
        EyeInHandSystem(robot, shared.mounts, [FeatureSpec()])


def test_sampler_spans_alpha_and_turns_the_corner_with_it():
    """alpha uniform between start and goal (padded); the corner's direction turns with alpha,
    so a sample at the goal's alpha puts the corner in the goal's direction."""
    sc = load_scenario("symmetric")
    system = EyeInHandSystem(sc.robot, sc.mounts, [FeatureSpec(0, True), FeatureSpec()])
    st = system.evaluate(sc.q_init)
    s_d = st.features.copy()
    s_d[3] += 0.8  # camera 1's goal turned by 0.8 rad: its corner too
    off = st.features[4:6] - st.features[:2]
    c, s = math.cos(0.8), math.sin(0.8)
    s_d[4:6] = s_d[:2] + np.array([c * off[0] - s * off[1], s * off[0] + c * off[1]])
    sampler = FeatureSampler(
        [m.camera for m in sc.mounts],
        list(st.observations),
        [s_d[sl] for sl in system.camera_slices()],
    )
    rng = np.random.default_rng(0)
    samples = np.array([sampler.sample(rng) for _ in range(2000)])
    a0 = st.features[3]
    assert samples[:, 3].min() >= a0 - 0.1 and samples[:, 3].max() <= a0 + 0.8 + 0.1
    assert samples[:, 3].max() - samples[:, 3].min() > 0.8
    phi = np.arctan2(samples[:, 5] - samples[:, 1], samples[:, 4] - samples[:, 0])
    turn = np.angle(np.exp(1j * (phi - math.atan2(off[1], off[0]) - (samples[:, 3] - a0))))
    assert np.abs(turn).max() <= np.deg2rad(5.0) + 1e-9  # only the padding beyond the rotation


def rolled_system(roll_deg: float = 85.0) -> tuple[EyeInHandSystem, np.ndarray, np.ndarray]:
    """The symmetric scenario's robot with camera 1's plate turned in its plane so that alpha
    starts at -85 deg, and a goal 0.3 rad further on camera 1's roll joint (alpha crosses
    -90 deg on the way)."""
    sc = load_scenario("symmetric")
    m0 = sc.mounts[0]
    ang = np.deg2rad(roll_deg)
    target = PlanarTarget.rectangle(
        m0.target.corners.mean(axis=0), [-1.0, 0.0, 0.0], 0.6, 0.4, up=[0, np.sin(ang), np.cos(ang)]
    )
    mounts = (CameraMount(m0.name, m0.frame, m0.camera, target), sc.mounts[1])
    system = EyeInHandSystem(sc.robot, mounts, [FeatureSpec(orientation=True)] * 2)
    st = system.evaluate(sc.q_init)
    q_d = sc.q_init.copy()
    q_d[7 + 6] += 0.3
    return system, sc.q_init, system.features(q_d, st.features)


def test_servo_through_the_half_turn_ambiguity_of_alpha():
    """The direct servo rolls camera 1 through alpha = -pi/2: alpha stays continuous and the
    servo converges (with alpha wrapped back into (-pi/2, pi/2] at the crossing, the error jumps
    by pi and the servo turns back and fails)."""
    system, q0, s_d = rolled_system()
    a0 = system.evaluate(q0).features[3]
    assert a0 > -math.pi / 2 > s_d[3]  # the goal lies beyond the crossing
    res = DirectServo(system, time_limit=30.0).run(q0, s_d)
    assert res.success, res.outcome.reason
    alpha = res.trajectory.features[:, 3]
    assert np.abs(np.diff(alpha)).max() < 0.05
    assert alpha[-1] == pytest.approx(s_d[3], abs=1e-3)


def test_plan_file_rebuilds_the_per_camera_system(tmp_path):
    """meta.cameras[i].features (and corner) written; verify rebuilds the same system; a file
    without the key (older format) means the same from its feature names; a list that
    contradicts the names is refused."""
    system, q0, s_d = rolled_system()
    system = EyeInHandSystem(
        system.robot, system.mounts, [FeatureSpec(orientation=True), FeatureSpec(1)]
    )
    st = system.evaluate(q0)
    q_d = q0.copy()
    q_d[7 + 6] += 0.2
    s_d = system.features(q_d, st.features)
    res = DirectServo(system, time_limit=30.0).run(q0, s_d)
    assert res.success, res.outcome.reason
    path = write_plan(
        tmp_path / "p.npz", res, system.robot, system.mounts, DirectServo(system).options
    )
    pf = read_plan(path)
    cams = pf.meta["cameras"]
    assert [c["features"] for c in cams] == [
        ["centroid", "area", "orientation"],
        ["centroid", "area", "corner"],
    ]
    assert "corner" not in cams[0] and cams[1]["corner"] == 1
    assert pf.feature_specs() == list(system.specs)
    verdict = verify_plan(pf)
    assert verdict.passed, [c for c in verdict.checks if not c.passed]
    old = {
        **pf.meta,
        "cameras": [{k: v for k, v in c.items() if k not in ("features", "corner")} for c in cams],
    }
    assert PlanFile(pf.path, pf.arrays, old).feature_specs() == list(system.specs)
    # a contradicting list is refused on reading
    import zipfile

    bad = dict(pf.meta)
    bad["cameras"] = [dict(cams[0], features=["centroid", "area"]), cams[1]]
    arrays = dict(np.load(path))
    arrays["meta"] = np.array(json.dumps(bad))
    np.savez(tmp_path / "bad.npz", **arrays)
    assert zipfile.is_zipfile(tmp_path / "bad.npz")
    with pytest.raises(PlanFileError, match=r"meta\.cameras\[0\]\.features: expected the features"):
        read_plan(tmp_path / "bad.npz")


def edited_symmetric(*edits: tuple[str, str]) -> dict:
    import tomllib

    from reactionless.scenario import scenario_text

    text = scenario_text("symmetric")[0]
    for old, new in edits:
        assert old in text
        text = text.replace(old, new, 1)
    return tomllib.loads(text)


def test_scenario_per_camera_lists_override_the_count():
    from reactionless.scenario import scenario_from_dict

    cam1 = 'frame = "arm1_camera"'
    data = edited_symmetric(
        (cam1, cam1 + '\nfeatures = ["centroid", "area", "orientation", "corner"]\ncorner = 2')
    )
    sc = scenario_from_dict(data)
    assert sc.specs == (FeatureSpec(2, orientation=True), FeatureSpec())  # cam2: its share of 6
    assert sc.n_features == 9 and sc.desired_features.shape == (9,)
    assert sc.system().feature_names[3:6] == ("cam1.alpha", "cam1.p2.x", "cam1.p2.y")
    # --features keeps today's meaning: every camera its share, lists or not
    assert scenario_from_dict(data, features=10).specs == (FeatureSpec(0), FeatureSpec(0))
    # the corner of a list defaults to [features] corner
    data = edited_symmetric(
        ("corner = 0", "corner = 3"), (cam1, cam1 + '\nfeatures = ["centroid", "area", "corner"]')
    )
    assert scenario_from_dict(data).specs == (FeatureSpec(3), FeatureSpec())
    # without [features] count every camera without a list has centroid and area
    data = edited_symmetric(("count = 6", ""), (cam1, cam1 + '\nfeatures = ["centroid", "area"]'))
    assert scenario_from_dict(data).specs == (FeatureSpec(), FeatureSpec())


def test_old_format_files_mean_what_they_meant():
    for count, spec in ((6, FeatureSpec()), (10, FeatureSpec(0))):
        sc = load_scenario("symmetric", features=count)
        assert sc.specs == (spec, spec) and sc.spec == spec and sc.n_features == count


def test_roll_with_translation_is_observed_and_servoed():
    """examples/roll-translation.toml: camera 1's goal rolled 0.5 rad with a translation. alpha
    sees the roll; the planner reaches the goal (seed 0) and the plan verifies."""
    from pathlib import Path

    from reactionless.planner import ImageSpaceRRT

    path = Path(__file__).resolve().parents[1] / "examples" / "roll-translation.toml"
    sc = load_scenario(str(path))
    assert sc.specs == (FeatureSpec(orientation=True),) * 2
    s0 = sc.system().evaluate(sc.q_init).features
    assert sc.desired_features[3] - s0[3] == pytest.approx(-0.5, abs=0.05)  # the image turns
    assert np.hypot(*(sc.desired_features[:2] - s0[:2])) > 50.0  # and moves [px]
    res = ImageSpaceRRT(sc.system(), sc.options).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.success, res.outcome.reason
    pf = PlanFile.from_result(res, sc.robot, sc.mounts, sc.options)
    verdict = verify_plan(pf)
    assert verdict.passed, [c for c in verdict.checks if not c.passed]
    err = (res.trajectory.features[-1] - sc.desired_features) * res.feature_scale
    assert abs(err[3]) < 1.0  # alpha within one scaled unit (~1 px of image motion)


def test_desired_alpha_from_joint_angles_is_the_shorter_turn():
    """Camera 1's plate turned so that alpha starts at -85 deg; the desired roll of 0.3 rad
    takes it past -90 deg: s_d holds -102 deg (the turn the joints make), not the wrapped +78."""
    from reactionless.scenario import scenario_from_dict

    cam1 = 'frame = "arm1_camera"'
    a = np.deg2rad(85.0)
    data = edited_symmetric(
        (cam1, cam1 + '\nfeatures = ["centroid", "area", "orientation"]'),
        ("up = [0.0, 0.0, 1.0]", f"up = [0.0, {float(np.sin(a))!r}, {float(np.cos(a))!r}]"),
        ("0.563598775598, 0.03, -0.03", "0.563598775598, 0.33, -0.03"),
    )
    sc = scenario_from_dict(data)
    a0 = sc.system().evaluate(sc.q_init).features[3]
    assert a0 == pytest.approx(-a, abs=1e-6)
    assert sc.desired_features[3] < -math.pi / 2
    assert sc.desired_features[3] - a0 == pytest.approx(-0.3, abs=0.1)
