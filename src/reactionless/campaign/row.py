"""The one typed row of a run (:class:`RunRow`) and the one set of column names.

A row is what a worker returns and what a results file holds, one line per run. Per-camera
figures are named by the camera's name (``final_feature_error_px_cam1``); the arm figures are
those of the arm carrying the camera (one arm per camera: ``FreeFloatingRobot.arm_joints``), so
any number of arms and cameras fits. ``docs/campaigns.md`` gives the units of every column.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

from reactionless.planner import REJECTION_CAUSES

__all__ = ["CameraFigures", "RunRow", "columns", "CAMERA_COLUMNS", "TIMING_COLUMNS"]

#: columns that measure time or place (they differ between otherwise identical runs)
TIMING_COLUMNS = ("time", "wall_time_s", "run_time_s", "worker")


@dataclass(frozen=True)
class CameraFigures:
    """The figures of one camera and of the arm that carries it.

    Attributes:
        name: the camera's name (the column suffix).
        feature_error_px_at_radius: feature error when the goal radius is reached, the last
            sample before settling [scaled px] (Table II's "final error" as the paper plans it).
        final_feature_error_px: feature error at the last sample, after settling [scaled px].
        executed_final_feature_error_px: the same after re-simulating the held joint rates
            (``reactionless.execute``) [scaled px]; None without verification.
        joint_velocity_norm_at_radius: joint-rate norm of the arm when the radius is reached
            [rad/s].
        final_joint_velocity_norm: joint-rate norm of the arm at the last sample [rad/s].
        flight_final_error_px: ``execute`` runs: the final image error measured from the
            flight's last image [scaled px].
    """

    name: str
    feature_error_px_at_radius: float | None = None
    final_feature_error_px: float | None = None
    executed_final_feature_error_px: float | None = None
    joint_velocity_norm_at_radius: float | None = None
    final_joint_velocity_norm: float | None = None
    flight_final_error_px: float | None = None


#: per-camera columns: ``<figure>_<camera name>``, one of each per camera
CAMERA_COLUMNS = tuple(f.name for f in fields(CameraFigures) if f.name != "name")


@dataclass(frozen=True)
class RunRow:
    """One run's row. Failure is a result: a failed run has figures; a run that raised has
    ``status = "error"``, the exception in ``reason`` and None figures (empty cells).

    The first fields name the run; ``time``, ``solved``, ``graph_states`` follow OMPL's benchmark
    log. The ``flight_`` figures are those of ``execute`` runs (a plan flown in MuJoCo:
    ``campaign/flight.py``). ``options`` are every planner option of the run (``opt_<name>``
    columns); ``profile``
    (not a column) holds the sampled velocity profiles when the run was asked for them.
    ``law_evaluations``: the planner's count (``PlanStats.law_evaluations``, load-independent).
    """

    run_key: str
    experiment: str
    kind: str
    scenario: str
    features: int
    seed: int
    status: str
    reason: str
    solved: bool
    verified: bool | None = None
    verify_failures: str = ""
    time: float | None = None
    graph_states: int | None = None
    iterations: int | None = None
    law_evaluations: int | None = None
    nodes: int | None = None
    nodes_before_settling: int | None = None
    path_nodes: int | None = None
    settle_steps: int | None = None
    rejections: tuple[tuple[str, int], ...] = ()
    total_base_reaction_rad: float | None = None
    executed_attitude_drift_rad: float | None = None
    min_mu: float | None = None
    best_distance: float | None = None
    max_feature_drift_px: float | None = None
    peak_joint_velocity_norm: float | None = None
    joint_rms_acceleration: float | None = None
    joint_reversals: float | None = None
    feature_rms_acceleration: float | None = None
    feature_reversals: float | None = None
    flight_drift_max_rad: float | None = None
    flight_drift_final_rad: float | None = None
    flight_peak_torque_ratio: float | None = None
    flight_tracking_error_rad: float | None = None
    flight_occluded_samples: int | None = None
    cameras: tuple[CameraFigures, ...] = ()
    wall_time_s: float | None = None
    run_time_s: float | None = None
    worker: str = ""
    options: tuple[tuple[str, Any], ...] = ()
    profile: dict[str, Any] | None = field(default=None, compare=False, repr=False)

    # -- access -----------------------------------------------------------------------------
    def camera(self, name: str) -> CameraFigures:
        """The figures of camera ``name`` (all None when the run has no such camera)."""
        for c in self.cameras:
            if c.name == name:
                return c
        return CameraFigures(name)

    def per_camera(self, figure: str) -> dict[str, float | None]:
        """``{camera name: value}`` of one :data:`CAMERA_COLUMNS` figure."""
        return {c.name: getattr(c, figure) for c in self.cameras}

    def rejection(self, cause: str) -> int:
        return dict(self.rejections).get(cause, 0)

    @property
    def option_dict(self) -> dict[str, Any]:
        return dict(self.options)

    # -- the record (one results-file line) -----------------------------------------------------
    def to_record(self, cameras: Sequence[str] | None = None) -> dict[str, Any]:
        """``{column: value}`` in :func:`columns` order (None for a missing figure)."""
        names = [c.name for c in self.cameras] if cameras is None else list(cameras)
        rec: dict[str, Any] = {}
        opts = dict(self.options)
        for col in columns(names, opts or None):
            rec[col] = self._value(col, opts)
        return rec

    def _value(self, col: str, opts: dict[str, Any]) -> Any:
        if col.startswith("rejections_"):
            return self.rejection(col[len("rejections_") :]) if self.rejections else None
        if col.startswith("opt_"):
            return opts.get(col[4:])
        if col in _SCALARS:
            return getattr(self, col)
        fig, cam = _split_camera(col)
        return getattr(self.camera(cam), fig)

    @classmethod
    def from_record(cls, rec: Mapping[str, Any]) -> RunRow:
        """The row of a record: typed values, or the strings of a CSV line (empty: None)."""
        kw: dict[str, Any] = {}
        for name, conv in _SCALARS.items():
            if name in rec:
                kw[name] = conv(rec[name])
        for k in ("run_key", "experiment", "kind", "scenario", "status", "reason", "worker"):
            kw[k] = "" if kw.get(k) is None else kw[k]
        kw["kind"] = kw["kind"] or "rrt"
        kw["solved"] = bool(kw.get("solved"))
        kw["verify_failures"] = kw.get("verify_failures") or ""
        rej = [(c, _int(rec.get(f"rejections_{c}"))) for c in REJECTION_CAUSES]
        kw["rejections"] = tuple((c, n) for c, n in rej if n is not None)
        cams: dict[str, dict[str, Any]] = {}
        for col, v in rec.items():
            if col in _SCALARS or col.startswith(("rejections_", "opt_")):
                continue
            split = _split_camera(col, strict=False)
            if split is not None:
                cams.setdefault(split[1], {})[split[0]] = _float(v)
        kw["cameras"] = tuple(CameraFigures(n, **f) for n, f in cams.items())
        opts = [(col[4:], _option(v)) for col, v in rec.items() if col.startswith("opt_")]
        # an option whose value is None (e.g. joint_velocity_limit: the URDF's) keeps its column
        kw["options"] = tuple(o for o in opts if o[1] is not None or o[0] in _NONE_OPTIONS)
        return cls(**kw)


def columns(
    cameras: Iterable[str] = ("cam1", "cam2"), options: Mapping[str, Any] | None = None
) -> list[str]:
    """The results file's columns, in order, for these camera names (``options``: the planner
    options to give ``opt_`` columns; default: every :class:`PlannerOptions` field)."""
    if options is None:
        from reactionless.planner import PlannerOptions

        option_names = [f.name for f in fields(PlannerOptions)]
    else:
        option_names = list(options)
    cams = list(cameras)
    head = [f.name for f in fields(RunRow)]
    out: list[str] = []
    for name in head:
        if name == "rejections":
            out += [f"rejections_{c}" for c in REJECTION_CAUSES]
        elif name == "cameras":
            out += [f"{fig}_{cam}" for fig in CAMERA_COLUMNS for cam in cams]
        elif name == "options":
            out += [f"opt_{o}" for o in option_names]
        elif name != "profile":
            out.append(name)
    return out


# -- parsing cells ----------------------------------------------------------------------------
def _empty(v: Any) -> bool:
    return v is None or (isinstance(v, str) and v.strip() == "")


def _str(v: Any) -> str | None:
    return None if v is None else str(v)


def _int(v: Any) -> int | None:
    if _empty(v):
        return None
    if isinstance(v, bool):
        return int(v)
    try:
        return int(v)
    except (TypeError, ValueError):
        f = float(v)
        return int(f) if math.isfinite(f) else None


def _float(v: Any) -> float | None:
    return None if _empty(v) else float(v)


def _bool(v: Any) -> bool | None:
    if _empty(v):
        return None
    if isinstance(v, str):
        return v.strip().lower() == "true"
    return bool(v)


#: planner options whose value may be None (the CSV's empty cell reads back as None)
_NONE_OPTIONS = ("joint_velocity_limit",)


def _option(v: Any) -> Any:
    """An option value read back from a CSV cell (numbers, booleans, else the string)."""
    if not isinstance(v, str):
        return v
    s = v.strip()
    if not s:
        return None
    if s in ("True", "False"):
        return s == "True"
    for conv in (int, float):
        try:
            return conv(s)
        except ValueError:
            pass
    return s


_CONVERTERS = {"str": _str, "int": _int, "float": _float, "bool": _bool}
_SCALARS = {
    f.name: _CONVERTERS[str(f.type).split(" ")[0].split("|")[0].strip()]
    for f in fields(RunRow)
    if f.name not in ("rejections", "cameras", "options", "profile")
}


def _split_camera(col: str, strict: bool = True) -> Any:
    for fig in CAMERA_COLUMNS:
        if col.startswith(fig + "_"):
            return fig, col[len(fig) + 1 :]
    if strict:
        raise KeyError(f"not a column: {col!r}")
    return None
