"""Option ``clearance_home_share`` (issue 13): a robot pair that is near its partner by design
(closer than ``min_clearance + clearance_climb`` at the robot's home configuration) gets a band
of its own, a share of its home gap (``planner/steering.py::pair_bands``), so the clearance
climb neither queries nor pushes it while it stays near its home distance. ``panda-pair``: four
link pairs 0.070-0.073 m apart inside the 0.1 m edge made every evaluation compute coal
distances on convex hulls (2,308 per plan)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import reactionless.robot.collision as collision_module
from reactionless.errors import OptionsError
from reactionless.planfile import PlanFile
from reactionless.planner import ImageSpaceRRT, PlannerOptions
from reactionless.planner.constraints import collision_model
from reactionless.planner.steering import clearance_velocity, pair_bands
from reactionless.scenario import load_scenario
from reactionless.verify import verify_plan
from reactionless.vision import feature_scale


@pytest.fixture(scope="module")
def panda():
    sc = load_scenario("panda-pair")
    return sc, collision_model(sc.robot, sc.mounts, sc.options)


def test_option_is_validated_on_in_default_and_off_in_paper():
    assert PlannerOptions.from_preset("default").clearance_home_share == 0.5
    assert PlannerOptions.from_preset("paper").clearance_home_share == 0.0
    for bad in (-0.1, 1.5, float("inf"), float("nan"), "0.5", True):
        with pytest.raises(OptionsError, match="clearance_home_share"):
            PlannerOptions(clearance_home_share=bad)  # type: ignore[arg-type]


def test_pairs_near_each_other_at_home_get_a_share_of_their_home_gap(panda):
    sc, cm = panda
    home = cm.home_distances
    robot = np.array([b < cm.n_robot for _, b in cm.pairs])
    assert np.isinf(home[~robot]).all() and np.isfinite(home[robot]).all()
    np.testing.assert_allclose(home[robot], cm.distances(sc.robot.home())[robot], atol=1e-12)
    bands = pair_bands(cm, 0.08, 0.02, 0.5)
    near = robot & (home < 0.1)
    assert near.sum() >= 4  # the link pairs 2-4 and 3-5 of both arms, and more at home
    np.testing.assert_allclose(bands[near], 0.5 * (home[near] - 0.02))
    assert (bands[~near] == 0.08).all()  # every plate pair and every pair far apart at home
    assert (pair_bands(cm, 0.08, 0.02, 0.0) == 0.08).all()  # off: one band for every pair
    # a robot whose pairs are all far apart at home (the built-in one, 0.42 m): unchanged
    plate = load_scenario("collision-plate")
    cp = collision_model(plate.robot, plate.mounts, plate.options)
    assert (pair_bands(cp, 0.08, 0.02, 0.5) == 0.08).all()


def _count_distances(monkeypatch) -> list:
    """Count coal's distance queries (each one a GJK on convex hulls for the Panda)."""
    calls: list = []
    real = collision_module.coal.distance

    def counted(*args):
        calls.append(1)
        return real(*args)

    monkeypatch.setattr(collision_module.coal, "distance", counted)
    return calls


def test_near_takes_one_limit_per_pair(panda, monkeypatch):
    sc, cm = panda
    q = sc.q_init
    d = cm.distances(q)
    one = cm.near(q, 0.1)
    same = cm.near(q, np.full(cm.n_pairs, 0.1))
    for a, b in zip(one, same, strict=True):
        np.testing.assert_array_equal(a, b)
    assert one[0].size == 4  # the four link pairs 0.070-0.073 m apart
    limits = np.full(cm.n_pairs, 0.1)
    limits[one[0][:2]] = d[one[0][:2]] - 1e-3  # two pairs get a limit below their distance
    calls = _count_distances(monkeypatch)
    idx, dist, _ = cm.near(q, limits)
    np.testing.assert_array_equal(idx, one[0][2:])
    assert len(calls) == 2  # the other two are not even queried (their own margins)
    np.testing.assert_allclose(dist, d[idx], atol=1e-12)
    assert cm.near(q, 0.1)[0].size == 4  # the margins follow the limits asked for
    # clear() answers from a near() without pairs only for margins within every limit
    far = int(np.argmax(d > 0.3))  # one pair far apart gets a large limit, the rest 0.05
    assert d[far] > 0.3
    assert not cm.near(q, np.where(np.arange(cm.n_pairs) == far, 0.2, 0.05))[0].size
    assert cm.clear(q, 0.04) and not cm.clear(q, 0.09)  # 0.09: above the 0.05 limits


def test_panda_pair_queries_no_distance_while_its_pairs_stay_near_home(panda, monkeypatch):
    sc, cm = panda
    system = sc.system()
    st = system.evaluate(sc.q_init)
    S = feature_scale(sc.desired_features, system.specs)
    z_d = S * sc.desired_features
    o = sc.options
    assert o.clearance_home_share == 0.5 and o.clearance_climb == 0.08
    calls = _count_distances(monkeypatch)
    cm._near_last = None
    assert clearance_velocity(cm, st, S, z_d, 0.08, 0.02, 0.5) is None
    assert not calls
    push = clearance_velocity(cm, st, S, z_d, 0.08, 0.02, 0.0)  # every pair the full band
    assert push is not None and np.abs(push[6:]).max() > 1e-4 and len(calls) == 4


def test_verify_recomputes_the_climb_with_the_plans_share(panda):
    """A panda-pair plan made with the share verifies; told it had none, verify recomputes
    the full-band climb its rates do not contain (integration_consistency fails)."""
    sc, _ = panda
    opts = sc.options
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.outcome.status == "success"
    assert verify_plan(PlanFile.from_result(res, sc.robot, sc.mounts, opts)).passed
    full = PlanFile.from_result(res, sc.robot, sc.mounts, replace(opts, clearance_home_share=0.0))
    check = next(c for c in verify_plan(full).checks if c.name == "integration_consistency")
    assert not check.passed
