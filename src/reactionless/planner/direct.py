"""Direct reactionless visual servoing, no planning (the paper's reference [9]): the baseline.

Closed loop ``s_dot = -lambda (s - s_d)`` through the same reactionless law (eq. 7), integrated
with the same ``dt`` (and substeps), from the start until one of:

- convergence: the scaled feature error is below ``settle_error`` and every arm's joint-rate
  norm below ``settle_joint_velocity`` (success);
- a constraint violation (joint limit, field of view, singularity, numerical): failure, the
  reason names the constraint and the time, and the result's ``violation`` holds the sample
  that broke it (configuration, features, constraint, time);
- the simulated time limit ``servo_time_limit`` [s]: failure.

It returns the same :class:`PlanResult` as the planner (the "tree" is the path), so plan files,
``verify`` and figures work unchanged.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from reactionless.errors import ConfigurationError, OptionsError, ReactionlessError
from reactionless.planner.constraints import Constraints
from reactionless.planner.extension import integrate_step
from reactionless.planner.options import PlannerOptions
from reactionless.planner.result import (
    REJECTION_CAUSES,
    Outcome,
    PlanResult,
    PlanStats,
    Trajectory,
    Violation,
)
from reactionless.servo import EyeInHandSystem, SystemState
from reactionless.vision import feature_scale

__all__ = ["DirectServo"]


class DirectServo:
    """Closed-loop reactionless visual servoing from ``q_init`` to ``s_d`` (no planning)."""

    def __init__(
        self,
        system: EyeInHandSystem,
        options: PlannerOptions | None = None,
        time_limit: float = 60.0,
    ):
        self.system = system
        self.options = options or PlannerOptions()
        if not (time_limit > 0 and math.isfinite(time_limit)):
            raise OptionsError(f"time_limit: expected a finite number > 0 [s], got {time_limit}")
        self.time_limit = float(time_limit)
        self.constraints = Constraints(system, self.options)

    def run(
        self, q_init: np.ndarray, s_d: np.ndarray, should_stop: Callable[[], bool] | None = None
    ) -> PlanResult:
        """Servo until convergence, a violation, the time limit or ``should_stop()``."""
        t0 = time.perf_counter()
        o = self.options
        sys_ = self.system
        s_d = np.asarray(s_d, dtype=float)
        S = feature_scale(s_d, sys_.specs)
        arms = sys_.robot.arm_joints
        rej = dict.fromkeys(REJECTION_CAUSES, 0)
        try:
            st = sys_.evaluate(np.asarray(q_init, dtype=float))
        except ReactionlessError as exc:
            raise ConfigurationError(f"invalid start: {exc}") from exc
        qs, vs, ves, sdots, mus, feats = (
            [st.robot.q.copy()],
            [np.zeros(sys_.robot.nv)],
            [np.zeros(sys_.robot.nv)],
            [np.zeros(sys_.m)],
            [st.mu],
            [st.features],
        )
        cause0 = self.constraints.check(st)
        steps = int(round(self.time_limit / o.dt))
        outcome = None
        violation = None
        k = 0
        law_evals = 0
        if cause0:
            outcome = Outcome("failure", f"invalid start: {self.constraints.describe(st, cause0)}")
        while outcome is None:
            err = S * (st.features - s_d)
            td = vs[-1][6:]
            if (
                k > 0
                and np.linalg.norm(err) < o.settle_error
                and all(np.linalg.norm(td[a]) < o.settle_joint_velocity for a in arms)
            ):
                outcome = Outcome("success", f"converged at t = {k * o.dt:.2f} s")
                break
            if k >= steps:
                outcome = Outcome("failure", f"did not converge within {self.time_limit:g} s")
                break
            if should_stop is not None and should_stop():
                outcome = Outcome("interrupted", f"interrupted at t = {k * o.dt:.2f} s")
                break
            sdot = -o.gain * (st.features - s_d)
            step = integrate_step(
                sys_,
                self.constraints,
                st.robot.q,
                st.law.J_r,
                st.B_r,
                sdot,
                o.dt,
                o.substeps,
                st.features,
                integrator=o.integrator,
            )
            law_evals += step.evaluations
            if not step.ok:
                violation = self._violation(st, sdot, len(qs))
                rej[step.cause] += 1
                label = step.cause.replace("_", " ")
                outcome = Outcome(
                    "failure", f"{label} constraint violated at t = {(k + 1) * o.dt:.2f} s"
                )
                break
            for row in step.rows:
                qs.append(np.array(row.q))
                vs.append(row.v)
                ves.append(row.v_end)
                sdots.append(sdot)
                mus.append(row.state.mu)
                feats.append(row.state.features)
            st = step.end.state
            k += 1
        q = np.array(qs)
        N = len(q)
        traj = Trajectory(
            time=np.arange(N) * (o.dt / o.substeps),
            q=q,
            v=np.array(vs),
            features=np.array(feats),
            feature_velocities=np.array(sdots),
            mu=np.array(mus),
            settle_from=N,
            v_end=np.array(ves),
        )
        d = np.linalg.norm((traj.features - s_d) * S, axis=1)
        stats = PlanStats(
            iterations=k,
            nodes=N,
            wall_time_s=time.perf_counter() - t0,
            rejections=rej,
            root_only=0,
            goal_iterations=0,
            settle_steps=0,
            best_distance=float(d.min()),
            max_feature_drift=0.0,
            min_mu=float(traj.mu.min()),
            law_evaluations=law_evals,
        )
        tree = {
            "tree_parent": np.arange(N) - 1,
            "tree_features": traj.features * S,
            "tree_feature_velocities": traj.feature_velocities * S,
            "tree_q": q,
            "tree_mu": traj.mu,
        }
        return PlanResult(
            outcome, traj, stats, s_d.copy(), sys_.feature_names, S, None, tree, violation
        )

    def _violation(self, st: SystemState, sdot: np.ndarray, row: int) -> Violation:
        """The sample that broke a constraint in the step from ``st`` (the trajectory's row
        ``row - 1``): the step is replayed one substep at a time (the same operations as
        :func:`integrate_step`, so the same numbers) up to the substep that fails."""
        o = self.options
        sys_ = self.system
        h = o.dt / o.substeps
        for j in range(o.substeps):
            step = integrate_step(
                sys_, self.constraints, st.robot.q, st.law.J_r, st.B_r, sdot, h, 1
            )
            if not step.ok:
                q = sys_.robot.integrate(st.robot.q, st.velocity(sdot), h)
                try:
                    features = sys_.features(q)
                except ReactionlessError:
                    features = np.full(sys_.m, np.nan)
                return Violation(step.cause, (row + j) * h, np.array(q), np.array(features))
            st = step.end.state
        raise AssertionError("the replayed step holds every constraint")  # pragma: no cover
