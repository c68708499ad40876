"""Clearance of a plan's continuous motion (``reactionless verify``'s ``clearance`` checks).

The motion between the plan's samples is the one the robot executes (:mod:`reactionless.execute`):
the cubic Hermite of the joint angles (version-2 RK4 plans) or the held rates (Euler and
version-1 plans), the base following from momentum conservation. Each sample interval
``[t_{i-1}, t_i]`` is cut into ``K`` equal sub-intervals of ``delta = dt / K``; the executed
configuration is re-simulated at every sub-sample (a cubic restricted to a sub-interval is the
cubic Hermite of its end values and rates, so the refined grid is the same motion), and every
checked pair's distance is computed there (coal, :mod:`reactionless.robot.collision`).

No contact hides between two sub-samples: while the joint rates stay below ``r`` (their
largest absolute values on the sub-interval: the Hermite's rate is a quadratic in time, its
maximum is exact), a pair's distance changes at most at ``V = W r`` [m/s]
(:func:`reactionless.robot.collision.speed_coefficients`: the joint motion, the base
translation and rotation that zero momentum allows). So with the distances ``d_a``, ``d_b`` at
the ends of a sub-interval,

    d(t) >= max(d_a - V (t - t_a), d_b - V (t_b - t)) >= (d_a + d_b - V delta) / 2

for every ``t`` in it. The check's value is the smallest of these certified lower bounds over
every pair and sub-interval; it must be > 0 (no contact anywhere on the motion). ``K`` starts
at 8 and doubles (up to :data:`MAX_SUBSAMPLES`) while the bound is not positive though every
sampled distance is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reactionless.execute import simulate_execution
from reactionless.robot import FreeFloatingRobot
from reactionless.robot.collision import CollisionModel, speed_coefficients
from reactionless.robot.hermite import hermite_point

__all__ = ["MotionClearance", "motion_clearance", "MAX_SUBSAMPLES"]

#: Most sub-samples per sample interval the refinement tries.
MAX_SUBSAMPLES = 128
#: Sub-samples per interval to start with.
FIRST_SUBSAMPLES = 8


@dataclass(frozen=True)
class MotionClearance:
    """Clearance of a continuous motion.

    Attributes:
        certified: lower bound [m] of the smallest pair distance anywhere on the motion.
        sampled: smallest pair distance [m] at the sub-samples.
        time: time [s] of the sub-sample where ``sampled`` is reached.
        pair: names of the two geometries there.
        subsamples: ``K``, sub-samples per sample interval.
        max_speed: the largest distance-rate bound ``V`` [m/s] met.
    """

    certified: float
    sampled: float
    time: float
    pair: tuple[str, str]
    subsamples: int
    max_speed: float


def _rate_max(r0: np.ndarray, r1: np.ndarray, th0, th1, dt: float, a: float, b: float):
    """Largest ``|theta_dot_j|`` [rad/s] of the Hermite on ``tau`` in ``[a, b]`` (per joint)."""
    # theta_dot(tau) = c2 tau^2 + c1 tau + c0 (the derivative of hermite_point's cubic)
    d = (th0 - th1) / dt
    c2 = 6 * d + 3 * r0 + 3 * r1
    c1 = -6 * d - 4 * r0 - 2 * r1
    c0 = r0
    vals = [np.abs(c2 * t * t + c1 * t + c0) for t in (a, b)]
    with np.errstate(divide="ignore", invalid="ignore"):
        tv = np.where(c2 != 0, -c1 / (2 * c2), a)
    inside = (tv > a) & (tv < b)
    vals.append(np.where(inside, np.abs(c2 * tv * tv + c1 * tv + c0), 0.0))
    return np.max(vals, axis=0)


def motion_clearance(
    robot: FreeFloatingRobot,
    cm: CollisionModel,
    q0: np.ndarray,
    joint_positions: np.ndarray,
    joint_velocities: np.ndarray,
    dt: float,
    joint_velocities_end: np.ndarray | None = None,
) -> MotionClearance:
    """Certified clearance of the executed motion of a plan (module docstring).

    ``q0`` the start configuration; ``joint_positions`` (N, n) [rad] the samples;
    ``joint_velocities`` (N, n) the rate at the start of each interval (row ``i`` for
    ``(t_{i-1}, t_i]``); ``joint_velocities_end`` (N, n) the rate at its end for cubic-Hermite
    plans (``None``: held rates); ``dt`` [s] the sample interval."""
    W = speed_coefficients(cm)
    K = FIRST_SUBSAMPLES
    while True:
        out = _at(robot, cm, W, q0, joint_positions, joint_velocities, dt, joint_velocities_end, K)
        if out.certified > 0 or out.sampled <= 0 or K >= MAX_SUBSAMPLES:
            return out
        K *= 2


def _at(robot, cm, W, q0, P, V0, dt, V1, K) -> MotionClearance:
    N = P.shape[0]
    hermite = V1 is not None
    h = dt / K
    taus = np.arange(K + 1) / K
    if hermite:
        pos = [P[0]]
        r_start = [V0[0]]
        r_end = [V0[0]]
        for i in range(1, N):
            m0, m1 = dt * V0[i], dt * V1[i]
            pts = [hermite_point(P[i - 1], P[i], m0, m1, dt, t) for t in taus]
            for k in range(1, K + 1):
                pos.append(pts[k][0])
                r_start.append(pts[k - 1][1])
                r_end.append(pts[k][1])
        ex = simulate_execution(robot, q0, np.array(r_start), h, 1, np.array(pos), np.array(r_end))
    else:
        held = np.repeat(V0[1:], K, axis=0)
        ex = simulate_execution(robot, q0, np.vstack([V0[:1], held]), h, 1)
    D = np.array([cm.distances(q) for q in ex.q])  # (N K - K + 1, n_pairs)
    best_c, best_s, vmax = np.inf, np.inf, 0.0
    for i in range(1, N):
        for k in range(K):
            s = (i - 1) * K + k
            if hermite:
                r = _rate_max(V0[i], V1[i], P[i - 1], P[i], dt, taus[k], taus[k + 1])
            else:
                r = np.abs(V0[i])
            speed = W @ r
            c = float(np.min((D[s] + D[s + 1] - speed * h) / 2))
            vmax = max(vmax, float(speed.max()))
            best_c = min(best_c, c)
    flat = int(np.argmin(D.min(axis=1))) if D.size else 0
    if D.size:
        best_s = float(D[flat].min())
        a, b = cm.pairs[int(np.argmin(D[flat]))]
        pair = (cm.names[a], cm.names[b])
    else:
        pair = ("", "")
    if N == 1 and D.size:
        best_c = best_s
    return MotionClearance(best_c, best_s, flat * h, pair, K, vmax)


def clearance_checks(plan, robot: FreeFloatingRobot, mounts, Q: np.ndarray) -> list:
    """``verify``'s two clearance checks of a plan file (:class:`reactionless.verify.Check`):

    - ``clearance``: the smallest pair distance at the plan's samples, recomputed from the
      stored URDF's collision geometry and the targets, against ``planner.min_clearance``
      (what the planner enforced at every node); the stored ``min_clearance_m`` is compared
      in the detail (``not stored`` in files written before it existed);
    - ``clearance_motion``: the certified lower bound of the clearance along the continuous
      executed motion (module docstring), which must be > 0.

    Neither is checked (they pass, saying why) when the plan's URDF has no ``<collision>``
    element or the plan was made with ``collision_check = false``."""
    from reactionless.planner.constraints import collision_model
    from reactionless.planner.options import PlannerOptions
    from reactionless.verify import Check

    opts = plan.meta["planner"]
    margin = float(opts.get("min_clearance", PlannerOptions.min_clearance))
    checked = PlannerOptions(collision_check=bool(opts.get("collision_check", True)))
    cm = collision_model(robot, mounts, checked)
    if cm is None or cm.n_pairs == 0:
        why = (
            "collision_check = false in the plan"
            if not checked.collision_check
            else "no collision geometry in the plan's URDF"
        )
        return [
            Check(name, float("nan"), thr, "m", True, f"not checked: {why}")
            for name, thr in (("clearance", margin), ("clearance_motion", 0.0))
        ]
    d = np.array([cm.min_distance(q) for q in Q])
    k = int(np.argmin(d))
    stored = plan.meta.get("min_clearance_m", "not stored")
    if stored is None or isinstance(stored, str):
        stored_s = stored or "none (not checked when planned)"
    else:
        stored_s = f"{stored:.6g} m"
    a = plan.arrays
    mc = motion_clearance(
        robot,
        cm,
        Q[0],
        a["joint_positions"],
        a["joint_velocities"],
        float(plan.meta["dt"]),
        plan.joint_velocities_end() if plan.interpolation == "cubic_hermite" else None,
    )
    return [
        Check(
            "clearance",
            float(d[k]),
            margin,
            "m",
            bool(np.isfinite(d[k]) and d[k] >= margin),
            f"min distance between checked geometries at the samples (sample {k}); must be >= "
            f"planner.min_clearance; stored min_clearance_m: {stored_s}",
        ),
        Check(
            "clearance_motion",
            mc.certified,
            0.0,
            "m",
            bool(np.isfinite(mc.certified) and mc.certified > 0.0),
            f"certified lower bound along the executed motion ({mc.subsamples} sub-samples per "
            f"interval, distance rate <= {mc.max_speed:.3g} m/s); sampled min {mc.sampled:.4g} m "
            f"at t = {mc.time:.3f} s ({mc.pair[0]}, {mc.pair[1]}); must be > 0",
        ),
    ]
