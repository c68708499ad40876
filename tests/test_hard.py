"""Hard goals (issue 10): the weak-direction filter, the speed bound, the greedy connect, the
self-motion climb of mu, the presets and the shipped hard suite. Each planner change has a test
that fails when the change is removed."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from reactionless.errors import OptionsError, ScenarioError
from reactionless.planfile import PlanFile
from reactionless.planner import ImageSpaceRRT, PlannerOptions
from reactionless.planner.options import PRESETS
from reactionless.planner.steering import CLIMB_BAND, climb_velocity, filter_weak, self_motion
from reactionless.planner.tree import Tree, drop_bound, mu_drop
from reactionless.scenario import builtin_scenarios, load_scenario, scenario_from_dict
from reactionless.verify import verify_plan
from reactionless.vision import feature_scale


@pytest.fixture(scope="module")
def roll():
    return load_scenario("hard/roll30-one")


def _state_and_scale(sc):
    system = sc.system()
    st = system.evaluate(sc.q_init)
    return system, st, feature_scale(sc.desired_features, len(sc.mounts))


# -- the weak-direction filter --------------------------------------------------------------------
def test_filter_bounds_the_joint_rates_and_damps_the_weak_directions(roll):
    _, st, S = _state_and_scale(roll)
    zdot = 0.4 * S * (roll.desired_features - st.features)  # the law's first request
    rates = np.linalg.norm(st.law.J_r @ (zdot / S))
    assert rates > 1.0  # the roll is seen through the corner: the law asks for > 1 rad/s
    f = filter_weak(zdot, st.law.J_r, S, 0.1)
    assert np.linalg.norm(st.law.J_r @ (f / S)) == pytest.approx(0.1, rel=1e-6)
    # components along the weak (large-sigma) directions shrink far more than the strong ones
    _, sig, Vt = np.linalg.svd(st.law.J_r / S, full_matrices=False)
    ratio = np.abs(Vt @ f) / np.abs(Vt @ zdot)
    assert ratio[0] < 1e-2 * ratio[-1]
    # within the bound nothing changes; 0 disables it
    small = zdot * (0.05 / rates)
    assert np.array_equal(filter_weak(small, st.law.J_r, S, 0.1), small)
    assert filter_weak(zdot, st.law.J_r, S, 0.0) is zdot


def test_scale_mode_keeps_the_direction(roll):
    _, st, S = _state_and_scale(roll)
    zdot = 0.4 * S * (roll.desired_features - st.features)
    f = filter_weak(zdot, st.law.J_r, S, 0.1, "scale")
    assert np.linalg.norm(st.law.J_r @ (f / S)) == pytest.approx(0.1, rel=1e-9)
    assert np.allclose(f / np.linalg.norm(f), zdot / np.linalg.norm(zdot), atol=1e-12)


def test_planner_applies_the_rate_bound(roll):
    """Every extension of a tree grown with max_joint_rate starts with joint rates within it.

    The filter acts on the feature rate held over the extension, at its start (the parent's
    map); with ``substeps = n`` the path has n samples per extension and the rate row that
    starts extension e is row ``1 + n e``."""
    opts = replace(roll.options, connect_steps=0, mu_climb=0.0, max_iterations=60, settle=False)
    res = ImageSpaceRRT(roll.system(), opts).plan(roll.q_init, roll.desired_features, seed=0)
    rates = np.linalg.norm(res.trajectory.joint_velocities, axis=1)
    assert rates[1 :: opts.substeps].max() <= opts.max_joint_rate * (1 + 1e-6)
    paper = replace(opts, max_joint_rate=0.0)
    res0 = ImageSpaceRRT(roll.system(), paper).plan(roll.q_init, roll.desired_features, seed=0)
    assert np.linalg.norm(res0.trajectory.joint_velocities, axis=1).max() > 0.3


# -- the greedy connect ---------------------------------------------------------------------------
def test_connect_grows_a_goal_directed_chain(roll):
    opts = replace(roll.options, connect_steps=30, max_iterations=31, mu_climb=0.0, settle=False)
    res = ImageSpaceRRT(roll.system(), opts).plan(roll.q_init, roll.desired_features, seed=0)
    parent = res.tree["tree_parent"]
    z = res.tree["tree_features"]
    z_d = res.feature_scale * roll.desired_features
    # node 1 from the root (a random goal), then a chain 1 -> 2 -> ... towards s_d
    assert len(parent) == 32
    assert np.array_equal(parent[2:], np.arange(1, 31))
    d = np.linalg.norm(z - z_d, axis=1)
    assert np.all(np.diff(d[1:]) < 0)


def test_hard_roll_planned_over_two_seeds(roll):
    """The 30 deg roll: the direct servo leaves the image; the default preset plans it fast."""
    system = roll.system()
    for seed in (0, 1):
        res = ImageSpaceRRT(system, roll.options).plan(
            roll.q_init, roll.desired_features, seed=seed
        )
        assert res.outcome.status == "success", res.outcome.reason
        assert res.stats.iterations < 500
        assert verify_plan(PlanFile.from_result(res, roll.robot, roll.mounts, roll.options)).passed
    # the paper's Algorithm 1 does not within the same 500 iterations
    paper = PlannerOptions.from_preset("paper", max_iterations=500)
    res = ImageSpaceRRT(system, paper).plan(roll.q_init, roll.desired_features, seed=0)
    assert res.outcome.status == "failure"


def test_speed_bounded_chain_crosses_the_mu_wall():
    """mu-wall: the filtered chain stalls against mu_min 12 px from the goal; the
    speed-bounded chain keeps the straight image path and gets there (seed 0: from the filtered
    chain's end, 26 px away, with ``connect_handover``; from the same start node without)."""
    sc = load_scenario("hard/mu-wall")
    res = ImageSpaceRRT(sc.system(), replace(sc.options, max_iterations=600)).plan(
        sc.q_init, sc.desired_features, seed=0
    )
    assert res.outcome.status == "success", res.outcome.reason
    assert verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, sc.options)).passed


