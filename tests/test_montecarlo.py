"""Robustness of the flight (issue 11, item 4): model errors drawn per seed, flown on the one
campaign harness (kind ``execute``)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import require_mujoco
from reactionless.errors import ConfigurationError
from reactionless.execution.perturb import ModelErrors
from reactionless.robot import FreeFloatingRobot

CAMERA = dict(fx=800.0, fy=800.0, cx=319.5, cy=239.5, width=640, height=480)
ERRORS = ModelErrors(mass=0.1, inertia=0.1, com=0.1, intrinsics=0.02, base_rate=1e-6, seed=4)


@pytest.fixture(scope="module")
def nominal():
    return FreeFloatingRobot.builtin("physical")


def _bodies(robot):
    return [robot.model.inertias[i] for i in range(1, robot.model.njoints)]


def test_each_model_error_stays_within_its_range_and_is_drawn_per_seed(nominal):
    true = ERRORS.draw(nominal, [CAMERA, CAMERA])
    again = ERRORS.draw(nominal, [CAMERA, CAMERA])
    other = ModelErrors(**{**ERRORS.__dict__, "seed": 5}).draw(nominal, [CAMERA, CAMERA])
    nom, got = _bodies(nominal), _bodies(true.robot)
    m = np.array([b.mass / a.mass for a, b in zip(nom, got, strict=True)])
    assert np.all(np.abs(m - 1) <= 0.1) and np.ptp(m) > 0.02  # every body its own draw
    for a, b in zip(nom, got, strict=True):
        k = np.asarray(b.inertia) / np.where(a.inertia == 0, 1, a.inertia)
        nz = np.asarray(a.inertia) != 0
        assert np.allclose(k[nz], k[nz][0]) and abs(k[nz][0] - 1) <= 0.1  # one factor per body
        lever = np.asarray(a.lever)
        big = np.abs(lever) > 1e-9
        assert np.all(np.abs(np.asarray(b.lever)[big] / lever[big] - 1) <= 0.1)
    for c in true.cameras:
        for key in ("fx", "fy", "cx", "cy"):
            assert abs(c[key] / CAMERA[key] - 1) <= 0.02 and c[key] != CAMERA[key]
        assert (c["width"], c["height"]) == (640, 480)
    assert np.linalg.norm(true.base_twist[3:]) == pytest.approx(1e-6, rel=1e-12)
    assert not true.base_twist[:3].any()
    # the same seed, the same world; another seed, another one; the nominal robot untouched
    assert [b.mass for b in _bodies(again.robot)] == [b.mass for b in got]
    assert [b.mass for b in _bodies(other.robot)] != [b.mass for b in got]
    assert [b.mass for b in _bodies(nominal)] == [
        b.mass for b in _bodies(FreeFloatingRobot.builtin("physical"))
    ]


def test_no_errors_draw_the_nominal_world(nominal):
    true = ModelErrors().draw(nominal, [CAMERA])
    assert [b.mass for b in _bodies(true.robot)] == [b.mass for b in _bodies(nominal)]
    assert true.cameras == [CAMERA] and not true.base_twist.any()


@pytest.mark.parametrize("bad", [{"mass": 1.0}, {"com": -0.1}, {"base_rate": float("nan")}])
def test_bad_model_errors_are_refused(bad):
    with pytest.raises(ConfigurationError):
        ModelErrors(**bad)


def test_a_flight_meets_the_true_world_and_the_campaign_row_reports_it(short_plan, monkeypatch):
    require_mujoco()
    from reactionless.campaign import flight
    from reactionless.execution import ExecutionOptions, execute_plan
    from reactionless.scenario import load_scenario

    _, plan = short_plan
    opts = ExecutionOptions(engine="mujoco", hold=0.1, camera_rate=10.0)
    nominal = execute_plan(plan, opts).summary()
    spin = execute_plan(plan, opts, errors=ModelErrors(base_rate=1e-5, seed=1)).summary()
    # zero momentum at the start stays zero; a base rate turns the base for the whole flight
    assert nominal["momentum_max"] < 1e-8 and spin["momentum_max"] > 1e-6
    duration = spin["duration_s"]
    assert spin["attitude_drift_final_rad"] == pytest.approx(1e-5 * duration, rel=0.05)
    with pytest.raises(ConfigurationError, match="mujoco"):
        execute_plan(plan, ExecutionOptions(engine="kinematic"), errors=ModelErrors(seed=1))

    # the campaign's execute kind: one row per draw, the flight's figures in flight_ columns
    class Done:
        class outcome:
            status = "success"

    monkeypatch.setattr(flight, "_plan", lambda sc, o, seed: (Done, plan))
    sc = load_scenario("symmetric-physical")
    table = {"engine": "mujoco", "hold": 0.1, "camera_rate": 10.0, "mass": 0.1, "inertia": 0.1}
    ident = dict(experiment="", kind="execute", scenario="s", features=6, seed=2, worker="")
    row = flight.fly_row(sc, sc.options, 2, table, "key", ident, 0.0)
    again = execute_plan(plan, opts, errors=ModelErrors(mass=0.1, inertia=0.1, seed=2)).summary()
    assert (
        row.flight_drift_max_rad
        == again["attitude_drift_max_rad"]
        > 10 * (nominal["attitude_drift_max_rad"])
    )
    assert row.flight_occluded_samples == 0 and row.flight_peak_torque_ratio > 0
    assert [c.flight_final_error_px for c in row.cameras] == list(again["final_error_px"].values())
