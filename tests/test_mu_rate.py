"""The analytic slope of the climb (option ``climb_slope``): the rates of the momentum maps and
the slope of ``log mu`` along the self-motion against central finite differences on the
manifold, and the climb that uses them (no second evaluation, the same velocity)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reactionless.errors import OptionsError
from reactionless.planfile import PlanFile
from reactionless.planner import ImageSpaceRRT, PlannerOptions
from reactionless.planner.steering import CLIMB_BAND, climb_velocity
from reactionless.robot.rates import momentum_rates
from reactionless.scenario import load_scenario
from reactionless.servo.mu_rate import self_motion_slope
from reactionless.verify import verify_plan

H = 1e-5  # central-difference step [s of the unit velocity]


def _states(name: str, count: int = 3):
    sc = load_scenario(name)
    system = sc.system()
    rng = np.random.default_rng(7)
    out = []
    for _ in range(count):
        q = sc.q_init.copy()
        q[7:] += 0.1 * rng.standard_normal(q.size - 7)
        out.append(system.evaluate(q))
    return sc, system, out


@pytest.mark.parametrize("name", ["hard/mu-wall", "symmetric-physical"])
def test_momentum_rates_match_central_differences(name):
    sc, system, states = _states(name)
    robot = system.robot
    rng = np.random.default_rng(1)
    for st in states:
        v = st.robot.velocity(rng.standard_normal(robot.n_joints))  # zero momentum
        v[:6] += 0.3 * rng.standard_normal(6)  # and any base twist: the rates are linear in v
        Ibm_d, G_d = momentum_rates(robot, st.robot, v)
        p = robot.evaluate(robot.integrate(st.robot.q, v, H))
        m = robot.evaluate(robot.integrate(st.robot.q, v, -H))
        fd_I = (p.coupling_inertia - m.coupling_inertia) / (2 * H)
        fd_G = (p.generalized_stack - m.generalized_stack) / (2 * H)
        assert np.abs(Ibm_d - fd_I).max() < 1e-7 * np.abs(fd_I).max()
        assert np.abs(G_d - fd_G).max() < 1e-7 * np.abs(fd_G).max()


@pytest.mark.parametrize("name", ["hard/mu-wall", "hard/depth-opposite", "symmetric"])
def test_self_motion_slope_matches_a_central_difference_of_log_mu(name):
    """10 features (one self-motion) and 6 (a 5-dimensional null space: any direction in it)."""
    sc, system, states = _states(name)
    for st in states:
        sm = self_motion_slope(system, st)
        assert sm is not None
        t = sm.theta_dot
        assert np.linalg.norm(t) == pytest.approx(1.0, abs=1e-14)
        assert np.abs(st.J1 @ t).max() < 1e-10 * np.abs(st.J1).max()
        assert np.abs(st.robot.coupling_inertia @ t).max() < 1e-12
        assert np.array_equal(sm.v, st.robot.velocity(t))
        q = st.robot.q
        mp = system.evaluate(sc.robot.integrate(q, sm.v, H)).mu
        mm = system.evaluate(sc.robot.integrate(q, sm.v, -H)).mu
        fd = (np.log(mp) - np.log(mm)) / (2 * H)
        assert sm.log_slope == pytest.approx(fd, rel=2e-6, abs=1e-9)


def test_self_motion_slope_needs_a_null_space():
    sc = load_scenario("hard/mu-wall")
    st = sc.system().evaluate(sc.q_init)
    wide = replace(st, J1=np.vstack([st.J1, st.J1[:1] + 1.0]))  # 11 + 3 rows: no null space
    assert self_motion_slope(sc.system(), wide) is None


def test_analytic_climb_is_the_difference_climb_without_an_evaluation():
    """Both slopes give the same climb velocity (whatever the sign of the direction each picks:
    the SVD's and the QR's differ here), and only the difference evaluates the system."""
    sc, system, states = _states("hard/mu-wall-depth")
    calls = []

    def counted(q):
        calls.append(1)
        return system.evaluate(q)

    for st in states:
        mu_min = st.mu / (0.5 * (1 + CLIMB_BAND))
        for profile in ("smooth", "sign"):
            a = climb_velocity(system, st, 0.3, mu_min, profile, counted, slope="analytic")
            assert not calls
            d = climb_velocity(system, st, 0.3, mu_min, profile, counted, slope="difference")
            assert len(calls) == 1
            calls.clear()
            assert np.linalg.norm(a) > 0.01
            # the one-sided difference's own error, O(CLIMB_EPS d2 mu / d mu): 3e-4 here
            assert np.abs(a - d).max() < 1e-3 * np.abs(d).max()


def test_climb_slope_is_an_option_of_the_default_preset_only():
    assert PlannerOptions().climb_slope == "difference"  # paper: plans bit-identical
    assert PlannerOptions.from_preset("default").climb_slope == "analytic"
    with pytest.raises(OptionsError, match="climb_slope"):
        PlannerOptions(climb_slope="exact")  # type: ignore[arg-type]


def test_the_planner_climbs_without_evaluating_and_verify_recomputes_the_same_climb():
    """mu-wall-depth seed 0 (the default preset; the climb acts from iteration ~40): with
    ``climb_slope = "analytic"`` the planner's counted climb evaluation is never called, the
    plan needs fewer law evaluations (1,088 against 1,820 with the difference) and verifies,
    verify recomputing the climb with the plan's ``climb_slope`` to rounding (the difference's
    climb is ~1e-6 rad/s away from the stored rates, over the 1e-9 limit)."""
    sc = load_scenario("hard/mu-wall-depth")
    system = sc.system()
    opts = replace(sc.options, max_iterations=300)
    assert opts.climb_slope == "analytic"
    counts = {}
    for slope in ("analytic", "difference"):
        rrt = ImageSpaceRRT(system, replace(opts, climb_slope=slope))
        calls = []
        ev = rrt._eval
        rrt._eval = lambda q, ev=ev, calls=calls: calls.append(1) or ev(q)  # type: ignore[method-assign]
        res = rrt.plan(sc.q_init, sc.desired_features, seed=0)
        assert res.outcome.status == "success", res.outcome.reason
        counts[slope] = (len(calls), res.stats.law_evaluations)
        if slope == "analytic":
            verdict = verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, opts))
            assert verdict.passed
            checks = {c.name: c for c in verdict.checks}
            assert checks["integration_consistency"].value < 1e-11
    assert counts["analytic"][0] == 0 and counts["difference"][0] > 100
    assert counts["analytic"][1] < counts["difference"][1] - 100