# -- the self-motion climb of mu ------------------------------------------------------------------
def test_self_motion_keeps_image_and_attitude_and_climb_raises_mu():
    sc = load_scenario("hard/mu-wall-depth")
    system = sc.system()
    st = system.evaluate(sc.q_init)
    n = self_motion(st)
    assert n is not None and np.linalg.norm(n) == pytest.approx(1.0)
    assert np.abs(st.J1 @ n).max() < 1e-9 * np.abs(st.J1).max()
    assert np.abs(st.robot.coupling_inertia @ n).max() < 1e-12
    # above the band nothing; below it, a momentum-free motion that raises mu
    assert not climb_velocity(system, st, 0.1, st.mu / CLIMB_BAND).any()
    mu_min = st.mu / (0.5 * (1 + CLIMB_BAND))
    v = climb_velocity(system, st, 0.1, mu_min)
    assert np.linalg.norm(v[6:]) == pytest.approx(0.05, rel=1e-9)  # half way into the band
    assert np.abs(v[3:6]).max() < 1e-12  # no base rotation
    mom = sc.robot.centroidal_momentum(st.robot.q, v)
    assert np.abs(mom).max() < 1e-10
    assert system.evaluate(sc.robot.integrate(st.robot.q, v, 0.1)).mu > st.mu


def test_smooth_climb_is_continuous_across_a_ridge_of_mu():
    """Climbing along the self-motion from mu-wall-depth's start, mu peaks within 0.1 rad: there
    the "sign" climb reverses at full rate between two states 0.01 rad apart (it chatters, and
    an RK4 step across the ridge nets no climb while its end rates carry it all: border-both's
    1.7e-6 rad executed drift); the "smooth" climb fades out there and stays continuous."""
    sc = load_scenario("hard/mu-wall-depth")
    system = sc.system()
    st = system.evaluate(sc.q_init)
    mu_min = st.mu / 1.5
    prev_st, prev = st, climb_velocity(system, st, 1.0, mu_min, "sign")
    for _ in range(100):
        st = system.evaluate(system.robot.integrate(prev_st.robot.q, prev, 0.01))
        v = climb_velocity(system, st, 1.0, mu_min, "sign")
        if v[6:] @ prev[6:] < 0:
            break
        prev_st, prev = st, v
    else:
        pytest.fail("no ridge of mu along the self-motion")
    assert np.linalg.norm(v[6:] - prev[6:]) > 0.9  # "sign": a jump of about twice the rate
    a = climb_velocity(system, prev_st, 1.0, mu_min, "smooth")
    b = climb_velocity(system, st, 1.0, mu_min, "smooth")
    assert np.linalg.norm(a[6:] - b[6:]) < 0.05
    assert max(np.linalg.norm(a[6:]), np.linalg.norm(b[6:])) < 0.05  # faded out at the ridge


