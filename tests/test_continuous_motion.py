"""Issue 11: the extension integrates the reactionless law at fourth order, the plan file
(version 2) states the continuous joint motion between samples (cubic Hermite), and ``verify``
re-simulates exactly that representation with its 1e-9 rad limit (version 1: 1e-4 rad)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from reactionless.errors import OptionsError
from reactionless.execute import simulate_execution
from reactionless.planfile import read_plan, write_plan
from reactionless.planner import DirectServo, PlannerOptions
from reactionless.planner.extension import law_step
from reactionless.robot.hermite import hermite_point
from reactionless.scenario import load_scenario
from reactionless.servo import reactionless_velocity
from reactionless.verify import THRESHOLDS, verify_plan


# -- the integrator's order ------------------------------------------------------------------------
def _flow(system, q0, sdot, T, n, integrator):
    """``n`` steps of ``law_step`` over ``T`` [s] with the feature rate held."""
    q, ref = q0, None
    for _ in range(n):
        st = system.evaluate(q, ref)
        v = reactionless_velocity(st.law.J_r, st.B_r, sdot)
        q, _ = law_step(system, q, v, sdot, T / n, st.features, integrator)
        ref = st.features
    return q


@pytest.fixture(scope="module")
def symmetric():
    return load_scenario("symmetric")


def test_rk4_step_converges_at_fourth_order_and_euler_at_first(symmetric):
    """Error of the end configuration (base pose and joints) against a fine reference: halving
    the step divides it by ~16 for "rk4", by ~2 for "euler"."""
    sc = symmetric
    system = sc.system()
    st0 = system.evaluate(sc.q_init)
    sdot = -2.0 * (st0.features - sc.desired_features)  # a fast, held feature rate
    T = 0.8
    ref = _flow(system, sc.q_init, sdot, T, 128, "rk4")
    model = system.robot.model

    def err(n, integrator):
        return np.abs(
            pin.difference(model, ref, _flow(system, sc.q_init, sdot, T, n, integrator))
        ).max()

    e = [err(n, "rk4") for n in (2, 4, 8)]
    for coarse, fine in zip(e, e[1:], strict=False):
        assert 12 < coarse / fine < 20, e
    e1 = [err(n, "euler") for n in (8, 16)]
    assert 1.6 < e1[0] / e1[1] < 2.5, e1


def test_integrator_option_is_checked_and_rk4_by_default():
    assert PlannerOptions().integrator == "rk4"
    with pytest.raises(OptionsError, match="integrator"):
        PlannerOptions(integrator="rk45")


def test_law_evaluations_are_counted_with_first_same_as_last(symmetric):
    """A step costs 4 evaluations with "rk4" (3 stages + the end state, the start's map is the
    previous end's), 1 with "euler"."""
    sc = symmetric
    for integrator, per_step in (("rk4", 4), ("euler", 1)):
        opts = replace(sc.options, integrator=integrator)
        res = DirectServo(sc.system(), opts, time_limit=1.0).run(sc.q_init, sc.desired_features)
        assert res.stats.iterations == 10
        assert res.stats.law_evaluations == per_step * 10


# -- the continuous representation -----------------------------------------------------------------
def test_hermite_reproduces_a_cubic_and_its_rate():
    rng = np.random.default_rng(3)
    c = rng.normal(size=(4, 5))  # theta(t) = c0 + c1 t + c2 t^2 + c3 t^3, five joints

    def theta(t):
        return c[0] + c[1] * t + c[2] * t**2 + c[3] * t**3

    def rate(t):
        return c[1] + 2 * c[2] * t + 3 * c[3] * t**2

    t0, dt = 0.3, 0.7
    for tau in (0.0, 0.2, 0.5, 0.9, 1.0):
        th, td = hermite_point(
            theta(t0), theta(t0 + dt), dt * rate(t0), dt * rate(t0 + dt), dt, tau
        )
        np.testing.assert_allclose(th, theta(t0 + tau * dt), atol=1e-13)
        np.testing.assert_allclose(td, rate(t0 + tau * dt), atol=1e-12)


def _reference_base(robot, q0, theta, rate, T):
    """Independent answer: the base pose from momentum conservation along ``theta(t)``, by an
    adaptive Runge-Kutta on (position, quaternion) at tight tolerances."""
    qj = robot.home().copy()
    qj[:7] = [0, 0, 0, 0, 0, 0, 1]

    def f(t, y):
        R = pin.Quaternion(y[3:7] / np.linalg.norm(y[3:7])).toRotationMatrix()
        qj[7:] = theta(t)
        vb = robot.base_map(qj) @ rate(t)
        x, y_, z, w = y[3:7]
        wx, wy, wz = vb[3:]
        # quaternion (xyzw) kinematics with the body-frame angular velocity
        dq = 0.5 * np.array(
            [
                w * wx + y_ * wz - z * wy,
                w * wy + z * wx - x * wz,
                w * wz + x * wy - y_ * wx,
                -x * wx - y_ * wy - z * wz,
            ]
        )
        return np.concatenate([R @ vb[:3], dq])

    sol = solve_ivp(f, (0, T), q0[:7], method="DOP853", rtol=1e-13, atol=1e-14)
    y = sol.y[:, -1]
    return np.concatenate([y[:3], y[3:7] / np.linalg.norm(y[3:7])])


def test_execution_of_a_cubic_joint_motion_matches_an_independent_integration(robot):
    """A hand-made cubic joint motion, sampled on 1, 2 or 4 intervals: the Hermite representation
    is exact for it, so the executed base pose does not depend on the sampling and equals an
    independent integration of momentum conservation."""
    rng = np.random.default_rng(7)
    n = robot.nv - 6
    c = rng.normal(size=(4, n)) * np.array([[0.0], [0.2], [0.15], [-0.1]])
    q0 = robot.home()
    c[0] = q0[7:]

    def theta(t):
        return c[0] + c[1] * t + c[2] * t**2 + c[3] * t**3

    def rate(t):
        return c[1] + 2 * c[2] * t + 3 * c[3] * t**2

    T = 1.0
    ref = _reference_base(robot, q0, theta, rate, T)
    ends = []
    for k in (1, 2, 4):
        t = np.linspace(0, T, k + 1)
        th = np.array([theta(x) for x in t])
        start = np.vstack([np.zeros(n), [rate(x) for x in t[:-1]]])
        end = np.vstack([np.zeros(n), [rate(x) for x in t[1:]]])
        ex = simulate_execution(robot, q0, start, T / k, 64 // k, th, end)
        np.testing.assert_array_equal(ex.q[-1, 7:], theta(T))
        ends.append(ex.q[-1, :7])
        assert ex.com_drift < 1e-9
    for e in ends:
        np.testing.assert_allclose(e[:3], ref[:3], atol=1e-10)
        assert abs(abs(np.dot(e[3:], ref[3:])) - 1) < 1e-12
    # the base does turn (the answer is not trivially the start)
    assert np.linalg.norm(ref[3:6] - q0[3:6]) > 1e-3


def test_hermite_with_equal_end_rates_is_the_held_rate_model(robot):
    """An Euler plan stated as a Hermite (end rate = start rate) executes as the held rates."""
    rng = np.random.default_rng(5)
    q0 = robot.home()
    td = np.vstack([np.zeros(14), rng.normal(size=(3, 14)) * 0.3])
    dt = 0.2
    th = q0[7:] + np.vstack([np.zeros(14), np.cumsum(td[1:], axis=0) * dt])
    held = simulate_execution(robot, q0, td, dt, 4)
    herm = simulate_execution(robot, q0, td, dt, 4, th, td)
    np.testing.assert_allclose(herm.q, held.q, atol=1e-13)


# -- verify: the model and the limit follow the file's representation ------------------------------
@pytest.fixture(scope="module")
def servo_plans(symmetric, tmp_path_factory):
    """The direct servo on the symmetric case with each integrator, written as plan files."""
    sc = symmetric
    out = {}
    d = tmp_path_factory.mktemp("servo")
    for integrator in ("rk4", "euler"):
        opts = replace(sc.options, integrator=integrator)
        res = DirectServo(sc.system(), opts).run(sc.q_init, sc.desired_features)
        assert res.outcome.status == "success"
        path = write_plan(d / f"{integrator}.npz", res, sc.robot, sc.mounts, opts, sc.data)
        out[integrator] = path
    return out


def _rewrite(path, out, fn_arrays=None, fn_meta=None):
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays.pop("meta")))
    if fn_arrays:
        fn_arrays(arrays)
    if fn_meta:
        fn_meta(meta)
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(out, **arrays)
    return read_plan(out)


