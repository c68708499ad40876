"""The extension step (planner/extension.py): eq. 7-8 velocity, integration, substeps that
re-evaluate the map, every substep validated, and typed results."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reactionless.planner import Constraints, integrate_step
from reactionless.scenario import load_scenario
from reactionless.servo import reactionless_velocity


@pytest.fixture(scope="module")
def sym():
    return load_scenario("symmetric")


@pytest.fixture(scope="module")
def setup(sym):
    system = sym.system()
    st = system.evaluate(sym.q_init)
    sdot = -sym.options.gain * (st.features - sym.desired_features)  # towards the goal
    return system, Constraints(system, sym.options), st, sdot


def _step(setup, dt=0.1, substeps=1, constraints=None, q=None, sdot=None, integrator="euler"):
    """One step with the paper's held rate (Euler) unless ``integrator`` says otherwise: these
    tests check the step's bookkeeping; tests/test_continuous_motion.py checks RK4."""
    system, cons, st, s = setup
    st = st if q is None else system.evaluate(q)
    return integrate_step(
        system,
        constraints or cons,
        st.robot.q,
        st.law.J_r,
        st.B_r,
        s if sdot is None else sdot,
        dt,
        substeps,
        integrator=integrator,
    )


def test_a_valid_step_holds_the_reactionless_velocity(setup):
    system, _, st, sdot = setup
    step = _step(setup)
    assert step.ok and step.cause == "" and len(step.rows) == 1
    row = step.end
    np.testing.assert_array_equal(row.v, reactionless_velocity(st.law.J_r, st.B_r, sdot))
    np.testing.assert_array_equal(row.q, system.robot.integrate(st.robot.q, row.v, 0.1))
    np.testing.assert_array_equal(row.state.features, system.evaluate(row.q).features)


def test_the_step_velocity_keeps_momentum_zero_and_the_base_still(setup):
    """Eq. 8 with the secondary task: zero total momentum, zero base angular velocity, and the
    features move as asked (primary task, first order)."""
    system, _, st, sdot = setup
    v = _step(setup).end.v
    h = system.robot.centroidal_momentum(st.robot.q, v)
    assert np.abs(h).max() < 1e-9 * (1 + np.abs(v).max())
    assert np.abs(v[3:6]).max() < 1e-12 * (1 + np.abs(v[6:]).max())
    np.testing.assert_allclose(st.J1 @ v[6:], sdot, rtol=1e-8, atol=1e-8 * np.abs(sdot).max())


def test_substeps_re_evaluate_the_map_at_each_part(setup):
    """Two substeps of dt/2 are two chained one-part steps of dt/2, bit for bit; and not the
    same map held for dt."""
    two = _step(setup, dt=0.2, substeps=2)
    assert two.ok and len(two.rows) == 2
    first = _step(setup, dt=0.1)
    second = _step(setup, dt=0.1, q=first.end.q)
    np.testing.assert_array_equal(two.rows[0].q, first.end.q)
    np.testing.assert_array_equal(two.rows[1].q, second.end.q)
    np.testing.assert_array_equal(two.rows[1].v, second.end.v)
    held = _step(setup, dt=0.2)
    assert not np.array_equal(held.end.q, two.end.q)


def test_rk4_substeps_start_from_the_previous_end_velocity_evaluating_the_extra_once(setup):
    """RK4 substeps: the second starts from the first's end velocity ``f(q)`` (the same law,
    held rate and ``extra_at``), bit for bit the chained one-part steps, and ``extra_at`` (the
    planner's self-motion, which may evaluate the system) is called once per evaluated state:
    3 stages and the end per substep."""
    system, cons, st0, sdot = setup
    calls = []

    def extra_at(st):
        calls.append(st)
        u = 1e-3 * st.law.J_r[:, 0]
        return np.concatenate([st.robot.base_map @ u, u])

    def step(st, dt, n):
        J_r, B_r = st.law.J_r, st.B_r
        args = (system, cons, st.robot.q, J_r, B_r, sdot, dt, n, st.features, extra_at(st))
        return integrate_step(*args, extra_at=extra_at, integrator="rk4")

    two = step(st0, 0.2, 2)
    assert two.ok and len(two.rows) == 2
    assert len(calls) == 1 + 2 * 4
    assert len({id(s) for s in calls}) == len(calls)
    first = step(st0, 0.1, 1)
    second = step(first.end.state, 0.1, 1)
    np.testing.assert_array_equal(two.rows[1].v, second.end.v)
    np.testing.assert_array_equal(two.rows[1].q, second.end.q)
    np.testing.assert_array_equal(two.rows[1].v_end, second.end.v_end)


class RecordingConstraints(Constraints):
    """Checks like the real constraints, records every state checked, and rejects the
    ``reject_at``-th one (1-based) as a field-of-view violation."""

    def __init__(self, system, options, reject_at=0):
        super().__init__(system, options)
        self.seen, self.reject_at = [], reject_at

    def check_evaluated(self, st):  # what the step calls (it checks the joint limits first)
        self.seen.append(st.robot.q)
        if len(self.seen) == self.reject_at:
            return "field_of_view"
        return super().check_evaluated(st)


def test_every_substep_is_validated(sym, setup):
    system = setup[0]
    rec = RecordingConstraints(system, sym.options)
    step = _step(setup, dt=0.3, substeps=3, constraints=rec)
    assert step.ok
    assert len(rec.seen) == 3
    for q, row in zip(rec.seen, step.rows, strict=True):
        np.testing.assert_array_equal(q, row.q)
    rec = RecordingConstraints(system, sym.options, reject_at=2)
    step = _step(setup, dt=0.3, substeps=3, constraints=rec)
    assert not step.ok and step.cause == "field_of_view" and step.rows == ()


def test_a_violated_constraint_ends_the_step_with_its_cause(sym, setup):
    """mu_min above the end state's mu (and below the start's, or 0 at the start) rejects."""
    system, _, st, _ = setup
    end = _step(setup).end.state
    cons = Constraints(system, replace(sym.options, mu_min=end.mu * (1 + 1e-6)))
    step = _step(setup, constraints=cons)
    assert not step.ok and step.cause == "singularity" and step.rows == ()


def test_non_finite_rates_are_numerical(setup):
    sdot = setup[3].copy()
    sdot[0] = np.nan
    step = _step(setup, sdot=sdot)
    assert not step.ok and step.cause == "numerical"


def test_a_stage_outside_the_joint_limits_is_rejected_before_it_is_evaluated(setup):
    """RK4 stages check the joint limits first: a stage beyond them costs no law evaluation."""
    from reactionless.planner.extension import StageRejected, law_step

    system, cons, st, sdot = setup
    v0 = np.zeros(system.robot.nv)
    j = 3
    room = cons.upper[j] - st.robot.q[7 + j]
    v0[6 + j] = 4.0 * room / 0.1  # the first stage (h/2 = 0.05 s) is 2x room beyond the limit
    with pytest.raises(StageRejected) as exc:
        law_step(system, st.robot.q, v0, sdot, 0.1, st.features, "rk4", cons)
    assert exc.value.cause == "joint_limit"
    assert exc.value.evaluations == 0