def test_smooth_climb_needs_a_one_dimensional_self_motion():
    """With the orientation set (8 features) the self-motion is 3-dimensional and SVD picks an
    arbitrary direction in it: the smooth climb does nothing there."""
    sc = load_scenario("hard/mu-wall-depth")
    data = dict(sc.data)
    data["features"] = {}
    data["cameras"] = [
        {**c, "features": ["centroid", "area", "orientation"]} for c in sc.data["cameras"]
    ]
    system = scenario_from_dict(data).system()
    st = system.evaluate(sc.q_init)
    assert climb_velocity(system, st, 1.0, st.mu / 1.5, "sign").any()
    assert not climb_velocity(system, st, 1.0, st.mu / 1.5, "smooth").any()


def test_climb_crosses_the_last_pixels_along_mu_min():
    """mu-wall-depth: without the climb the tree ends 1.5-2.3 px away after 3,000 iterations."""
    sc = load_scenario("hard/mu-wall-depth")
    system = sc.system()
    opts = replace(sc.options, max_iterations=600)
    res = ImageSpaceRRT(system, opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.outcome.status == "success", res.outcome.reason
    assert verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, opts)).passed
    res0 = ImageSpaceRRT(system, replace(opts, mu_climb=0.0)).plan(
        sc.q_init, sc.desired_features, seed=0
    )
    assert res0.outcome.status == "failure"


def test_mu_drop_is_the_share_of_the_margin_lost_by_the_last_step():
    tree = Tree(2, 1, 1)
    z, J, B = np.zeros(2), np.zeros((1, 2)), np.zeros((1, 1))
    for parent, mu in ((-1, 3e5), (0, 2e5), (1, 2.5e5), (1, 1e5)):
        tree.add(parent, z, z, np.zeros(1), J, B, mu)
    assert mu_drop(tree, 0, 1e5) == 0.0  # the root
    assert mu_drop(tree, 1, 1e5) == pytest.approx(1.0)  # lost 1e5 of the 1e5 left
    assert mu_drop(tree, 2, 1e5) == 0.0  # mu rose
    assert mu_drop(tree, 3, 1e5) == np.inf  # at the bound


def test_mu_drop_limit_slows_the_chain_where_mu_falls_so_the_climb_can_act():
    """border-right: a goal-directed chain moves target 2 towards the border at ~130 px/s with
    0.03-0.1 rad/s of joint rate while mu falls 2.75e5 -> 1.05e5 in six steps, faster than the
    climb (which acts below 2 mu_min) can raise it: every chain stops at the wall 27-32 px away
    and 3,000 iterations end there. Slowing the next step by the share of the margin the last
    one lost lets the climb turn the arms along the self-motion: 178-182 iterations (seeds
    0-2; random-joints then settles only with ``mu_drop_regrowth`` and ``climb_wall_band``).
    Without ``connect_repeat_radius`` and ``drift_step_share``: skipping the repeated chains
    gets there too (seed 0), and so does the drift speed control's slowing of the chain, so
    the test isolates the mu-drop rule."""
    sc = load_scenario("hard/border-right")
    system = sc.system()
    opts = replace(sc.options, max_iterations=600, connect_repeat_radius=0.0, drift_step_share=0.0)
    assert opts.mu_drop_limit == 0.03  # the default preset's
    res = ImageSpaceRRT(system, opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.outcome.status == "success", res.outcome.reason
    assert verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, opts)).passed
    res0 = ImageSpaceRRT(system, replace(opts, mu_drop_limit=0.0)).plan(
        sc.q_init, sc.desired_features, seed=0
    )
    assert res0.outcome.status == "failure" and res0.stats.best_distance > 10.0


