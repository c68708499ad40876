"""The rules of Algorithm 1 as the planner runs them: properties of short plans, read off the tree
the planner returns (not off reference copies of the rules).

Each test breaks when its rule is removed from ``ImageSpaceRRT.plan`` (tools/mutate.py tries it).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from reactionless.planner import ImageSpaceRRT
from reactionless.scenario import load_scenario


@pytest.fixture(scope="module")
def sym():
    return load_scenario("symmetric")


def _plan(sc, seed=0, **options):
    """A plan bounded by iterations only (no wall-clock budget: a loaded machine must not change
    the outcome)."""
    options.setdefault("time_limit", math.inf)
    return ImageSpaceRRT(sc.system(), replace(sc.options, **options)).plan(
        sc.q_init, sc.desired_features, seed=seed
    )


def _recovered_goals(res, gain, beta):
    """The random goal ``z_r`` behind every node, recovered by inverting eq. 3 (valid when the
    bound ``a_bound`` did not clip: ``zdot_c = zdot_p + beta (-gain (z_p - z_r) - zdot_p)``)."""
    t = res.tree
    par, z, zd = t["tree_parent"], t["tree_features"], t["tree_feature_velocities"]
    c = np.arange(1, len(par))
    p = par[c]
    u = (zd[c] - zd[p]) / beta
    return c, p, z[p] + (u + zd[p]) / gain


def test_every_parent_satisfies_the_direction_criterion_in_a_plan(sym):
    """Eq. 1 inside the planner: the heading of each chosen (non-root) parent is within alpha of
    the direction to the goal it was chosen for; without the criterion many are not."""
    opts = {"a_bound": 1e9, "max_iterations": 150, "settle": False}  # eq. 3 never clips
    cos_alpha = math.cos(replace(sym.options, **opts).alpha)
    cosines = {}
    for crit in (True, False):
        res = _plan(sym, direction_criterion=crit, **opts)
        par, z = res.tree["tree_parent"], res.tree["tree_features"]
        c, p, z_r = _recovered_goals(res, sym.options.gain, sym.options.beta)
        keep = par[p] >= 0  # the root has no heading: always a candidate
        d_r = z_r[keep] - z[p[keep]]
        d_p = z[p[keep]] - z[par[p[keep]]]
        cosines[crit] = np.einsum("ij,ij->i", d_r, d_p) / (
            np.linalg.norm(d_r, axis=1) * np.linalg.norm(d_p, axis=1)
        )
    assert len(cosines[True]) > 100
    assert cosines[True].min() >= cos_alpha - 1e-9
    assert (cosines[False] < cos_alpha - 1e-3).sum() > 10  # the test can see a violation


def test_each_parent_is_the_nearest_admissible_node_in_a_plan(sym):
    """Eq. 2 inside the planner: among the nodes existing when a node was added, none passing
    eq. 1 is nearer to the recovered goal than the parent chosen."""
    res = _plan(sym, a_bound=1e9, max_iterations=120, settle=False)
    par, z = res.tree["tree_parent"], res.tree["tree_features"]
    cos_alpha = math.cos(sym.options.alpha)
    c, p, z_r = _recovered_goals(res, sym.options.gain, sym.options.beta)
    for ci, pi, zr in zip(c, p, z_r, strict=True):
        cand = np.arange(ci)  # nodes are added in order: these existed
        d_r = zr - z[cand]
        d_p = z[cand] - z[np.maximum(par[cand], 0)]
        dot = np.einsum("ij,ij->i", d_r, d_p)
        ok = (dot >= cos_alpha * np.linalg.norm(d_r, axis=1) * np.linalg.norm(d_p, axis=1)) | (
            par[cand] < 0
        )
        dist = np.linalg.norm(d_r, axis=1)
        assert dist[pi] <= dist[ok].min() * (1 + 1e-9) + 1e-9


def test_feature_velocity_change_is_bounded_in_a_plan(sym):
    """Eq. 3's bound inside the planner: ``|s_dot_new - s_dot_p| <= beta a_bound``, reached."""
    res = _plan(sym, max_iterations=150, settle=False)
    par, zd = res.tree["tree_parent"], res.tree["tree_feature_velocities"]
    step = np.linalg.norm(zd[1:] - zd[par[1:]], axis=1)
    bound = sym.options.beta * sym.options.a_bound
    assert step.max() <= bound * (1 + 1e-12)
    assert (step > bound * (1 - 1e-9)).sum() > 10  # the bound is active, so the test can fail