def _executed(verdict):
    return next(c for c in verdict.checks if c.name == "executed_attitude_drift")


def test_version2_rk4_plan_verifies_within_1e9(servo_plans):
    plan = read_plan(servo_plans["rk4"])
    assert plan.meta["version"] == 2 and plan.interpolation == "cubic_hermite"
    v = verify_plan(plan)
    assert v.passed, [c for c in v.checks if not c.passed]
    ex = _executed(v)
    assert ex.threshold == THRESHOLDS["executed_attitude_drift_hermite"] == 1e-9
    assert ex.value < 1e-9


def test_the_1e9_limit_applies_to_version2_and_1e4_to_version1(servo_plans, tmp_path):
    """The same Euler motion: as a version-1 file (held rates) it passes with the old 1e-4 rad
    limit; stated as a version-2 cubic Hermite it is judged by 1e-9 rad and fails."""
    src = servo_plans["euler"]
    plan2 = read_plan(src)
    assert plan2.interpolation == "hold"
    v2 = verify_plan(plan2)
    assert v2.passed and _executed(v2).threshold == 1e-4

    def to_v1(meta):
        meta["version"] = 1
        for k in ("integrator", "interpolation"):
            meta.pop(k)

    v1 = verify_plan(
        _rewrite(src, tmp_path / "v1.npz", lambda a: a.pop("joint_velocities_end"), to_v1)
    )
    assert v1.passed and _executed(v1).threshold == 1e-4
    assert _executed(v1).value == _executed(v2).value > 1e-9

    def as_hermite(meta):
        meta["interpolation"] = "cubic_hermite"
        meta["integrator"] = "rk4"

    vh = verify_plan(_rewrite(src, tmp_path / "herm.npz", fn_meta=as_hermite))
    ex = _executed(vh)
    assert ex.threshold == 1e-9 and not ex.passed
    assert ex.value == pytest.approx(_executed(v1).value, rel=1e-6)