def test_drop_bound_regrows_by_a_bounded_factor_after_a_slowed_step():
    """After a step whose bound the mu-drop rule lowered, the next bound is at most
    ``mu_drop_regrowth`` times that step's joint rate (not back at ``max_joint_rate``)."""
    tree = Tree(2, 1, 1)
    z, B = np.zeros(2), np.zeros((6, 2))
    J = np.array([[3.0, 4.0]])  # joint rate per unit feature rate: |J zdot| = 5 |zdot|
    S = np.ones(2)
    tree.add(-1, z, z, np.zeros(1), J, B, 3e5)
    tree.add(0, z, np.array([0.006, 0.008]), np.zeros(1), J, B, 2.9e5)  # rate 0.05, drop 0.053
    tree.add(0, z, np.array([0.006, 0.008]), np.zeros(1), J, B, 3.1e5)  # rate 0.05, mu rose
    assert drop_bound(tree, 1, S, 1e5, 0.03, 2.0, False) == pytest.approx(0.05 * 0.03 / (1 / 19))
    assert drop_bound(tree, 2, S, 1e5, 0.03, 2.0, True) == pytest.approx(0.1)  # slowed: 2 x rate
    assert drop_bound(tree, 2, S, 1e5, 0.03, 2.0, False) == np.inf  # not slowed: no cap
    assert drop_bound(tree, 2, S, 1e5, 0.03, 0.0, True) == np.inf  # regrowth off
    assert drop_bound(tree, 2, S, 1e5, 0.0, 2.0, True) == np.inf  # the rule off
    assert drop_bound(tree, 0, S, 1e5, 0.03, 2.0, True) == np.inf  # the root


@pytest.fixture(scope="module")
def random_joints():
    """random-joints seed 0 with its own options (the default preset), a 600-iteration budget,
    at most 400 settling steps (it needs ~110; 223 with session 5's wall band) and the drift
    refinement off: the scenario, the options and the result."""
    sc = load_scenario("hard/random-joints")
    opts = replace(sc.options, max_iterations=600, settle_max_steps=400, drift_tolerance=0.0)
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    return sc, opts, res


#: Session 5's climb at the wall (a 0.1 band, the linear floor): the rules before it are tested
#: with it, where each was needed (the default's wider band settles some goals without them:
#: random-joints without ``mu_drop_regrowth``, mu-wall-depth seed 2 without ``mu_drop_limit``).
NARROW_WALL = {"climb_wall_band": 0.1, "climb_wall_ramp": 0.0}


@pytest.fixture(scope="module")
def random_joints_narrow(random_joints):
    """random-joints as :func:`random_joints` with session 5's wall climb (NARROW_WALL)."""
    sc, opts, _ = random_joints
    narrow = replace(opts, **NARROW_WALL)
    return (
        sc,
        narrow,
        ImageSpaceRRT(sc.system(), narrow).plan(sc.q_init, sc.desired_features, seed=0),
    )


def test_bounded_regrowth_lets_a_weak_last_error_settle_at_the_wall(random_joints_narrow):
    """random-joints reaches the radius at mu = 1.14e5 (103 iterations) with its last 0.13 px
    along the weak directions: each 0.1 rad/s settling step loses ~4e3 of mu, the mu-drop rule
    slows the next one, and after that slow step (which lost little) the bound jumped back to
    0.1 rad/s: 0.1, 0.009, 0.1, 0.004 ... rad/s until mu_min stopped settling 0.13 px from the
    goal. With the bound regrowing at most 2x per step it settles (with the climb at the wall;
    session 5's, where the rule was needed: NARROW_WALL)."""
    sc, opts, res = random_joints_narrow
    assert opts.mu_drop_regrowth == 2.0 and opts.mu_drop_limit > 0
    assert res.outcome.status == "success", res.outcome.reason
    assert res.stats.iterations < 150  # the first chain, not a longer search
    off = replace(opts, mu_drop_regrowth=0.0)
    res0 = ImageSpaceRRT(sc.system(), off).plan(sc.q_init, sc.desired_features, seed=0)
    assert res0.outcome.status == "unsettled" and "singularity" in res0.outcome.reason


