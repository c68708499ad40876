"""The ``execute`` kind of run: a plan flown in MuJoCo under model errors (Monte Carlo).

An experiment with ``kind = "execute"`` and a ``flight`` table plans its scenario once per
``flight.plan_seed`` (with the scenario's planner options, no wall-clock budget; cached per
worker thread) and flies that plan once per seed: the run's ``seed`` draws the model errors
(``execution/perturb.py``) and seeds the pixel noise, so the campaign is a seeded,
deterministic Monte Carlo over the true world. ``flight`` keys (docs/campaigns.md):

- any :class:`~reactionless.execution.ExecutionOptions` field but ``seed`` (``noise``,
  ``closed_loop``, ``rate``, ``camera_rate``, ``gain``, ...);
- the model errors of :class:`~reactionless.execution.perturb.ModelErrors`: ``mass``,
  ``inertia``, ``com``, ``intrinsics`` (relative half-ranges), ``base_rate`` [rad/s];
- ``plan_seed``: the planner's seed (default 0).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import fields, replace
from typing import Any

from reactionless.campaign.checks import _is_int, _known, _tname
from reactionless.campaign.row import CameraFigures, RunRow

__all__ = ["flight_keys", "flight_table", "fly_row"]

_ERROR_KEYS = ("mass", "inertia", "com", "intrinsics", "base_rate")
_local = threading.local()


def _option_keys() -> tuple[str, ...]:
    from reactionless.execution.run import ExecutionOptions

    return tuple(f.name for f in fields(ExecutionOptions) if f.name != "seed")


def flight_keys() -> tuple[str, ...]:
    """Every key of a ``flight`` table."""
    return (*_option_keys(), *_ERROR_KEYS, "plan_seed")


def flight_table(table: Any, pfail) -> tuple[tuple[str, Any], ...]:
    """The validated ``flight`` table as sorted ``(key, value)`` pairs (every key, defaults
    filled), or a :class:`CampaignError` from ``pfail(key, message)``."""
    from reactionless.errors import ReactionlessError
    from reactionless.execution.perturb import ModelErrors
    from reactionless.execution.run import ExecutionOptions

    if not isinstance(table, dict):
        raise pfail("flight", f"expected a table, got {_tname(table)}")
    _known(table, "flight", flight_keys(), pfail)
    plan_seed = table.get("plan_seed", 0)
    if not _is_int(plan_seed) or plan_seed < 0:
        raise pfail("flight.plan_seed", f"expected an integer >= 0, got {plan_seed!r}")
    opts = {k: v for k, v in table.items() if k in _option_keys()}
    errs = {k: v for k, v in table.items() if k in _ERROR_KEYS}
    try:
        o = ExecutionOptions(**opts)
        e = ModelErrors(**errs)
    except (ReactionlessError, TypeError, ValueError) as exc:
        raise pfail("flight", " ".join(str(exc).split())) from exc
    if (any(getattr(e, k) for k in _ERROR_KEYS)) and o.engine != "mujoco":
        raise pfail("flight.engine", "model errors need the mujoco engine")
    out = {f.name: getattr(o, f.name) for f in fields(o) if f.name != "seed"}
    out |= {k: getattr(e, k) for k in _ERROR_KEYS} | {"plan_seed": int(plan_seed)}
    return tuple(sorted(out.items()))


def _plan(sc, opts, plan_seed: int):
    """The plan file (in memory) of ``sc`` with ``opts`` and ``plan_seed``, cached per thread."""
    from reactionless.planfile import PlanFile
    from reactionless.planner import ImageSpaceRRT

    cache = getattr(_local, "plans", None)
    if cache is None:
        cache = _local.plans = {}
    key = (id(sc), repr(sorted(opts.to_dict().items())), plan_seed)
    if key not in cache:
        o = replace(opts, time_limit=math.inf)  # the iterations decide, not a loaded machine
        res = ImageSpaceRRT(sc.system(), o).plan(sc.q_init, sc.desired_features, seed=plan_seed)
        if len(cache) >= 4:
            cache.clear()
        cache[key] = (res, PlanFile.from_result(res, sc.robot, sc.mounts, o, sc.data))
    return cache[key]


def fly_row(sc, opts, seed: int, flight: dict[str, Any], key: str, ident: dict, t0: float):
    """Plan (cached), fly with the model errors of ``seed`` and return the run's row."""
    from reactionless.execution import ExecutionOptions, execute_plan
    from reactionless.execution.perturb import ModelErrors

    res, plan = _plan(sc, opts, int(flight.get("plan_seed", 0)))
    if res.outcome.status != "success":
        return RunRow(
            run_key=key,
            status="failure",
            reason=f"plan (seed {flight.get('plan_seed', 0)}) failed: {res.outcome.reason}",
            solved=False,
            run_time_s=time.perf_counter() - t0,
            options=tuple(opts.to_dict().items()),
            **ident,
        )
    eo = ExecutionOptions(**{k: v for k, v in flight.items() if k in _option_keys()}, seed=seed)
    me = ModelErrors(**{k: v for k, v in flight.items() if k in _ERROR_KEYS}, seed=seed)
    t_fly = time.perf_counter()
    s = execute_plan(plan, eo, errors=me).summary()
    cams = tuple(
        CameraFigures(name, flight_final_error_px=float(err))
        for name, err in s["final_error_px"].items()
    )
    return RunRow(
        run_key=key,
        status=s["status"],
        reason="; ".join(s["reasons"]),
        solved=s["status"] == "success",
        time=time.perf_counter() - t_fly,
        path_nodes=plan.n_samples,
        flight_drift_max_rad=s["attitude_drift_max_rad"],
        flight_drift_final_rad=s["attitude_drift_final_rad"],
        flight_peak_torque_ratio=s["peak_torque_ratio"],
        flight_tracking_error_rad=s["tracking_error_max_rad"],
        flight_occluded_samples=s["occluded_samples"],
        cameras=cams,
        run_time_s=time.perf_counter() - t0,
        options=tuple(opts.to_dict().items()),
        **ident,
    )
