"""The fast path of one law evaluation (issue 13) against the slow reference of
``reference_chain.py`` (the code before it): per-step quantities agree to 1e-10 relative at fixed
configurations, for 6 and 10 features, the orientation feature, a one-camera robot and targets
with different corner counts; the law's QR fast path and its SVD fallback are both exercised.
Speed is never asserted here (``python -m benchmarks`` reports it)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from conftest import random_configuration
from reactionless.errors import NumericalError
from reactionless.robot import FreeFloatingRobot
from reactionless.robot.model import builtin_urdf
from reactionless.servo import CameraMount, EyeInHandSystem, PinvPolicy, ReactionlessLaw
from reactionless.servo.kernels import _fast_map
from reactionless.servo.pinv import qr_pinv, svd_pinv
from reactionless.vision import FeatureSpec, PlanarTarget
from reference_chain import (
    law_exact,
    law_reference,
    momentum_maps_reference,
    observations_reference,
)
from test_chain import system_seeing_targets

RTOL = 1e-10


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def _hexagon_system(robot, q, rng, spec):
    """The cameras of ``system_seeing_targets``, the last one looking at a hexagon (corner
    counts differ between cameras: the fused projection pads the shorter target)."""
    base = system_seeing_targets(robot, q, rng, FeatureSpec())
    last = base.mounts[-1]
    c = last.target.corners.mean(axis=0)
    e1 = last.target.corners[1] - last.target.corners[0]
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(last.target.normal, e1)
    ang = np.arange(6) * np.pi / 3 + 0.1
    hexagon = PlanarTarget(c + 0.2 * (np.cos(ang)[:, None] * e1 + 0.8 * np.sin(ang)[:, None] * e2))
    mounts = [*base.mounts[:-1], CameraMount(last.name, last.frame, last.camera, hexagon)]
    return EyeInHandSystem(robot, mounts, spec)


CASES = {
    "6": ("two", FeatureSpec(), system_seeing_targets),
    "10": ("two", FeatureSpec(corner=2), system_seeing_targets),
    "8-orientation": ("two", FeatureSpec(orientation=True), system_seeing_targets),
    "10-orientation-corner": ("two", (FeatureSpec(1, True), FeatureSpec()), system_seeing_targets),
    "hexagon": ("two", (FeatureSpec(corner=2), FeatureSpec(corner=5)), _hexagon_system),
    "one-camera": ("one", FeatureSpec(3, True), system_seeing_targets),
}


@pytest.fixture(scope="module")
def robots():
    return {
        "two": FreeFloatingRobot.builtin("table1"),
        "one": FreeFloatingRobot(builtin_urdf("table1"), ["arm1_camera"]),
    }


@pytest.mark.parametrize("case", list(CASES))
def test_per_step_quantities_agree_with_the_reference(robots, case):
    """Features, interaction matrices, corners, moments, the momentum maps, J_g, J1, J_r, the
    base twist per unit feature rate B_r and mu, at random configurations."""
    which, spec, build = CASES[case]
    robot = robots[which]
    rng = np.random.default_rng(1300 + len(case))
    fast = 0
    for _ in range(8):
        q = random_configuration(robot, rng)
        system = build(robot, q, rng, spec)
        st = system.evaluate(q)
        ref = observations_reference(system, q)
        for o, r in zip(st.observations, ref, strict=True):
            for key in ("values", "L", "corners_px", "depths", "points_cam", "plane"):
                assert _rel(getattr(o, key), r[key]) < RTOL, key
            assert (o.in_front, o.in_image) == (r["in_front"], r["in_image"])
            mo, mr = o.moments_norm, r["moments_norm"]
            mom = [mo.m00, mo.m10, mo.m01, *mo.centred]
            assert _rel(mom, [mr.m00, mr.m10, mr.m01, *mr.centred]) < RTOL
            assert _rel([mo.m20, mo.m11, mo.m02], [mr.m20, mr.m11, mr.m02]) < RTOL
        assert _rel(st.features, np.concatenate([r["values"] for r in ref])) < RTOL
        M = st.robot.mass_matrix
        base_map, S, coupling = momentum_maps_reference(M)
        assert _rel(st.robot.base_map, base_map) < RTOL
        assert _rel(st.robot.base_rotational_inertia, S) < RTOL
        assert _rel(st.robot.coupling_inertia, coupling) < RTOL
        for J, G in zip(st.robot.camera_jacobians, st.robot.generalized_jacobians, strict=True):
            assert _rel(G, J[:, 6:] + J[:, :6] @ base_map) < RTOL
        Gs = st.robot.generalized_jacobians
        J1 = np.vstack([r["L"] @ G for r, G in zip(ref, Gs, strict=True)])
        assert _rel(st.J1, J1) < RTOL
        # the law from the same inputs (an ill-conditioned J1 amplifies its last-bit
        # differences: cond 2e5 turns 1e-16 into 2e-10, whichever implementation)
        J_r, mu, r1, r2 = law_reference(st.J1, st.robot.coupling_inertia)
        assert (st.law.primary_rank, st.law.secondary_rank) == (r1, r2)
        if r1 < system.m or r2 < 3:
            continue
        assert _rel(st.law.J_r, J_r) < RTOL
        assert _rel(st.B_r, st.robot.base_map @ J_r) < RTOL  # base twist per unit feature rate
        assert abs(st.mu / mu - 1.0) < RTOL
        fast += qr_pinv(np.concatenate([st.J1, st.robot.coupling_inertia])) is not None
    assert fast > 0  # the fast path was compared, not only the fallback


def test_inset_is_the_distance_to_the_nearest_border(robot):
    """``Observation.inset`` (the field-of-view constraint's number) is the smallest distance of
    a corner to any of the four image borders, negative outside; every border is the nearest
    one in some view."""
    rng = np.random.default_rng(1301)
    nearest = set()
    for _ in range(60):
        q = random_configuration(robot, rng)
        system = system_seeing_targets(robot, q, rng, FeatureSpec())
        for o, m in zip(system.observe(robot.camera_poses(q)), system.mounts, strict=True):
            c = o.corners_px
            w, h = m.camera.width - 0.5, m.camera.height - 0.5
            sides = np.stack([c[:, 0] + 0.5, c[:, 1] + 0.5, w - c[:, 0], h - c[:, 1]])
            assert o.inset == pytest.approx(sides.min(), abs=1e-9)
            assert o.in_image == (sides.min() >= 0.0)
            nearest.add(int(np.argmin(sides.min(axis=1))))
    assert nearest == {0, 1, 2, 3}


def _near_singular_j1(rng, n=14, m=6, eps=1e-9):
    """A J1 (m, n) whose last row is the first within ``eps`` (numerically rank m - 1)."""
    J1 = rng.normal(size=(m, n)) * 100.0
    J1[-1] = J1[0] + eps * rng.normal(size=n)
    return J1


def test_the_guard_refuses_a_nearly_singular_law_and_the_svd_takes_over(robot):
    """Nearly parallel rows of J1: the QR fast path refuses, and the law's result is the
    reference's (rank and all); a well-conditioned J1 takes the fast path."""
    rng = np.random.default_rng(1302)
    C = robot.evaluate(robot.home()).coupling_inertia
    law = ReactionlessLaw()
    J1 = _near_singular_j1(rng)
    A = np.concatenate([J1, C])
    assert qr_pinv(A) is None
    mp = law.map(J1, C)
    J_r, mu, r1, r2 = law_reference(J1, C)
    assert (mp.primary_rank, mp.secondary_rank) == (r1, r2) == (5, 3)
    assert not mp.regular
    np.testing.assert_array_equal(mp.J_r, J_r)  # the fallback IS the reference
    assert mp.mu == mu
    good = rng.normal(size=(6, 14))  # cond(D A) about 1e1: the fast path
    assert qr_pinv(np.concatenate([good, C])) is not None


def _rcond(A: np.ndarray) -> float:
    """The guard's number: ``1 / (|R|_1 |R^-1|_1)`` of the row-equilibrated ``A``."""
    R = np.linalg.qr((A / np.linalg.norm(A, axis=1, keepdims=True)).T, mode="r")
    return float(1.0 / (np.abs(R).sum(0).max() * np.abs(np.linalg.inv(R)).sum(0).max()))


def _with_rcond(A: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``A`` with the smallest singular value of its row-equilibrated form lowered (the rows'
    norms kept) until the guard's number is in ``[lo, hi]`` (bisection on the condition)."""
    d = np.linalg.norm(A, axis=1, keepdims=True)
    U, s, Vt = np.linalg.svd(A / d, full_matrices=False)
    a, b = 0.0, 16.0  # log10 of the 2-norm condition of D A
    for _ in range(80):
        c = 0.5 * (a + b)
        t = s.copy()
        t[-1] = s[0] * 10.0**-c
        B = (U * t) @ Vt * d
        rc = _rcond(B)
        if lo <= rc <= hi:
            return B
        a, b = (c, b) if rc > hi else (a, c)
    raise AssertionError(f"no matrix with rc in [{lo}, {hi}]")


def test_the_guard_refuses_below_its_bound_where_the_svd_would_keep_every_value():
    """Rows of equal norm (the truncation bound is then far below the guard): ``rc`` just
    below ``guard_rcond = 1e-8`` goes to the SVD although the SVD would truncate nothing,
    ``rc`` just above takes the fast path and agrees with the SVD."""
    rng = np.random.default_rng(1309)
    A = rng.normal(size=(9, 14))
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    below = _with_rcond(A, 2e-9, 6e-9)
    assert svd_pinv(below)[3] == 9  # full rank for the SVD: only the guard refuses
    assert qr_pinv(below) is None
    above = _with_rcond(A, 1.5e-8, 4e-8)
    fast = qr_pinv(above)
    assert fast is not None
    ref = svd_pinv(above)[0]
    assert np.linalg.norm(fast[0] - ref) < 1e-6 * np.linalg.norm(ref)  # eps cond(D A) ~ 1e-8


def test_a_law_the_svd_would_truncate_goes_to_the_svd(robot):
    """A J1 well conditioned after row equilibration but not before (row norms 1e6 to 1e-5, as
    [px^2] rows beside [px] rows can make them): the SVD truncates its smallest singular
    value (rank 5 of 6), so the fast path must refuse although ``rc`` passes the guard, and the
    law reports the SVD's rank."""
    rng = np.random.default_rng(1310)
    C = robot.evaluate(robot.home()).coupling_inertia
    G = np.linalg.qr(rng.normal(size=(14, 6)))[0].T  # orthonormal rows
    J1 = np.array([1e6, 1.0, 1.0, 1.0, 1.0, 1e-5])[:, None] * G
    A = np.concatenate([J1, C])
    assert _rcond(A) > 1e-3  # the guard alone would let it through
    assert qr_pinv(A) is None
    mp = ReactionlessLaw().map(J1, C)
    J_r, mu, r1, r2 = law_reference(J1, C)
    assert (mp.primary_rank, mp.secondary_rank) == (r1, r2) == (5, 3)
    np.testing.assert_array_equal(mp.J_r, J_r)
    assert mp.mu == mu


def test_a_policy_whose_atol_truncates_never_takes_the_fast_path():
    """``atol`` above the smallest singular value: the SVD truncates, the fast path refuses;
    far below it, the fast path answers."""
    A = np.random.default_rng(1311).normal(size=(9, 14))
    s = np.linalg.svd(A, compute_uv=False)
    assert svd_pinv(A, PinvPolicy(atol=0.5 * (s[-1] + s[-2])))[3] == 8
    assert qr_pinv(A, PinvPolicy(atol=0.5 * (s[-1] + s[-2]))) is None
    assert qr_pinv(A, PinvPolicy(atol=1e-3 * s[-1])) is not None


def test_the_fast_path_is_as_accurate_as_the_svd_at_its_bound(robot):
    """10-feature laws at real configurations, made as badly conditioned as the guard allows
    (``rc`` 1e-8 to 3e-8): the default law takes the fast path, and against a 60-digit
    reference its ``J_r`` and ``mu`` are within 1e-7 (measured: 4e-9; pinv.py's table) and no
    worse than the SVD's, and it keeps the reactionless constraint to 1e-12 (measured 4e-14;
    the SVD: 6e-9)."""
    rng = np.random.default_rng(1312)
    law, svd_law = ReactionlessLaw(), ReactionlessLaw(PinvPolicy(guard_rcond=2.0))
    worst = np.zeros((2, 3))  # QR, SVD: J_r, |I~_bm J_r|, mu
    fast = 0
    for _ in range(6):
        q = random_configuration(robot, rng)
        st = system_seeing_targets(robot, q, rng, FeatureSpec(corner=0)).evaluate(q)
        m = st.J1.shape[0]
        B = _with_rcond(np.concatenate([st.J1, st.robot.coupling_inertia]), 1e-8, 3e-8)
        J1, C = B[:m], B[m:]
        ok, J_fast, _ = _fast_map(J1, np.ascontiguousarray(C), *PinvPolicy().qr_guards)
        if not ok:  # the truncation bound refused
            continue
        fast += 1
        J_ref, mu_ref = law_exact(J1, C)
        for row, mp in enumerate((law.map(J1, C), svd_law.map(J1, C))):
            assert mp.regular
            errors = (
                np.linalg.norm(mp.J_r - J_ref) / np.linalg.norm(J_ref),
                np.linalg.norm(C @ mp.J_r) / (np.linalg.norm(C) * np.linalg.norm(mp.J_r)),
                abs(mp.mu / mu_ref - 1.0),
            )
            worst[row] = np.maximum(worst[row], errors)
        np.testing.assert_array_equal(law.map(J1, C).J_r, J_fast)  # the fast path answered
    assert fast >= 3
    assert worst[0, 0] < 1e-7 and worst[0, 2] < 1e-7 and worst[0, 1] < 1e-12
    assert worst[0, 0] <= worst[1, 0] and worst[0, 2] <= worst[1, 2]


def test_both_branches_give_the_same_law(robot):
    """At the same well-conditioned configurations the fast path (default policy) and the SVD
    fallback (a guard no matrix passes) agree to 1e-10 relative, mu included."""
    rng = np.random.default_rng(1303)
    fast_law = ReactionlessLaw()
    svd_law = ReactionlessLaw(PinvPolicy(guard_rcond=2.0))  # rcond <= 1 always: never fast
    for spec in (FeatureSpec(), FeatureSpec(corner=0)):
        for _ in range(5):
            q = random_configuration(robot, rng)
            system = system_seeing_targets(robot, q, rng, spec)
            st = system.evaluate(q)
            C = st.robot.coupling_inertia
            if qr_pinv(np.concatenate([st.J1, C])) is None:
                continue
            a, b = fast_law.map(st.J1, C), svd_law.map(st.J1, C)
            assert _rel(a.J_r, b.J_r) < RTOL
            assert abs(a.mu / b.mu - 1.0) < RTOL
            assert (a.primary_rank, a.secondary_rank) == (b.primary_rank, b.secondary_rank)


def test_a_damped_policy_never_takes_the_fast_path():
    rng = np.random.default_rng(1304)
    A = rng.normal(size=(9, 14))
    assert qr_pinv(A) is not None
    assert qr_pinv(A, PinvPolicy(damping=1e-3)) is None


@pytest.mark.parametrize("bad", ["nan", "inf", "zero row"])
def test_non_finite_or_zero_rows_are_refused_without_a_warning(bad):
    A = np.random.default_rng(1305).normal(size=(9, 14))
    if bad == "zero row":
        A[3] = 0.0
    else:
        A[3, 5] = float(bad)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "invalid value" from scaling a bad row
        assert qr_pinv(A) is None


def test_the_law_hands_bad_rows_to_the_svd(robot):
    """``ReactionlessLaw.map`` on a J1 with a zero row: the fast path refuses and the SVD gives
    the reference's rank-deficient law (no exception from the refused factor's unset numbers);
    a non-finite J1 is a NumericalError."""
    C = robot.evaluate(robot.home()).coupling_inertia
    J1 = np.random.default_rng(1307).normal(size=(6, 14)) * 100.0
    J1[2] = 0.0
    mp = ReactionlessLaw().map(J1, C)
    J_r, mu, r1, r2 = law_reference(J1, C)
    assert (mp.primary_rank, mp.secondary_rank) == (r1, r2) == (5, 3)
    np.testing.assert_array_equal(mp.J_r, J_r)
    assert mp.mu == mu
    J1[2, 4] = np.nan
    with pytest.raises(NumericalError):
        ReactionlessLaw().map(J1, C)


@pytest.mark.parametrize("policy", [PinvPolicy(guard_rcond=2.0), PinvPolicy(damping=1e-3)])
def test_an_evaluation_off_the_fast_path_is_the_law_of_its_j1(robot, policy):
    """``EyeInHandSystem.evaluate`` where the compiled fast path does not apply (a guard no
    matrix passes; a damped policy): J1 is still ``L_m J_g`` (against a product of the
    reference's rows), and the law and ``B_r`` are ``ReactionlessLaw.map`` of that J1 and
    ``base_map @ J_r``."""
    rng = np.random.default_rng(1308)
    q = random_configuration(robot, rng)
    base = system_seeing_targets(robot, q, rng, FeatureSpec())
    system = EyeInHandSystem(robot, base.mounts, base.specs, ReactionlessLaw(policy))
    st = system.evaluate(q)
    ref = observations_reference(system, q)
    J1 = np.vstack([r["L"] @ G for r, G in zip(ref, st.robot.generalized_jacobians, strict=True)])
    assert _rel(st.J1, J1) < RTOL
    mp = system.law.map(st.J1, st.robot.coupling_inertia)
    np.testing.assert_array_equal(st.law.J_r, mp.J_r)
    assert st.mu == mp.mu
    np.testing.assert_array_equal(st.B_r, st.robot.base_map @ mp.J_r)


def test_one_camera_system_builds_and_is_reactionless(robots):
    robot = robots["one"]
    rng = np.random.default_rng(1306)
    q = random_configuration(robot, rng)
    system = system_seeing_targets(robot, q, rng, FeatureSpec(0, True))
    st = system.evaluate(q)
    assert len(st.observations) == 1 and system.m == 6
    td = st.theta_dot(rng.normal(size=6))
    assert np.linalg.norm(st.robot.coupling_inertia @ td) < 1e-10 * np.linalg.norm(td)


def test_substeps_kept_with_their_node_are_those_a_replay_gives():
    """With ``substeps = 2`` the trajectory is built from the substeps kept at each extension
    (nothing is evaluated again): they equal, bit for bit, a replay of every edge of the path
    from its parent (what building the trajectory used to do)."""
    import math
    from dataclasses import replace

    from reactionless.planner import ImageSpaceRRT, integrate_step
    from reactionless.scenario import load_scenario

    sc = load_scenario("symmetric")
    n = 2
    opts = replace(sc.options, substeps=n, max_iterations=40, settle=False, time_limit=math.inf)
    planner = ImageSpaceRRT(sc.system(), opts)
    res = planner.plan(sc.q_init, sc.desired_features, seed=0)
    tr, t, S = res.trajectory, res.tree, res.feature_scale
    last = int(np.flatnonzero((t["tree_q"] == tr.q[-1]).all(axis=1))[0])
    path = [last]
    while t["tree_parent"][path[-1]] >= 0:
        path.append(int(t["tree_parent"][path[-1]]))
    path = path[::-1]
    assert len(path) > 3
    system = planner.system
    for e, (p, i) in enumerate(zip(path[:-1], path[1:], strict=True)):
        st = system.evaluate(t["tree_q"][p])
        sdot = t["tree_feature_velocities"][i] / S
        step = integrate_step(
            system,
            planner.constraints,
            t["tree_q"][p],
            st.law.J_r,
            st.B_r,
            sdot,
            opts.dt,
            n,
            t["tree_features"][p] / S,
        )
        assert step.ok
        for k, row in enumerate(step.rows):
            j = 1 + n * e + k
            np.testing.assert_array_equal(tr.q[j], row.q)
            np.testing.assert_array_equal(tr.v[j], row.v)
            np.testing.assert_array_equal(tr.v_end[j], row.v_end)
            assert tr.mu[j] == row.state.mu