def test_wall_climb_is_not_faded_near_the_wall():
    """Within ``climb_wall_band mu_min`` of mu_min the climb keeps a rate of ``mu_climb``
    times the depth into that band even where the fade near the goal made it 0; above that
    band, and far from the goal (the band's own ramp is larger there), nothing changes."""
    sc = load_scenario("hard/mu-wall-depth")
    system = sc.system()
    st = system.evaluate(sc.q_init)
    mu_min = st.mu / 1.05  # mu = 1.05 mu_min: half way into a 0.1 wall band
    v = climb_velocity(system, st, 0.0, mu_min, "sign", None, 0.3, 0.1)
    assert np.linalg.norm(v[6:]) == pytest.approx(0.15, rel=1e-9)
    assert np.abs(v[3:6]).max() < 1e-12  # no base rotation: the self-motion
    assert not climb_velocity(system, st, 0.0, mu_min, "sign", None, 0.3, 0.0).any()
    assert not climb_velocity(system, st, 0.0, mu_min, "sign", None, 0.3, 0.04).any()
    far = climb_velocity(system, st, 0.3, mu_min, "smooth")
    assert np.array_equal(far, climb_velocity(system, st, 0.3, mu_min, "smooth", None, 0.3, 0.1))


def test_wall_ramp_climbs_near_the_rate_deep_in_the_band_and_ramps_at_its_edge():
    """``climb_wall_ramp = w``: the floor is ``mu_climb tanh(((1 + b) mu_min - mu) / (w
    mu_min))``, at most the band's own ramp ``(2 mu_min - mu) / mu_min``; 0: the linear floor
    over the whole band. Checked at 1.25 and 1.05 mu_min in a 0.3 band (the default's)."""
    sc = load_scenario("hard/mu-wall-depth")
    system = sc.system()
    st = system.evaluate(sc.q_init)
    for depth, ramped, linear in (
        (1.25, 0.3 * math.tanh(0.5), 0.3 * 0.05 / 0.3),  # near the edge: tanh, not linear
        (1.05, 0.3 * 0.95, 0.3 * 0.25 / 0.3),  # deep: the band's own ramp caps tanh(2.5)
    ):
        mu_min = st.mu / depth
        v = climb_velocity(system, st, 0.0, mu_min, "sign", None, 0.3, 0.3, 0.1)
        assert np.linalg.norm(v[6:]) == pytest.approx(ramped, rel=1e-9)
        assert np.abs(v[3:6]).max() < 1e-12  # the self-motion: no base rotation
        v0 = climb_velocity(system, st, 0.0, mu_min, "sign", None, 0.3, 0.3, 0.0)
        assert np.linalg.norm(v0[6:]) == pytest.approx(linear, rel=1e-9)
    # above the band: nothing, ramp or not
    assert not climb_velocity(system, st, 0.0, st.mu / 1.31, "sign", None, 0.3, 0.3, 0.1).any()
    assert PlannerOptions().climb_wall_ramp == 0.0  # paper: linear (and no band)
    for bad in (-0.1, 1.0, math.inf, "0.1", True):
        with pytest.raises(OptionsError, match="climb_wall_ramp"):
            PlannerOptions(climb_wall_ramp=bad)


def test_wall_ramp_settles_at_the_band_edge_in_fewer_steps():
    """mu-wall-depth seed 0 reaches the radius at mu = 1.23e5, inside the default's 0.3 band:
    with the linear floor the climb's rate falls in proportion to the distance to the band's
    edge all the way across it and settling waits 69 steps for it to come to rest; with the
    tanh ramp (0.1) it climbs near ``mu_climb`` and comes to rest in 49 steps (verified: verify
    recomputes the climb with the plan's ``climb_wall_ramp``)."""
    sc = load_scenario("hard/mu-wall-depth")
    opts = replace(sc.options, max_iterations=600, drift_tolerance=0.0)
    assert opts.climb_wall_band == 0.3 and opts.climb_wall_ramp == 0.1
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.outcome.status == "success", res.outcome.reason
    assert res.stats.settle_steps < 60
    verdict = verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, opts))
    assert verdict.passed, [c.name for c in verdict.checks if not c.passed]
    lin = replace(opts, climb_wall_ramp=0.0)
    res0 = ImageSpaceRRT(sc.system(), lin).plan(sc.q_init, sc.desired_features, seed=0)
    assert res0.outcome.status == "success" and res0.stats.settle_steps > 60


