"""Plan files (DESIGN section 6) and the independent verifier."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from reactionless.errors import PlanFileError
from reactionless.planfile import ARRAY_KEYS, META_KEYS, PlanFile, read_plan, write_plan
from reactionless.planner import ImageSpaceRRT
from reactionless.scenario import load_scenario
from reactionless.verify import verify_plan


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    sc = load_scenario("symmetric")
    opts = replace(sc.options, time_limit=1e6)  # iterations decide, not a loaded machine
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    assert res.success
    path = tmp_path_factory.mktemp("plan") / "plan.npz"
    write_plan(path, res, sc.robot, sc.mounts, opts, sc.data)
    return sc, res, path


def test_round_trip_keeps_every_array_and_meta(planned):
    sc, res, path = planned
    plan = read_plan(path)
    for k in ARRAY_KEYS:
        assert k in plan.arrays
    for k in META_KEYS:
        assert k in plan.meta
    assert plan.meta["format"] == "reactionless-plan" and plan.meta["version"] == 2
    assert plan.meta["joint_names"] == list(sc.robot.joint_names)
    assert plan.meta["feature_names"] == list(res.feature_names)
    assert np.array_equal(plan.configurations(), res.trajectory.q)
    np.testing.assert_allclose(plan.velocities_local(), res.trajectory.v, atol=1e-15)
    assert np.array_equal(plan["desired_features"], res.desired_features)
    assert plan.meta["outcome"]["status"] == "success"
    assert plan.meta["stats"]["nodes"] == res.stats.nodes
    # the robot is rebuilt from the stored URDF alone
    assert plan.robot().urdf == sc.robot.urdf
    q = np.concatenate(
        [plan["base_position"][0], plan["base_quaternion"][0], plan["joint_positions"][0]]
    )
    assert np.array_equal(q, sc.q_init)


def test_verify_passes_on_a_plan(planned):
    _, _, path = planned
    verdict = verify_plan(read_plan(path))
    assert verdict.passed, [c for c in verdict.checks if not c.passed]
    names = {c.name for c in verdict.checks}
    assert {
        "momentum",
        "attitude_drift",
        "feature_reprojection",
        "joint_limits",
        "field_of_view",
        "integration_consistency",
        "final_error",
        "final_joint_velocity",
    } <= names


def _tamper(path, tmp_path, key, fn):
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    arrays[key] = fn(arrays[key].copy())
    out = tmp_path / f"tampered_{key}.npz"
    np.savez(out, **arrays)
    return read_plan(out)


def test_verify_fails_on_a_perturbed_joint_velocity(planned, tmp_path):
    _, _, path = planned

    def bump(a):
        a[len(a) // 2, 3] += 1e-3
        return a

    verdict = verify_plan(_tamper(path, tmp_path, "joint_velocities", bump))
    failed = {c.name for c in verdict.checks if not c.passed}
    assert not verdict.passed
    assert {"momentum", "integration_consistency"} <= failed


def test_verify_fails_on_a_rotated_base(planned, tmp_path):
    _, _, path = planned

    def rotate(a):
        half = 0.5 * 1e-4  # 1e-4 rad about z from the middle on
        n = len(a) // 2
        a[n:] = [[0, 0, np.sin(half), np.cos(half)]] * (len(a) - n)
        return a

    verdict = verify_plan(_tamper(path, tmp_path, "base_quaternion", rotate))
    failed = {c.name for c in verdict.checks if not c.passed}
    assert {"attitude_drift", "integration_consistency", "feature_reprojection"} <= failed


def test_failed_plan_is_written_with_its_outcome(tmp_path):
    sc = load_scenario("symmetric")
    opts = replace(sc.options, max_iterations=40)
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    path = write_plan(tmp_path / "partial.npz", res, sc.robot, sc.mounts, opts, sc.data)
    plan = read_plan(path)
    assert plan.meta["outcome"]["status"] == "failure"
    verdict = verify_plan(plan)
    # physics holds along the partial; only the outcome and the final-error checks fail
    failed = {c.name for c in verdict.checks if not c.passed}
    assert failed <= {"outcome", "final_error", "final_joint_velocity", "executed_final_error"}
    assert {"outcome", "final_error"} <= failed


def _tamper_meta(path, tmp_path, fn):
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"]))
    fn(meta)
    arrays["meta"] = np.array(json.dumps(meta))
    out = tmp_path / "tampered_meta.npz"
    np.savez(out, **arrays)
    return read_plan(out)


def _failed(verdict):
    return {c.name for c in verdict.checks if not c.passed}


@pytest.mark.parametrize("status", ["unsettled", "failure", "interrupted"])
def test_verify_fails_a_plan_whose_outcome_is_not_success(planned, tmp_path, status):
    _, _, path = planned

    def relabel(meta):
        meta["outcome"] = {"status": status, "reason": "relabelled"}

    verdict = verify_plan(_tamper_meta(path, tmp_path, relabel))
    assert not verdict.passed and verdict.status == status
    assert _failed(verdict) == {"outcome"}  # the samples themselves are fine
    (check,) = [c for c in verdict.checks if c.name == "outcome"]
    assert check.detail == f"{status}: relabelled"


def test_verify_recomputes_mu_against_the_plans_bound(planned, tmp_path):
    _, res, path = planned
    plan = read_plan(path)
    (mu,) = [c for c in verify_plan(plan).checks if c.name == "singularity"]
    assert mu.passed and mu.threshold == plan.meta["planner"]["mu_min"]
    assert mu.value == pytest.approx(res.trajectory.mu.min(), rel=1e-9)

    def raise_bound(meta):
        meta["planner"]["mu_min"] = 1.01 * float(res.trajectory.mu.min())

    verdict = verify_plan(_tamper_meta(path, tmp_path, raise_bound))
    assert _failed(verdict) == {"singularity"}


def test_verify_does_not_trust_the_stored_mu(planned, tmp_path):
    _, res, path = planned
    bound = 1.01 * float(res.trajectory.mu.min())
    # the stored mu claims every sample is far above the bound: the recomputed one disagrees
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"]))
    meta["planner"]["mu_min"] = bound
    arrays["meta"] = np.array(json.dumps(meta))
    arrays["mu"] = np.full_like(arrays["mu"], 10 * bound)
    np.savez(tmp_path / "lying.npz", **arrays)
    verdict = verify_plan(read_plan(tmp_path / "lying.npz"))
    assert {"singularity", "mu_consistency"} <= _failed(verdict)


def test_verify_checks_the_stored_mu_agrees(planned, tmp_path):
    _, _, path = planned

    def off(a):
        a[len(a) // 2] *= 1 + 1e-4
        return a

    verdict = verify_plan(_tamper(path, tmp_path, "mu", off))
    assert _failed(verdict) == {"mu_consistency"}


def test_write_is_atomic_and_leaves_no_temporary(planned, tmp_path):
    sc, res, _ = planned
    path = tmp_path / "p.npz"
    path.write_bytes(b"old")
    write_plan(path, res, sc.robot, sc.mounts, sc.options)
    assert read_plan(path).meta["format"] == "reactionless-plan"
    assert [p.name for p in tmp_path.iterdir()] == ["p.npz"]


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: None, "no such plan file"),
        (lambda p: p.write_bytes(b"PK\x03\x04garbage"), "truncated or corrupted"),
        (lambda p: np.savez(p, time=np.zeros(2)), "missing key 'meta'"),
        (
            lambda p: np.savez(p, meta=np.array(json.dumps({"format": "x"}))),
            "not a reactionless plan",
        ),
        (
            lambda p: np.savez(
                p, meta=np.array(json.dumps({"format": "reactionless-plan", "version": 9}))
            ),
            "unsupported plan format version 9",
        ),
        (lambda p: np.savez(p, meta=np.array([{"a": 1}], dtype=object)), "pickled"),
    ],
)
def test_bad_plan_files_are_refused_with_one_line(tmp_path, make, message):
    p = tmp_path / "bad.npz"
    make(p)
    with pytest.raises(PlanFileError, match=message) as exc:
        read_plan(p)
    assert "\n" not in str(exc.value)


def test_truncated_real_plan_is_refused(planned, tmp_path):
    _, _, path = planned
    data = path.read_bytes()
    p = tmp_path / "cut.npz"
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(PlanFileError):
        read_plan(p)


# -- PlanFile.system(): the one place a plan file becomes a system ------------------------------
def test_plan_system_is_the_scenarios_system_with_its_law(planned, tmp_path):
    sc, res, path = planned
    system = read_plan(path).system()
    assert list(system.feature_names) == list(res.feature_names)
    assert [m.name for m in system.mounts] == [m.name for m in sc.mounts]
    q = res.trajectory.q[len(res.trajectory) // 2]
    np.testing.assert_array_equal(system.evaluate(q).features, sc.system().evaluate(q).features)

    def damped(meta):
        meta["scenario"]["law"] = {"damping": 0.5}

    assert _tamper_meta(path, tmp_path, damped).system().law.pinv.damping == 0.5


def test_plan_system_refuses_feature_names_that_do_not_match_the_cameras(planned):
    _, _, path = planned
    good = read_plan(path)  # read_plan refuses such a file; a PlanFile made in memory can hold one
    meta = json.loads(json.dumps(good.meta))
    meta["feature_names"] = list(reversed(meta["feature_names"]))
    plan = PlanFile(good.path, good.arrays, meta)
    with pytest.raises(PlanFileError, match="do not match its cameras"):
        plan.system()
    with pytest.raises(PlanFileError, match="do not match its cameras"):
        verify_plan(plan)
