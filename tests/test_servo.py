"""The reactionless law (eq. 6), its singularity index (eq. 9) and the pseudo-inverse policy."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import random_configuration
from reactionless.errors import NumericalError, OptionsError
from reactionless.servo import PinvPolicy, ReactionlessLaw, svd_pinv

LAW = ReactionlessLaw()


def test_both_tasks_hold_at_random_states(robot):
    rng = np.random.default_rng(11)
    for m in (6, 10):
        for _ in range(20):
            st = robot.evaluate(random_configuration(robot, rng))
            J1 = rng.normal(size=(m, 14)) * 100
            s_dot = rng.normal(size=m) * 10
            sol = LAW.solve(J1, st.coupling_inertia, s_dot)
            assert sol.primary_rank == m and sol.secondary_rank == 3 and sol.mu > 0
            np.testing.assert_allclose(J1 @ sol.theta_dot, s_dot, atol=1e-9 * np.abs(s_dot).max())
            w = st.base_angular_velocity(sol.theta_dot)
            assert np.linalg.norm(w) < 1e-12 * (1 + np.linalg.norm(sol.theta_dot))


def test_paper_printed_plus_sign_does_not_cancel_the_reaction(robot):
    """Eq. 7 as printed (J_r = J1^+ + J_s^+ I~ J1^+) rotates the base; eq. 6 does not."""
    rng = np.random.default_rng(12)
    st = robot.evaluate(random_configuration(robot, rng))
    J1 = rng.normal(size=(6, 14))
    s_dot = rng.normal(size=6)
    C = st.coupling_inertia
    J1p = np.linalg.pinv(J1)
    Js = C @ (np.eye(14) - J1p @ J1)
    printed = (J1p + np.linalg.pinv(Js) @ C @ J1p) @ s_dot
    eq6 = LAW.solve(J1, C, s_dot).theta_dot
    np.testing.assert_allclose(eq6, (J1p - np.linalg.pinv(Js) @ C @ J1p) @ s_dot, atol=1e-10)
    assert np.linalg.norm(C @ printed) > 1.0 * np.linalg.norm(C @ J1p @ s_dot)


def test_mu_is_sqrt_det_and_goes_to_zero_near_a_singularity(robot):
    """Make J1's row space swallow one direction of I~_bm's row space, little by little."""
    rng = np.random.default_rng(13)
    st = robot.evaluate(random_configuration(robot, rng))
    C = st.coupling_inertia
    base = rng.normal(size=(6, 14))
    noise = rng.normal(size=14)
    mus, norms = [], []
    for eps in (1e-1, 1e-2, 1e-3, 1e-4, 1e-6, 0.0):
        J1 = base.copy()
        J1[0] = C[0] + eps * noise  # as eps -> 0, I~_bm row 0 lies in J1's row space
        Js = C @ (np.eye(14) - np.linalg.pinv(J1) @ J1)
        mu = LAW.singularity_index(J1, C)
        if eps > 0:
            assert mu == pytest.approx(np.sqrt(np.linalg.det(Js @ Js.T)), rel=1e-6)
        sol = LAW.solve(J1, C, rng.normal(size=6))
        assert sol.mu == pytest.approx(mu, rel=1e-9, abs=1e-9)
        assert np.all(np.isfinite(sol.theta_dot))
        mus.append(mu)
        norms.append(np.linalg.norm(sol.theta_dot))
    assert all(a > b for a, b in zip(mus[:-1], mus[1:], strict=False))
    assert mus[-1] < 1e-9 * mus[0]
    # approaching the singularity the undamped law needs ever larger rates (Fig. 7a)
    assert norms[4] > 100 * norms[0]


def test_damped_policy_bounds_the_rates_near_singularity(robot):
    rng = np.random.default_rng(14)
    C = robot.evaluate(random_configuration(robot, rng)).coupling_inertia
    J1 = rng.normal(size=(6, 14))
    J1[0] = C[0] + 1e-7 * rng.normal(size=14)
    s_dot = rng.normal(size=6)
    sharp = ReactionlessLaw().solve(J1, C, s_dot).theta_dot
    damped = ReactionlessLaw(PinvPolicy(damping=1.0)).solve(J1, C, s_dot).theta_dot
    assert np.linalg.norm(damped) < 1e-3 * np.linalg.norm(sharp)


def test_svd_pinv_matches_numpy_and_truncates():
    rng = np.random.default_rng(15)
    A = rng.normal(size=(6, 14))
    P, s, Vr, r = svd_pinv(A)
    np.testing.assert_allclose(P, np.linalg.pinv(A), atol=1e-12)
    assert r == 6 and np.allclose(Vr @ Vr.T, np.eye(6))
    B = np.vstack([A[:5], A[0]])  # rank 5
    P, _, Vr, r = svd_pinv(B)
    assert r == 5
    np.testing.assert_allclose(B @ P @ B, B, atol=1e-10)


def test_non_finite_input_raises_numerical_error(robot):
    C = robot.evaluate(robot.home()).coupling_inertia
    J1 = np.ones((6, 14))
    J1[2, 3] = np.nan
    with pytest.raises(NumericalError):
        LAW.solve(J1, C, np.ones(6))
    with pytest.raises(NumericalError):
        LAW.solve(np.eye(6, 14), C, np.array([np.inf, 0, 0, 0, 0, 0]))
    with pytest.raises(OptionsError):
        PinvPolicy(rtol=-1)