def test_wall_climb_settles_a_weak_last_error_at_the_wall(random_joints, random_joints_narrow):
    """random-joints with the bounded regrowth but the climb faded near the goal at the wall
    too: settling creeps along mu = mu_min (the slowed steps cannot close the weak error and
    the faded climb cannot raise mu) and does not come to rest within 400 steps (2,000: the
    same); with the climb kept within 10 % of mu_min (session 5) it settled in 223 steps at
    mu = 1.5e5, creeping 0.12 -> 0.10 px in 150 of them at mu 1.05-1.08e5 with the floor at
    0.04-0.1 rad/s; within 30 % (the default, ramped: ``climb_wall_ramp``) the climb is
    faster there and it settles in ~110."""
    sc, opts, res = random_joints
    assert opts.climb_wall_band == 0.3
    assert res.outcome.status == "success", res.outcome.reason
    assert res.stats.settle_steps < 150 and res.trajectory.mu[-1] > 1.2e5
    # verify recomputes the law with the plan's climb_wall_band
    verdict = verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, opts))
    assert next(c for c in verdict.checks if c.name == "integration_consistency").passed
    off = replace(opts, climb_wall_band=0.0, settle_retries=0)  # the rule alone
    res0 = ImageSpaceRRT(sc.system(), off).plan(sc.q_init, sc.desired_features, seed=0)
    assert res0.outcome.status == "unsettled"
    res1 = random_joints_narrow[2]  # session 5's narrow band
    assert res1.outcome.status == "success" and res1.stats.settle_steps > 200


def test_mu_drop_limit_settles_a_chain_that_arrives_at_the_wall():
    """mu-wall-depth seed 2: the first goal-directed chain runs straight at the goal while mu
    falls 2.5e5 -> 1.0024e5 (2,450 per step at the end, the climb at 0.15-0.2 rad/s cannot
    stop it) and reaches the radius 0.97 px away with 240 of mu's margin left: the first
    settling step crosses mu_min (``unsettled``; seeds 2-4 of session 4). Slowing where mu
    falls fast, the chain arrives at mu ~ 1.1e5 (87 iterations) and the plan verifies. With
    session 5's climb at the wall (NARROW_WALL; the default's wider one saves the settling
    without the rule too)."""
    sc = load_scenario("hard/mu-wall-depth")
    system = sc.system()
    opts = replace(sc.options, max_iterations=600, **NARROW_WALL)
    res = ImageSpaceRRT(system, opts).plan(sc.q_init, sc.desired_features, seed=2)
    assert res.outcome.status == "success", res.outcome.reason
    assert res.stats.iterations < 150 and res.stats.min_mu > 1.05e5
    assert verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, opts)).passed
    # the rule alone: without retries (settle_retries) the first goal node ends the search
    off = replace(opts, mu_drop_limit=0.0, settle_retries=0)
    res0 = ImageSpaceRRT(system, off).plan(sc.q_init, sc.desired_features, seed=2)
    assert res0.outcome.status == "unsettled" and "singularity" in res0.outcome.reason


# -- the executed motion of hard plans: growth bound, settling gain, counted evaluations ---------
@pytest.fixture(scope="module")
def roll15():
    """roll15-one planned with its own options (the default preset), and its verdict."""
    sc = load_scenario("hard/roll15-one")
    res = ImageSpaceRRT(sc.system(), sc.options).plan(sc.q_init, sc.desired_features, seed=0)
    return sc, res, verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, sc.options))


def _drift(verdict) -> float:
    return next(c.value for c in verdict.checks if c.name == "executed_attitude_drift")