def test_verify_checks_the_end_rates_against_the_law(servo_plans, tmp_path):
    def bump(a):
        a["joint_velocities_end"][len(a["joint_velocities_end"]) // 2, 2] += 1e-6

    v = verify_plan(_rewrite(servo_plans["rk4"], tmp_path / "bumped.npz", bump))
    failed = {c.name for c in v.checks if not c.passed}
    assert "integration_consistency" in failed


def test_version2_file_without_end_rates_is_refused(servo_plans, tmp_path):
    from reactionless.errors import PlanFileError

    with pytest.raises(PlanFileError, match="joint_velocities_end"):
        _rewrite(
            servo_plans["rk4"], tmp_path / "noend.npz", lambda a: a.pop("joint_velocities_end")
        )


def test_verify_checks_the_joint_rate_limits_of_version2_plans(servo_plans, tmp_path):
    src = servo_plans["rk4"]
    plan = read_plan(src)
    peak = float(np.abs(np.vstack([plan["joint_velocities"], plan.joint_velocities_end()])).max())
    ok = {c.name: c for c in verify_plan(plan).checks}
    assert ok["joint_rate"].passed and ok["joint_rate"].value < 0

    def tighten(meta):
        meta["planner"]["joint_velocity_limit"] = 0.5 * peak

    v = {
        c.name: c for c in verify_plan(_rewrite(src, tmp_path / "slow.npz", fn_meta=tighten)).checks
    }
    assert not v["joint_rate"].passed and v["joint_rate"].value == pytest.approx(0.5 * peak)

    def to_v1(meta):
        tighten(meta)
        meta["version"] = 1

    v1 = verify_plan(_rewrite(src, tmp_path / "v1slow.npz", fn_meta=to_v1))
    assert "joint_rate" not in {c.name for c in v1.checks}  # version 1 predates the limits