def test_a_node_parents_one_goal_extension_and_then_no_parent(sym):
    """The goal-extension remedy: with every iteration goal-biased and the root's goal extension
    rejected (a step far out of view), the root is not tried again, so later iterations find
    no parent (each counted as ``no_parent``); unlimited, the same rejection repeats."""
    opts = {"dt": 50.0, "goal_bias_period": 1, "max_iterations": 20}
    res = _plan(sym, **opts)
    assert res.stats.nodes == 1
    assert res.stats.rejections["field_of_view"] == 1
    assert res.stats.rejections["no_parent"] == 19
    unlimited = _plan(sym, goal_extensions_per_node=0, **opts)
    assert unlimited.stats.rejections["field_of_view"] == 20
    assert unlimited.stats.rejections["no_parent"] == 0


def test_goal_extension_limit_counts_accepted_extensions(sym):
    """With every iteration goal-biased, each node parents at most ``goal_extensions_per_node``
    children (limit 2: at most 2; unlimited, the deterministic goal step repeats identically)."""
    for limit in (1, 2):
        res = _plan(
            sym, dt=5.0, goal_bias_period=1, max_iterations=20, goal_extensions_per_node=limit
        )
        par = res.tree["tree_parent"]
        assert np.bincount(par[1:]).max() <= limit
    res = _plan(sym, dt=5.0, goal_bias_period=1, max_iterations=20, goal_extensions_per_node=0)
    assert np.bincount(res.tree["tree_parent"][1:]).max() > 2


def test_every_node_respects_mu_min(sym):
    """The singularity bound inside the planner: a bound between the tree's values rejects."""
    free = _plan(sym, max_iterations=150, settle=False, mu_min=0.0)
    mu = free.tree["tree_mu"]
    bound = float(np.quantile(mu, 0.3))
    res = _plan(sym, max_iterations=150, settle=False, mu_min=bound)
    assert res.tree["tree_mu"].min() >= bound
    assert res.stats.rejections["singularity"] > 0
    assert res.trajectory.mu.min() >= bound


@pytest.fixture(scope="module")
def settled(sym):
    """A quick success (half the iterations goal-biased), settled to rest."""
    res = _plan(sym, goal_bias_period=2, max_iterations=400)
    assert res.success, res.outcome.reason
    return res


def test_settling_brings_the_plan_to_rest(sym, settled):
    o = sym.options
    tr = settled.trajectory
    assert settled.stats.settle_steps > 0
    assert tr.settle_from == len(tr) - settled.stats.settle_steps
    err = np.linalg.norm((tr.features[-1] - settled.desired_features) * settled.feature_scale)
    assert err < o.settle_error
    for arm in sym.robot.arm_joints:
        assert np.linalg.norm(tr.joint_velocities[-1][arm]) < o.settle_joint_velocity
    # at the radius (before settling) it was not at rest yet
    before = tr.joint_velocities[tr.settle_from - 1]
    assert max(np.linalg.norm(before[a]) for a in sym.robot.arm_joints) > o.settle_joint_velocity


def test_settling_waits_for_the_joint_rates(sym):
    """With ``settle_error`` as wide as the radius the error holds on arrival: settling still
    continues until every arm's joint rates are below ``settle_joint_velocity``."""
    o = replace(sym.options, settle_error=sym.options.radius)
    res = _plan(sym, goal_bias_period=2, max_iterations=400, settle_error=o.settle_error)
    assert res.success and res.stats.settle_steps > 0
    tr = res.trajectory
    for arm in sym.robot.arm_joints:
        assert np.linalg.norm(tr.joint_velocities[-1][arm]) < o.settle_joint_velocity


def test_settling_can_be_switched_off_and_is_capped(sym):
    off = _plan(sym, goal_bias_period=2, max_iterations=400, settle=False)
    assert off.success and off.stats.settle_steps == 0
    capped = _plan(sym, goal_bias_period=2, max_iterations=400, settle_max_steps=3)
    assert capped.stats.settle_steps == 3


def test_zero_base_rotation_along_a_plan(settled, sym):
    """The secondary task over the whole plan: the base attitude never changes."""
    tr = settled.trajectory
    _, w = tr.base_velocities_world()
    assert np.abs(w).max() <= 1e-9 * (1 + np.abs(tr.joint_velocities).max())
    q0 = tr.q[0, 3:7]
    assert np.abs(np.abs(tr.q[:, 3:7] @ q0) - 1.0).max() < 1e-12