def test_growth_bound_keeps_a_roll_far_inside_the_executed_drift_limit(roll15):
    """With 10 features a roll's joint rates grow 0.10 -> 0.22 rad/s within every step (the
    feature rate is held while the weak directions turn); the cubic Hermite then rotates the
    base by up to 4e-11 rad per sample: 7.8e-10 rad over roll15-one, 1.1e-9 (over verify's
    1e-9) over roll90-one. Lowering the filter's bound by the parent step's growth halves it.
    The run without it has the drift refinement off (``drift_tolerance = 0``), which would
    otherwise replay its path with finer substeps and hide the difference."""
    sc, res, verdict = roll15
    assert verdict.passed and _drift(verdict) < 5e-10
    assert res.stats.refined_substeps == 0  # the growth bound, not the refinement, keeps it low
    opts = replace(sc.options, growth_exponent=0.0, drift_tolerance=0.0)
    res0 = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert _drift(verify_plan(PlanFile.from_result(res0, sc.robot, sc.mounts, opts))) > 5e-10


def test_settle_gain_shortens_the_settling(roll15):
    sc, res, verdict = roll15
    assert verdict.passed and sc.options.settle_gain == 2.0
    opts = replace(sc.options, settle_gain=0.0)
    res0 = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res0.outcome.status == "success"
    assert res.stats.settle_steps < 0.6 * res0.stats.settle_steps  # measured 22 vs 50


def test_settle_brake_brings_a_weak_last_error_to_rest():
    """depth-recede reaches the radius in 134 iterations with mu = 1.9e5; the error left
    (0.09 px at settling's 10th step) lies along the weak directions, which the filter closes
    at its 0.1 rad/s bound: the arms keep moving and mu falls to mu_min 0.023 px from the goal
    (``unsettled``). Braking there brings the robot to rest within ``settle_error``. The
    mu-drop rules of the default preset (``mu_drop_limit`` and the two beside it) keep mu off
    the bound here too, so they are off to isolate the brake, and so are retries of a goal
    whose settling fails (``settle_retries``)."""
    sc = load_scenario("hard/depth-recede")
    system = sc.system()
    drop_off = dict(mu_drop_limit=0.0, mu_drop_regrowth=0.0, climb_wall_band=0.0, settle_retries=0)
    opts = replace(sc.options, max_iterations=600, **drop_off)
    assert opts.settle_brake
    res = ImageSpaceRRT(system, opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.outcome.status == "success", res.outcome.reason
    assert res.stats.best_distance < opts.settle_error
    assert verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, opts)).passed
    off = replace(opts, settle_brake=False)
    res0 = ImageSpaceRRT(system, off).plan(sc.q_init, sc.desired_features, seed=0)
    assert res0.outcome.status == "unsettled" and "singularity" in res0.outcome.reason


def test_settle_brake_leaves_a_converging_settle_alone(roll15):
    """roll15-one's last error converges at the law's own rate (the next step needs less than
    the filter's bound): the brake does not act, the plan ends where the law converges, far
    inside ``settle_error``."""
    sc, res, verdict = roll15
    assert sc.options.settle_brake and verdict.passed
    e = feature_scale(sc.desired_features, len(sc.mounts)) * (
        res.trajectory.features[-1] - sc.desired_features
    )
    assert float(np.linalg.norm(e)) < 0.1 * sc.options.settle_error


def test_settle_brake_waits_until_the_faded_climb_is_at_rest():
    """roll15-both settles at mu = 1.45e5, inside the climb's band: 0.095 px from the goal the
    faded climb still moves the arms at 2e-4 rad/s, twice the at-rest rate, and does not brake.
    Braking there held the error and the climb and ended at the 2,000-step limit; the brake
    waits until the climb is below half the at-rest rate (38 settling steps)."""
    sc = load_scenario("hard/roll15-both")
    res = ImageSpaceRRT(sc.system(), sc.options).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.outcome.status == "success", res.outcome.reason
    assert res.stats.settle_steps < 100


