"""Typed results of a planning run: outcome, trajectory, statistics."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pinocchio as pin

__all__ = [
    "Outcome",
    "PlanStats",
    "Trajectory",
    "PlanResult",
    "Violation",
    "STATUSES",
    "REJECTION_CAUSES",
    "start_only_result",
]

#: The one list of rejection causes (planner counters, summaries, campaign columns); ``drift``:
#: an extension whose cubic Hermite rotates the base more than ``max_edge_rotation``.
REJECTION_CAUSES = (
    "joint_limit",
    "singularity",
    "field_of_view",
    "numerical",
    "joint_rate",
    "no_parent",
    "collision",
    "drift",
)

Status = Literal["success", "unsettled", "failure", "interrupted"]
#: Every outcome status (docs/plan-file.md): ``success`` (goal radius reached and, with
#: settling, at rest), ``unsettled`` (goal radius reached but settling to rest did not finish:
#: the time budget, the step limit or a constraint stopped it), ``failure`` (the goal was not
#: reached: budget exhausted, invalid start or goal, constraint violated by the direct servo),
#: ``interrupted`` (asked to stop).
STATUSES: tuple[str, ...] = ("success", "unsettled", "failure", "interrupted")
_SETTLING_INTERRUPTED = "settling interrupted"


@dataclass(frozen=True)
class Progress:
    """Reported to the progress callback every ``progress_every`` iterations."""

    iterations: int
    nodes: int
    best_distance: float
    elapsed_s: float
    max_iterations: int


@dataclass(frozen=True)
class Outcome:
    """``status`` is one of :data:`STATUSES`; ``reason`` says why. Only ``success`` is a
    success: an ``unsettled`` plan reaches the goal radius but does not end at rest."""

    status: Status
    reason: str

    @property
    def success(self) -> bool:
        return self.status == "success"

    @classmethod
    def goal_reached(cls, iterations: int, settle_note: str = "") -> Outcome:
        """The outcome of a run whose tree reached the goal radius after ``iterations``.

        ``settle_note`` is why settling stopped early ("" when the path ends at rest or
        settling is off): then the status is ``unsettled``, or ``interrupted`` when the stop
        was asked for during settling."""
        reason = f"reached the goal radius after {iterations} iterations"
        if not settle_note:
            return cls("success", reason)
        status: Status = "interrupted" if settle_note == _SETTLING_INTERRUPTED else "unsettled"
        return cls(status, f"{reason}; {settle_note}")


@dataclass(frozen=True, eq=False)
class Violation:
    """The first sample that broke a constraint (direct servo): where the run stopped.

    Attributes:
        constraint: the violated constraint (``joint_limit``, ``field_of_view``, ``numerical``,
            ``singularity``).
        time: time of the sample [s] (on the trajectory's clock: the next row's time).
        q: (nq,) configuration of the sample (Pinocchio free-flyer form).
        features: (m,) features measured there [px, px^2] (NaN when they cannot be computed).
    """

    constraint: str
    time: float
    q: np.ndarray
    features: np.ndarray


@dataclass(frozen=True, eq=False)
class Trajectory:
    """The backtracked path, one row per sample, time-ordered (row 0: the start, at rest).

    Row ``i``'s velocity ``v`` is the one at the start of ``(t_{i-1}, t_i]``, computed at
    configuration ``q_{i-1}``; ``v_end`` the one at its end, computed at ``q_i`` with the same
    feature rate. Euler plans hold ``v`` over the interval (``v_end = v``,
    ``q_i = integrate(q_{i-1}, v_i dt)``); RK4 plans follow the continuous reactionless motion,
    the joint angles a cubic Hermite between the samples (docs/plan-file.md).

    Attributes:
        time: (N,) [s].
        q: (N, nq) configurations (Pinocchio free-flyer form).
        v: (N, nv) velocities: base twist ``[v; w]`` in the base frame [m/s, rad/s], joint rates.
        features: (N, m) features measured at each sample [px, px^2].
        feature_velocities: (N, m) planned feature rates of each sample [px/s, px^2/s].
        mu: (N,) singularity index at each sample [(kg m^2)^3].
        settle_from: index of the first settling sample (N when there is none).
        v_end: (N, nv) velocity at the end of each interval (row 0 zero); ``None``: ``v``.
    """

    time: np.ndarray
    q: np.ndarray
    v: np.ndarray
    features: np.ndarray
    feature_velocities: np.ndarray
    mu: np.ndarray
    settle_from: int
    v_end: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.time.shape[0])

    @property
    def dt(self) -> float:
        """Sample interval [s] (the extension step divided by the substeps)."""
        return float(self.time[1] - self.time[0]) if len(self) > 1 else 0.0

    @property
    def joint_positions(self) -> np.ndarray:
        return self.q[:, 7:]

    @property
    def joint_velocities(self) -> np.ndarray:
        return self.v[:, 6:]

    @property
    def joint_velocities_end(self) -> np.ndarray:
        """(N, n) joint rates at the end of each interval [rad/s] (row 0: zero)."""
        return self.joint_velocities if self.v_end is None else self.v_end[:, 6:]

    def base_rotations(self) -> np.ndarray:
        """(N, 3, 3) world-from-base rotations."""
        return np.array([pin.Quaternion(qi[3:7]).toRotationMatrix() for qi in self.q])

    def base_velocities_world(self) -> tuple[np.ndarray, np.ndarray]:
        """Base linear and angular velocity in world axes [m/s], [rad/s]: the twist of row i is
        expressed in the base frame of ``q_{i-1}`` (where it was computed)."""
        R = self.base_rotations()
        Rprev = np.concatenate([R[:1], R[:-1]])
        lin = np.einsum("nij,nj->ni", Rprev, self.v[:, :3])
        ang = np.einsum("nij,nj->ni", Rprev, self.v[:, 3:6])
        return lin, ang


@dataclass(frozen=True)
class PlanStats:
    """Per-run statistics.

    Attributes:
        iterations: loop count of Algorithm 1 (every iteration, accepted or not).
        nodes: nodes in the tree (root and settling nodes included).
        wall_time_s: planning wall time [s].
        rejections: rejected extensions by cause (joint_limit, singularity, field_of_view,
            numerical) and iterations without an admissible parent (no_parent).
        root_only: iterations in which the direction criterion left only the root.
        goal_iterations: goal-biased iterations.
        settle_steps: samples added by the settling phase (extensions; a refined path's
            replay may settle on a few more: the trajectory's ``settle_from`` has them).
        best_distance: smallest distance of a node to the goal [scaled px].
        max_feature_drift: largest |integrated - measured| features at a node [scaled px].
        min_mu: smallest singularity index on the returned path.
        law_evaluations: evaluations of the reactionless law (system evaluations: stages and
            end states of every extension tried, rejected ones included; the root excluded;
            the replays of the drift refinement included).
        refined_substeps: substeps per extension of the returned samples when the drift
            refinement (option ``drift_tolerance``) replaced the path; 0 when it did not (the
            samples then have the option ``substeps``).
        estimated_drift_rad: the estimated executed attitude drift of the returned path
            [rad] (:func:`reactionless.planner.refine.path_drift`); ``None`` when not estimated
            (Euler plans, a single sample, the direct servo).
    """

    iterations: int
    nodes: int
    wall_time_s: float
    rejections: dict[str, int]
    root_only: int
    goal_iterations: int
    settle_steps: int
    best_distance: float
    max_feature_drift: float
    min_mu: float
    law_evaluations: int = 0
    refined_substeps: int = 0
    estimated_drift_rad: float | None = None

    def to_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return asdict(self)


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Everything a run returns. Failure is a result, never an exception: on failure the
    trajectory leads to the best node reached. ``violation`` is the sample that stopped a
    direct servo on a constraint (``None`` otherwise)."""

    outcome: Outcome
    trajectory: Trajectory
    stats: PlanStats
    desired_features: np.ndarray
    feature_names: tuple[str, ...]
    feature_scale: np.ndarray
    seed: int | None
    tree: dict[str, np.ndarray] = field(repr=False)
    violation: Violation | None = None

    @property
    def success(self) -> bool:
        return self.outcome.success


def start_only_result(system, q_init, s_d, S, outcome: Outcome, t0: float, seed) -> PlanResult:
    """The result of a plan that stops at the start (a start that breaks a constraint): one
    sample at rest, no features, zero counters; ``t0`` the ``time.perf_counter()`` at start."""
    robot = system.robot
    q = np.asarray(q_init, dtype=float).reshape(1, -1)
    m = system.m
    traj = Trajectory(
        np.zeros(1),
        q,
        np.zeros((1, robot.nv)),
        np.full((1, m), np.nan),
        np.zeros((1, m)),
        np.zeros(1),
        1,
    )
    stats = PlanStats(
        0,
        0,
        time.perf_counter() - t0,
        dict.fromkeys(REJECTION_CAUSES, 0),
        0,
        0,
        0,
        math.inf,
        0.0,
        0.0,
    )
    return PlanResult(
        outcome, traj, stats, np.asarray(s_d, float), system.feature_names, S, seed, {}
    )