def test_measured_features_are_stored_by_default(sym):
    res = _plan(sym, max_iterations=60, settle=False)
    system = sym.system()
    t = res.tree
    for i in (1, len(t["tree_q"]) // 2, len(t["tree_q"]) - 1):
        seen = system.features(t["tree_q"][i]) * res.feature_scale
        np.testing.assert_allclose(t["tree_features"][i], seen, rtol=0, atol=1e-9)


def test_integrated_features_are_the_papers_update(sym):
    """``feature_update = "integrated"`` stores ``s_p + s_dot dt`` exactly (and the drift from
    what the camera sees is reported)."""
    res = _plan(
        sym, max_iterations=60, settle=False, feature_update="integrated", integrator="euler"
    )
    t = res.tree
    par, z, zd = t["tree_parent"], t["tree_features"], t["tree_feature_velocities"]
    np.testing.assert_array_equal(z[1:], z[par[1:]] + zd[1:] * sym.options.dt)
    system = sym.system()
    seen = np.array([system.features(q) for q in t["tree_q"][1:]]) * res.feature_scale
    drift = np.linalg.norm(z[1:] - seen, axis=1).max()
    assert drift > 1e-6
    assert res.stats.max_feature_drift == pytest.approx(drift, rel=1e-6)


def test_substeps_give_samples_at_each_part(sym):
    """With ``substeps = n`` the trajectory holds n samples per edge, the last of each on the
    tree's node, the others where re-evaluating the map put them."""
    n = 3
    res = _plan(sym, max_iterations=60, settle=False, substeps=n)
    tr = res.trajectory
    t = res.tree
    last = int(np.flatnonzero((t["tree_q"] == tr.q[-1]).all(axis=1))[0])
    path = [last]
    while t["tree_parent"][path[-1]] >= 0:
        path.append(int(t["tree_parent"][path[-1]]))
    path = path[::-1]
    assert len(tr) == 1 + n * (len(path) - 1)
    np.testing.assert_array_equal(tr.q[::n], t["tree_q"][path])
    assert tr.time[1] == pytest.approx(sym.options.dt / n)
    # within an edge the joint rates change: the map was re-evaluated at each part's start
    assert not np.array_equal(tr.v[1, 6:], tr.v[2, 6:])


def test_trajectory_velocities_integrate_to_the_next_sample(sym):
    """With the paper's held rate (``integrator = "euler"``), each sample's velocity (the
    parent's map applied to the edge's feature rate) takes the previous configuration to it, bit
    for bit (the step the planner took). RK4 plans: tests/test_continuous_motion.py."""
    res = _plan(sym, goal_bias_period=2, max_iterations=400, integrator="euler")
    assert res.success, res.outcome.reason
    tr = res.trajectory
    robot = sym.robot
    for k in range(1, len(tr)):
        np.testing.assert_array_equal(robot.integrate(tr.q[k - 1], tr.v[k], tr.dt), tr.q[k])


def test_random_goals_come_from_the_sampler_box_with_the_margin(sym):
    """Every goal behind a node (recovered from eq. 3) is ``s_d`` or inside the sampler's box
    built from the start's view, the goal and the planner's ``image_margin``; the box is tight."""
    from reactionless.planner import FeatureSampler

    res = _plan(sym, a_bound=1e9, max_iterations=150, settle=False, image_margin=20.0)
    system = sym.system()
    st0 = system.evaluate(sym.q_init)
    box = FeatureSampler(
        [m.camera for m in system.mounts],
        list(st0.observations),
        [sym.desired_features[sl] for sl in system.camera_slices()],
        20.0,
    )
    _, _, z_r = _recovered_goals(res, sym.options.gain, sym.options.beta)
    s_r = z_r / res.feature_scale
    is_goal = np.all(np.abs(s_r - sym.desired_features) <= 1e-6 * (1 + np.abs(s_r)), axis=1)
    tol = 1e-6 * (1 + np.abs(box.high))
    inside = np.all((s_r >= box.low - tol) & (s_r <= box.high + tol), axis=1)
    assert inside[~is_goal].all() and (~is_goal).sum() > 100
    span = box.high - box.low
    assert (s_r[~is_goal].min(axis=0) < box.low + 0.1 * span).all()
    assert (s_r[~is_goal].max(axis=0) > box.high - 0.1 * span).all()