def test_law_evaluations_count_the_climbs_finite_differences():
    """With mu_min = 1.5e5 mu-wall-depth climbs from its start (mu = 2.54e5 < 2 mu_min): every
    system evaluation of the search, the climb's finite differences included, is in
    ``law_evaluations`` (the root's is not). With ``climb_slope = "difference"``."""
    sc = load_scenario("hard/mu-wall-depth")
    system = sc.system()
    calls = 0
    evaluate = system.evaluate

    def counted(*args, **kwargs):
        nonlocal calls
        calls += 1
        return evaluate(*args, **kwargs)

    system.evaluate = counted  # type: ignore[method-assign]
    opts = replace(
        sc.options, substeps=1, settle=False, max_iterations=20, mu_min=1.5e5,
        climb_slope="difference",  # the analytic slope evaluates nothing (test_mu_rate.py)
    )  # fmt: skip
    res = ImageSpaceRRT(system, opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.stats.law_evaluations == calls - 1
    assert calls > 1 + 4 * res.stats.iterations  # 4 per RK4 step, and the climb's


def test_the_climb_is_computed_once_per_state(monkeypatch):
    """The self-motion climb at a step's end state (its end velocity's, the next substep's
    start and the new node's) and at the next substep's start is computed once per state: its
    finite difference is a whole system evaluation. The plan is the same."""
    import reactionless.planner.rrt as rrt

    sc = load_scenario("hard/mu-wall-depth")
    opts = replace(sc.options, substeps=2, settle=False, max_iterations=10, mu_min=1.5e5)
    ref = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    seen = []
    climb = rrt.faded_climb

    def counted(system, st, *args):
        seen.append(st)  # kept alive: ids stay unique
        return climb(system, st, *args)

    monkeypatch.setattr(rrt, "faded_climb", counted)
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert len(seen) > 4 * res.stats.iterations
    assert len({id(st) for st in seen}) == len(seen)
    np.testing.assert_array_equal(res.trajectory.q, ref.trajectory.q)


# -- presets --------------------------------------------------------------------------------------
def test_presets():
    assert PlannerOptions() == PlannerOptions.from_preset("paper")
    d = PlannerOptions.from_preset("default")
    assert d.preset == "default"
    for k, v in PRESETS["default"].items():
        assert getattr(d, k) == v
    assert PlannerOptions.from_preset("default", gain=0.5).gain == 0.5  # explicit keys win
    with pytest.raises(OptionsError, match="preset"):
        PlannerOptions.from_preset("fast")
    # a plan file's options (every key, no preset) mean the dataclass values
    assert PlannerOptions.from_dict(PlannerOptions().to_dict()) == PlannerOptions()


def test_scenario_presets(roll):
    for name in builtin_scenarios():  # the shipped Table II scenarios stay the paper's
        sc = load_scenario(name)
        if "builtin" in sc.data["robot"] and name != "collision-plate":  # (panda-pair,
            assert sc.options.preset == "paper"  # ur5-single: docs/robots.md; collision-plate:
            # planned with the default preset, docs/scenarios.md)
    assert roll.options.preset == "default"
    data = dict(roll.data)
    data["planner"] = {}  # no preset named: the default preset
    assert scenario_from_dict(data).options == PlannerOptions.from_preset("default")
    data["planner"] = {"preset": "nope"}
    with pytest.raises(ScenarioError, match="preset"):
        scenario_from_dict(data)


def test_hard_suite_is_shipped():
    names = builtin_scenarios("hard")
    assert len(names) >= 20
    for name in names:
        sc = load_scenario(name)
        assert sc.options.preset == "default" and sc.data["planner"]["preset"] == "default"
        if name.endswith("-orientation"):  # the orientation set, the same goal
            assert sc.system().feature_names == tuple(
                f"{c}.{f}" for c in ("cam1", "cam2") for f in ("xg", "yg", "a", "alpha")
            )
            ten = load_scenario(name.removesuffix("-orientation"))
            assert np.array_equal(
                sc.data["desired"]["joint_positions"], ten.data["desired"]["joint_positions"]
            )
        else:
            assert sc.n_features == 10 and f"{name}-orientation" in names
    with pytest.raises(ScenarioError, match="suite"):
        builtin_scenarios("easy")
