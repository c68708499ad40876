"""The image-space RRT: criteria, local planner, constraints, budgets, determinism, Table II."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from reactionless.errors import OptionsError
from reactionless.planner import (
    ImageSpaceRRT,
    ParentSelector,
    PlannerOptions,
    Tree,
    local_plan,
)
from reactionless.reproduce import ROWS as TABLE_II_ROWS
from reactionless.scenario import load_scenario
from reference_criteria import direction_mask, select_parent


@pytest.fixture(scope="module")
def sym():
    return load_scenario("symmetric")


# -- direction and distance criteria, through the planner's selector ---------------------------
def _tree(z, parent):
    t = Tree(len(z[0]), 1, 1)
    for zi, p in zip(z, parent, strict=True):
        m = len(zi)
        t.add(
            int(p),
            np.asarray(zi, float),
            np.zeros(m),
            np.zeros(1),
            np.zeros((1, m)),
            np.zeros((6, m)),
            1.0,
        )
    return t


def test_direction_cone_inside_outside_and_root():
    # root at 0; node 1 heads along +x from the root; node 2 heads along +y from node 1
    z = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    parent = np.array([-1, 0, 1])
    alpha = np.deg2rad(30)
    c = np.cos(alpha)
    t2 = _tree(z[:2], parent[:2])
    # goal 29 deg off node 1's heading: node 1 (nearest) passes its cone; 31 deg: only the root
    for ang, chosen in ((29.0, 1), (31.0, 0)):
        a = np.deg2rad(ang)
        g = z[1] + 10 * np.array([np.cos(a), np.sin(a)])
        assert direction_mask(z[:2], parent[:2], g, c)[1] == (chosen == 1)  # the reference agrees
        choice = ParentSelector().select(t2, 2, g, c)
        assert choice.node == chosen and choice.root_only == (chosen == 0)
        assert ParentSelector().select(t2, 2, g, None).node == 1  # no criterion: the nearest
    t = _tree(z, parent)
    # a goal behind every node: only the root remains
    choice = ParentSelector().select(t, 3, np.array([-5.0, -5.0]), c)
    assert choice.node == 0 and choice.root_only
    # without the criterion the nearest node wins
    assert ParentSelector().select(t, 3, np.array([1.1, 1.2]), None).node == 2
    # with it, node 2 (heading +y) accepts a goal straight ahead, and refuses one behind it
    assert ParentSelector().select(t, 3, np.array([1.0, 3.0]), c).node == 2
    assert ParentSelector().select(t, 3, np.array([1.05, 0.5]), c).node == 0


def test_parent_selection_respects_exclusion():
    t = _tree([[0.0, 0.0], [1.0, 0.0]], [-1, 0])
    g = np.array([2.0, 0.0])
    sel = ParentSelector()
    assert sel.select(t, 2, g, None).node == 1
    assert sel.select(t, 2, g, None, exclude=np.array([False, True])).node == 0
    assert sel.select(t, 2, g, None, exclude=np.array([True, True])).node == -1
    assert sel.select(t, 2, g, np.cos(0.5), exclude=np.array([True, True])).node == -1


# -- local planner (eq. 3) ----------------------------------------------------------------------
def test_local_planner_bounds_the_velocity_change():
    rng = np.random.default_rng(31)
    beta, a_bound = 0.5, 20.0
    for _ in range(200):
        zp, zr, zd = rng.normal(size=(3, 6)) * rng.uniform(0.1, 500)
        new = local_plan(zp, zd, zr, 0.4, beta, a_bound)
        u = -0.4 * (zp - zr) - zd
        step = np.linalg.norm(new - zd)
        assert step <= beta * a_bound * (1 + 1e-12)
        assert step == pytest.approx(beta * min(np.linalg.norm(u), a_bound), rel=1e-12)
        cos = (new - zd) @ u / (step * np.linalg.norm(u))
        assert cos == pytest.approx(1.0, abs=1e-12)  # towards -lambda e - s_dot_p


def test_local_planner_converges_to_the_goal():
    z, zdot = np.array([100.0, -50.0, 30.0]), np.zeros(3)
    goal = np.zeros(3)
    dt = 0.1
    for _ in range(600):
        zdot = local_plan(z, zdot, goal, 0.4, 0.5, 20.0)
        z = z + zdot * dt
    assert np.linalg.norm(z) < 1e-3 and np.linalg.norm(zdot) < 1e-3


# -- constraints just inside and just outside ---------------------------------------------------
def test_each_constraint_just_inside_and_just_outside(sym):
    system = sym.system()
    st = system.evaluate(sym.q_init)
    mu = st.mu
    assert ImageSpaceRRT(system, replace(sym.options, mu_min=mu * (1 - 1e-9))).check(st) is None
    assert (
        ImageSpaceRRT(system, replace(sym.options, mu_min=mu * (1 + 1e-9))).check(st)
        == "singularity"
    )
    # field of view: the margin that puts the nearest corner exactly on the bound
    uv = np.vstack([o.corners_px for o in st.observations])
    cam = sym.mounts[0].camera
    slack = min(
        (uv[:, 0] + 0.5).min(),
        (cam.width - 0.5 - uv[:, 0]).min(),
        (uv[:, 1] + 0.5).min(),
        (cam.height - 0.5 - uv[:, 1]).min(),
    )
    inside = ImageSpaceRRT(system, replace(sym.options, image_margin=slack - 1e-6))
    outside = ImageSpaceRRT(system, replace(sym.options, image_margin=slack + 1e-6))
    assert inside.check(st) is None
    assert outside.check(st) == "field_of_view"
    # joint limits: joint 3 just inside / just outside the upper limit
    robot = sym.robot
    for delta, expected in ((-1e-9, None), (1e-9, "joint_limit")):
        q = sym.q_init.copy()
        q[7 + 3] = robot.upper[3] + delta
        st_q = system.evaluate(q)
        got = ImageSpaceRRT(system, sym.options).check(st_q)
        assert got == expected or (expected is None and got != "joint_limit")
    # joint margin moves the bound inwards
    q = sym.q_init.copy()
    q[7] = robot.upper[0] - 0.05
    assert (
        ImageSpaceRRT(system, replace(sym.options, joint_margin=0.1)).check(system.evaluate(q))
        == "joint_limit"
    )


def test_nan_never_enters_the_tree(sym):
    """Extending with a corrupted parent map is a numerical rejection, counted."""
    system = sym.system()
    planner = ImageSpaceRRT(system, sym.options)
    st = system.evaluate(sym.q_init)
    from reactionless.vision import feature_scale

    S = feature_scale(sym.desired_features, 2)
    tree = Tree(system.m, sym.robot.nq, sym.robot.n_joints)
    J_r = st.law.J_r.copy()
    J_r[0, 0] = np.nan
    tree.add(-1, S * st.features, np.zeros(system.m), st.robot.q, J_r, st.B_r, st.mu)
    ext = planner._extend(tree, 0, S * sym.desired_features, S)
    assert not ext.ok and ext.node == -1 and ext.cause == "numerical" and tree.size == 1


# -- budgets, outcomes, determinism -------------------------------------------------------------
def test_small_budget_gives_failure_with_best_partial(sym):
    opts = replace(sym.options, max_iterations=60)
    res = ImageSpaceRRT(sym.system(), opts).plan(sym.q_init, sym.desired_features, seed=0)
    assert res.outcome.status == "failure" and "iteration budget" in res.outcome.reason
    assert res.stats.iterations == 60
    tr = res.trajectory
    assert len(tr) > 1
    # the partial ends at the best node reached
    d_end = np.linalg.norm((tr.features[-1] - res.desired_features) * res.feature_scale)
    assert d_end == pytest.approx(res.stats.best_distance, abs=1e-6)
    assert d_end < np.linalg.norm((tr.features[0] - res.desired_features) * res.feature_scale)


def test_time_budget_is_honoured(sym):
    opts = replace(sym.options, time_limit=0.05, max_iterations=10**9)
    res = ImageSpaceRRT(sym.system(), opts).plan(sym.q_init, sym.desired_features, seed=0)
    assert res.outcome.status == "failure" and "time budget" in res.outcome.reason
    assert res.stats.wall_time_s < 0.05 + 0.5


def test_should_stop_interrupts(sym):
    calls = {"n": 0}

    def stop():
        calls["n"] += 1
        return calls["n"] > 30

    res = ImageSpaceRRT(sym.system(), sym.options).plan(
        sym.q_init, sym.desired_features, seed=0, should_stop=stop
    )
    assert res.outcome.status == "interrupted" and res.stats.iterations == 30


def test_same_seed_same_plan_bit_for_bit(sym):
    opts = replace(sym.options, max_iterations=300)
    a = ImageSpaceRRT(sym.system(), opts).plan(sym.q_init, sym.desired_features, seed=7)
    b = ImageSpaceRRT(sym.system(), opts).plan(sym.q_init, sym.desired_features, seed=7)
    c = ImageSpaceRRT(sym.system(), opts).plan(sym.q_init, sym.desired_features, seed=8)
    for k in ("q", "v", "features", "feature_velocities", "mu"):
        assert np.array_equal(getattr(a.trajectory, k), getattr(b.trajectory, k))
    for k in a.tree:
        assert np.array_equal(a.tree[k], b.tree[k])
    assert not np.array_equal(a.tree["tree_features"][:50], c.tree["tree_features"][:50])


def test_invalid_start_is_a_failure_outcome(sym):
    opts = replace(sym.options, mu_min=1e12, max_iterations=50)  # a mutant fails fast
    res = ImageSpaceRRT(sym.system(), opts).plan(sym.q_init, sym.desired_features)
    assert res.outcome.status == "failure" and res.outcome.reason.startswith("invalid start")
    assert len(res.trajectory) == 1


def test_tree_grows_by_doubling_and_backtracks():
    t = Tree(2, 3, 1, capacity=16)
    for i in range(40):
        t.add(
            i - 1, np.full(2, i), np.zeros(2), np.zeros(3), np.zeros((1, 2)), np.zeros((6, 2)), 1.0
        )
    assert t.size == 40 and t.capacity == 64
    assert list(t.path_to(5)) == [0, 1, 2, 3, 4, 5]
    assert np.array_equal(t.z[39], [39, 39])


def test_options_are_validated():
    for bad in (
        {"dt": -0.1},
        {"alpha_deg": 0.0},
        {"alpha_deg": 181.0},
        {"goal_bias_period": 0},
        {"radius": 0.0},
        {"beta": 1.5},
        {"gain": float("nan")},
        {"feature_update": "guess"},
        {"max_iterations": 0},
    ):
        with pytest.raises(OptionsError):
            PlannerOptions(**bad)
    with pytest.raises(OptionsError, match="did you mean 'alpha_deg'"):
        PlannerOptions.from_dict({"alpha_dg": 30})


def test_integrated_feature_update_reports_drift(sym):
    opts = replace(sym.options, feature_update="integrated", max_iterations=200)
    res = ImageSpaceRRT(sym.system(), opts).plan(sym.q_init, sym.desired_features, seed=0)
    assert res.stats.max_feature_drift > 0
    measured = replace(sym.options, max_iterations=200)
    res_m = ImageSpaceRRT(sym.system(), measured).plan(sym.q_init, sym.desired_features, seed=0)
    # measured mode stores what the camera sees
    assert np.allclose(
        res_m.tree["tree_features"][-1] / res_m.feature_scale,
        sym.system().features(res_m.tree["tree_q"][-1]),
        atol=1e-9,
    )


# -- Table II, seed 0 ---------------------------------------------------------------------------
@pytest.mark.parametrize(("name", "features"), TABLE_II_ROWS)
def test_table_ii_rows_plan_with_seed_0(name, features):
    sc = load_scenario(name, features=features)
    opts = replace(sc.options, time_limit=math.inf)  # iterations bound it, not a loaded clock
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.success, res.outcome.reason
    tr = res.trajectory
    _, w = tr.base_velocities_world()
    assert np.linalg.norm(w, axis=1).sum() * sc.options.dt <= 1e-10
    err = (tr.features[-1] - sc.desired_features) * res.feature_scale
    k = sc.spec.size
    assert np.linalg.norm(err[:k]) < 1.0 and np.linalg.norm(err[k:]) < 1.0
    for arm in sc.robot.arm_joints:
        assert np.linalg.norm(tr.joint_velocities[-1][arm]) <= 1e-3


def test_parent_selector_matches_the_brute_force_criteria():
    """The indexed selector (k-d tree past kd_min nodes, scanned tail) returns exactly what the
    vectorised reference of eqs. 1-2 returns, with and without the cone and exclusions."""
    rng = np.random.default_rng(51)
    n = 3000
    t = Tree(6, 1, 1, capacity=16)
    z = np.cumsum(rng.normal(size=(n, 6)), axis=0) * 0.2 + rng.normal(size=(n, 6)) * 4
    parent = np.concatenate([[-1], rng.integers(0, np.arange(1, n))])
    for i in range(n):
        t.add(
            int(parent[i]), z[i], np.zeros(6), np.zeros(1), np.zeros((1, 6)), np.zeros((6, 6)), 1.0
        )
    sel = ParentSelector(tail=256, kd_min=512)
    excl = rng.random(t.capacity) < 0.3
    for size in (100, 700, 3000):  # brute only, then k-d tree with a tail
        for _ in range(150):
            z_r = z[rng.integers(0, size)] + rng.normal(size=6) * rng.choice([0.5, 5, 50])
            for ca, ex in ((np.cos(np.pi / 3), None), (None, None), (np.cos(np.pi / 4), excl)):
                ref = select_parent(
                    z[:size], parent[:size], z_r, ca, None if ex is None else ex[:size]
                )
                got = sel.select(t, size, z_r, ca, ex)
                assert got == ref


def test_feature_scale_makes_one_unit_one_pixel_of_the_side():
    """Scaled units: the area divided by ``2 sqrt(a_d)``, so a square growing by 1 px of side
    moves about 1 scaled unit; coordinates stay in pixels; per camera."""
    from reactionless.vision import feature_scale

    s_d = np.array([300.0, 200.0, 100.0**2, 310.0, 190.0, 320.0, 240.0, 50.0**2, 1.0, 2.0])
    S = feature_scale(s_d, 2)
    np.testing.assert_array_equal(S[[0, 1, 3, 4, 5, 6, 8, 9]], 1.0)
    assert S[2] * (101.0**2 - 100.0**2) == pytest.approx(1.005)
    assert S[7] * (51.0**2 - 50.0**2) == pytest.approx(1.01)
