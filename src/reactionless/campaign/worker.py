"""The one run function of every campaign and reproduction (:func:`run_one`), and the one
thread limiter of their worker processes."""

from __future__ import annotations

import os
import socket
import threading
import time
from typing import Any

import numpy as np

from reactionless.campaign.row import CameraFigures, RunRow
from reactionless.campaign.spec import run_key

__all__ = ["run_one", "limit_threads", "THREAD_VARS", "DEADBAND"]

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
#: velocities below this count as zero for sign reversals [rad/s, scaled px/s]
DEADBAND = 1e-4

_local = threading.local()
_threads_limited = False


def limit_threads() -> None:
    """One BLAS/OpenMP thread in this process (libraries loaded later read the variables;
    threadpoolctl, when installed, limits those already loaded)."""
    global _threads_limited
    if _threads_limited:
        return
    for var in THREAD_VARS:
        os.environ[var] = "1"
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        pass
    else:
        threadpool_limits(1)
    _threads_limited = True


def init_local_worker() -> None:
    """Initializer of local worker processes: Ctrl-C is the driver's (a terminal sends it to the
    whole process group), SIGTERM kills (the driver terminates workers on a stop)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    limit_threads()


def _scenario(source: str, features: int):
    """The loaded scenario, cached per thread (the robot model holds mutable Pinocchio data).

    ``features`` overrides the file's count (6 or 10) only where it differs from the file's
    own features: a file with per-camera lists (8 with the orientation set) loads as written."""
    cache = getattr(_local, "scenarios", None)
    if cache is None:
        cache = _local.scenarios = {}
    k = (source, features)
    if k not in cache:
        from reactionless.scenario import load_scenario

        if len(cache) >= 8:
            cache.clear()
        sc = load_scenario(source)
        cache[k] = sc if sc.n_features == features else load_scenario(source, features=features)
    return cache[k]


def _line(text: str) -> str:
    return " ".join(str(text).split())


def run_one(
    scenario: str,
    features: int,
    seed: int,
    options: dict[str, Any],
    label: str | None = None,
    verify: bool = True,
    kind: str = "rrt",
    experiment: str = "",
    profile: bool = False,
    flight: dict[str, Any] | None = None,
    ompl: dict[str, Any] | None = None,
) -> RunRow:
    """Do one run and return its row.

    ``scenario`` is a built-in name or a scenario file path (loaded here, in the worker);
    ``options`` are planner options (missing ones from the scenario); ``label`` is the
    ``scenario`` column (default: ``scenario``); ``kind`` ``"rrt"`` plans
    (:class:`ImageSpaceRRT`), ``"direct"`` servoes directly (:class:`DirectServo`),
    ``"execute"`` flies a plan under the model errors of ``flight`` (``campaign/flight.py``). With
    ``verify`` the result is checked by :func:`reactionless.verify.verify_plan` as the plan file
    it would be written as (in memory); ``solved`` means the run succeeded and (with ``verify``)
    passed every check. ``profile`` keeps the sampled profiles (:attr:`RunRow.profile`).
    ``kind = "ompl"`` plans with one of OMPL's control planners on the same problem, ``ompl``
    its settings (:mod:`reactionless.campaign.ompl_peer`; the ``[peers]`` extra).
    Never raises for a failed run: an exception becomes a row with status ``error``.
    """
    t0 = time.perf_counter()
    limit_threads()
    label = label or scenario
    ident: dict[str, Any] = {
        "experiment": experiment,
        "kind": kind,
        "scenario": label,
        "features": int(features),
        "seed": int(seed),
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    key = ""
    try:
        from reactionless.planner import DirectServo, ImageSpaceRRT, PlannerOptions

        sc = _scenario(scenario, int(features))
        opts = PlannerOptions.from_dict(sc.options.to_dict() | dict(options))
        full = opts.to_dict()
        flight_pairs = tuple(sorted((flight or {}).items()))
        key = run_key(label, sc.n_features, seed, full, kind, experiment, flight_pairs, ompl)
        system = sc.system()
        if kind == "execute":
            from reactionless.campaign.flight import fly_row

            return fly_row(sc, opts, seed, dict(flight or {}), key, ident, t0)
        if kind == "ompl":
            from reactionless.campaign.ompl_peer import OmplSettings, plan_ompl

            settings = OmplSettings.from_dict(ompl or {})
            result = plan_ompl(system, opts, sc.q_init, sc.desired_features, seed, settings)
        elif kind == "direct":
            result = DirectServo(system, opts).run(sc.q_init, sc.desired_features)
        elif kind == "rrt":
            result = ImageSpaceRRT(system, opts).plan(sc.q_init, sc.desired_features, seed=seed)
        else:
            raise ValueError(f"kind {kind!r}: expected 'rrt', 'direct', 'execute' or 'ompl'")
        verdict = _verify(result, sc, opts) if verify else None
        return _row(result, sc, opts, verdict, key, ident, profile, t0)
    except Exception as exc:  # a result, not a crash: the row says what went wrong
        return RunRow(
            run_key=key,
            status="error",
            reason=_line(f"{type(exc).__name__}: {exc}"),
            solved=False,
            verified=False if verify else None,
            run_time_s=time.perf_counter() - t0,
            **ident,
        )


def _verify(result, sc, opts):
    """The ``verify`` verdict of the plan file the result would be written as, or the exception
    that verification raised."""
    from reactionless.planfile import PlanFile
    from reactionless.verify import verify_plan

    try:
        return verify_plan(PlanFile.from_result(result, sc.robot, sc.mounts, opts))
    except Exception as exc:
        return exc


def _row(result, sc, opts, verdict, key, ident, profile, t0) -> RunRow:
    from reactionless.metrics import per_arm_norms, per_camera_errors, smoothness
    from reactionless.metrics import total_base_reaction as reaction

    tr, st = result.trajectory, result.stats
    system = sc.system()
    slices = system.camera_slices()  # each camera's part of the feature vector
    arms = sc.robot.arm_joints
    radius = max(0, tr.settle_from - 1)  # the last sample before settling

    def errors(i: int) -> list[float]:
        return per_camera_errors(
            tr.features[i], result.desired_features, result.feature_scale, slices
        )

    checks: dict[str, list[float]] = {}
    if verdict is None:
        verified, failures = None, ""
    elif isinstance(verdict, Exception):
        verified = False
        failures = _line(f"verification error: {type(verdict).__name__}: {verdict}")
    else:
        verified = verdict.passed
        failures = ";".join(sorted({c.name for c in verdict.checks if not c.passed}))
        for c in verdict.checks:
            checks.setdefault(c.name, []).append(c.value)
    executed = checks.get("executed_final_error", [])
    at_radius, final = errors(radius), errors(len(tr) - 1)
    rates_radius = per_arm_norms(tr.joint_velocities[radius], arms)
    rates_final = per_arm_norms(tr.joint_velocities[-1], arms)
    cameras = tuple(
        CameraFigures(
            m.name,
            feature_error_px_at_radius=at_radius[i],
            final_feature_error_px=final[i],
            executed_final_feature_error_px=executed[i] if i < len(executed) else None,
            joint_velocity_norm_at_radius=rates_radius[i],
            final_joint_velocity_norm=rates_final[i],
        )
        for i, m in enumerate(sc.mounts)
    )
    end = max(2, tr.settle_from)  # smoothness of the planned part, before settling
    sj = smoothness(tr.joint_velocities[:end], tr.dt, DEADBAND)
    first = slices[0]  # the first camera's feature rates
    sf = smoothness((tr.feature_velocities * result.feature_scale)[:end, first], tr.dt, DEADBAND)
    _, ang = tr.base_velocities_world()
    drift = checks.get("executed_attitude_drift")
    solved = result.outcome.status == "success" and verified is not False
    return RunRow(
        run_key=key,
        status=result.outcome.status,
        reason=_line(result.outcome.reason),
        solved=bool(solved),
        verified=verified,
        verify_failures=failures,
        time=st.wall_time_s,
        graph_states=st.nodes,
        iterations=st.iterations,
        law_evaluations=st.law_evaluations,
        nodes=st.nodes,
        nodes_before_settling=st.nodes - st.settle_steps,
        path_nodes=len(tr),
        settle_steps=st.settle_steps,
        rejections=tuple((c, int(n)) for c, n in st.rejections.items()),
        total_base_reaction_rad=reaction(ang, tr.dt),
        executed_attitude_drift_rad=max(drift) if drift else None,
        min_mu=st.min_mu,
        best_distance=st.best_distance,
        max_feature_drift_px=st.max_feature_drift,
        peak_joint_velocity_norm=float(np.linalg.norm(tr.joint_velocities, axis=1).max()),
        joint_rms_acceleration=sj["rms_acceleration"],
        joint_reversals=sj["reversals_per_channel"],
        feature_rms_acceleration=sf["rms_acceleration"],
        feature_reversals=sf["reversals_per_channel"],
        cameras=cameras,
        wall_time_s=st.wall_time_s,
        run_time_s=time.perf_counter() - t0,
        options=tuple(opts.to_dict().items()),
        profile=_profile(result, sc) if profile else None,
        **ident,
    )


def _profile(result, sc) -> dict[str, Any]:
    """The sampled profiles of a run, as plain lists (for figures)."""
    tr = result.trajectory
    system = sc.system()
    corners = [
        [o.corners_px.tolist() for o in system.observe(sc.robot.camera_poses(q))] for q in tr.q
    ]
    return {
        "time": tr.time.tolist(),
        "joint_velocities": tr.joint_velocities.tolist(),
        "feature_velocities": (tr.feature_velocities * result.feature_scale).tolist(),
        "mu": tr.mu.tolist(),
        "corners_px": corners,
        "settle_from": tr.settle_from,
        "desired": sc.desired_features.tolist(),
        "image": [[m.camera.width, m.camera.height] for m in sc.mounts],
        "cameras": [m.name for m in sc.mounts],
        "camera_slices": [[sl.start, sl.stop] for sl in system.camera_slices()],
        "feature_names": list(system.feature_names),
        "arm_joints": [a.tolist() for a in sc.robot.arm_joints],
        "outcome": f"{result.outcome.status}: {result.outcome.reason}",
    }
