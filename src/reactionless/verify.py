"""Independent re-check of a plan from its file alone (``reactionless verify``).

Nothing the planner computed is trusted: the robot is rebuilt from the stored URDF, momentum and
base rotation are recomputed with Pinocchio at every sample, the targets are re-projected
through the camera poses, the singularity index is recomputed from each configuration and held
to the plan's bound, and consecutive samples are re-integrated from their velocities
(held-rate plans: ``q[i] = integrate(q[i-1], v[i] dt)``; cubic-Hermite plans: the documented
RK4 step of the reactionless law from ``q[i-1]`` with the stored feature rate, and the stored
end rates against the law at ``q[i]``).

The executed motion is re-simulated from the file's own representation between samples
(:mod:`reactionless.execute`): held rates for version-1 and Euler plans (limit
``executed_attitude_drift``, 1e-4 rad), the cubic Hermite in the joint angles for version-2
RK4 plans (limit ``executed_attitude_drift_hermite``, 1e-9 rad), the base from momentum
conservation in both. A plan whose outcome is not ``success`` does not pass, whatever its
samples.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from reactionless.errors import PlanFileError, ReactionlessError
from reactionless.execute import simulate_execution
from reactionless.metrics import per_arm_norms, per_camera_errors, total_base_reaction
from reactionless.planfile import PlanFile
from reactionless.planner.constraints import collision_model, joint_rate_limits
from reactionless.planner.extension import law_step
from reactionless.planner.options import PlannerOptions
from reactionless.planner.steering import clearance_velocity, faded_climb, view_velocity
from reactionless.servo import EyeInHandSystem, reactionless_velocity
from reactionless.verify_clearance import clearance_checks
from reactionless.vision import feature_scale

__all__ = ["Check", "Verdict", "verify_plan", "THRESHOLDS"]

#: Default thresholds of the checks (units in the check names).
THRESHOLDS = {
    "momentum": 1e-9,  # [kg m/s, kg m^2/s]
    "base_angular_velocity": 1e-10,  # [rad/s], recomputed from momentum
    "base_velocity_consistency": 1e-9,  # stored vs recomputed base twist [m/s, rad/s]
    "total_base_reaction": 1e-10,  # [rad]
    "attitude_drift": 1e-10,  # [rad]
    "feature_reprojection": 1e-6,  # [px, px^2 scaled]
    "integration_consistency": 1e-9,  # [m, rad]
    "final_error": 1.0,  # [px] per camera
    "final_joint_velocity": 1e-3,  # [rad/s] per arm
    "time_consistency": 1e-12,  # [s]
    "executed_attitude_drift": 1e-4,  # [rad] when the robot executes the held joint rates
    "executed_attitude_drift_hermite": 1e-9,  # [rad] executing a version-2 cubic-Hermite plan
    "executed_final_error": 1.0,  # [px] per camera, same
    "mu_consistency": 1e-6,  # |stored - recomputed mu| / max(recomputed mu, mu_min, 1e-300)
}
#: Magnus substeps per sample interval of the execution re-simulation (converged: see tests).
EXECUTION_SUBSTEPS = 2
#: Same for the cubic-Hermite representation of version-2 RK4 plans (finer: 1e-9 rad limit).
EXECUTION_SUBSTEPS_HERMITE = 8


@dataclass(frozen=True)
class Check:
    """One verified property: ``value`` must be ``<= threshold`` (``<`` for the final errors,
    ``>=`` for ``singularity``: the smallest recomputed ``mu`` against ``planner.mu_min``)."""

    name: str
    value: float
    threshold: float
    unit: str
    passed: bool
    detail: str = ""


@dataclass(frozen=True)
class Verdict:
    """All checks of a plan; ``passed`` only when every check holds."""

    path: str
    status: str
    checks: tuple[Check, ...]

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def to_dict(self) -> dict:
        return {
            "plan_file": self.path,
            "status": self.status,
            "passed": self.passed,
            "checks": [c.__dict__ for c in self.checks],
        }


def verify_plan(
    plan: PlanFile, thresholds: dict[str, float] | None = None, execution: bool = True
) -> Verdict:
    """Re-check every property of a plan file (see :func:`_verify`); numeric warnings on absurd
    but finite files are silenced, the checks report them."""
    with np.errstate(all="ignore"):
        return _verify(plan, thresholds, execution)


def _verify(
    plan: PlanFile, thresholds: dict[str, float] | None = None, execution: bool = True
) -> Verdict:
    """Re-check every property of a plan file; see :data:`THRESHOLDS`.

    With ``execution``, also re-simulate the motion the robot executes (joint rates held over
    each interval, the base following momentum conservation continuously) and check its
    attitude drift and final feature error (:mod:`reactionless.execute`)."""
    th = dict(THRESHOLDS) | (thresholds or {})
    system = plan.system()
    robot, mounts, specs = system.robot, system.mounts, list(system.specs)
    Q = plan.configurations()
    V = plan.velocities_local()
    a = plan.arrays
    dt = float(plan.meta["dt"])
    N = plan.n_samples
    arms = [np.asarray(x) for x in plan.meta.get("arm_joints", [])] or list(robot.arm_joints)

    mom = 0.0
    w_rec = np.zeros((N, 3))
    twist_err = 0.0
    integ = 0.0
    hermite = plan.interpolation == "cubic_hermite"
    feats = system.features_along(Q)  # orientations continuous along the motion
    for i in range(1, N):
        st = robot.evaluate(Q[i - 1])
        h = robot.centroidal_momentum(Q[i - 1], V[i])
        mom = max(mom, float(np.abs(h).max()))
        tb = st.base_twist(V[i, 6:])
        twist_err = max(twist_err, float(np.abs(tb - V[i, :6]).max()))
        w_rec[i] = st.base_rotation @ tb[3:]
        if not hermite:
            q_next = pin.integrate(robot.model, Q[i - 1], V[i] * dt)
            integ = max(integ, float(np.abs(pin.difference(robot.model, Q[i], q_next)).max()))
    R0 = pin.Quaternion(Q[0, 3:7]).toRotationMatrix()
    drift = max(
        float(np.linalg.norm(pin.log3(R0.T @ pin.Quaternion(qi[3:7]).toRotationMatrix())))
        for qi in Q
    )
    mu = np.array([_mu(system, qi, f) for qi, f in zip(Q, feats, strict=True)])
    mu_min = float(plan.meta["planner"].get("mu_min", 0.0))
    worst = int(np.argmin(np.where(np.isfinite(mu), mu, -np.inf)))
    s_d = a["desired_features"]
    scale = feature_scale(s_d, specs)
    if hermite:
        integ = _law_consistency(system, plan, Q, feats, dt, scale)
    slices = system.camera_slices()
    reproj = float(np.abs((feats - a["features"]) * scale).max())
    theta = a["joint_positions"]
    lim_ok = bool(np.all(theta >= robot.lower) and np.all(theta <= robot.upper))
    worst_lim = float(max(np.max(robot.lower - theta), np.max(theta - robot.upper)))
    rate_check = None
    if int(plan.meta["version"]) >= 2:  # version-1 files predate the rate limits
        try:
            lim = joint_rate_limits(
                robot.velocity_limit, plan.meta["planner"].get("joint_velocity_limit")
            )
        except (ReactionlessError, TypeError, ValueError) as exc:
            raise PlanFileError(f"{plan.path}: meta.planner.joint_velocity_limit: {exc}") from exc
        rates = np.abs(np.vstack([a["joint_velocities"], plan.joint_velocities_end()]))
        excess = float((rates - lim).max())
        rate_check = Check(
            "joint_rate",
            excess,
            0.0,
            "rad/s",
            excess <= 0.0,
            "max excess of |joint rate| (interval ends) over the rate limits (<= 0 holds)",
        )
    fov_bad = 0
    for qi in Q:
        obs = system.observe(robot.camera_poses(qi))
        fov_bad += sum(not o.visible for o in obs)
    final_err = per_camera_errors(feats[-1], s_d, scale, slices)
    final_vel = per_arm_norms(a["joint_velocities"][-1], arms)
    tbr = total_base_reaction(w_rec, dt)
    tcons = float(np.abs(a["time"] - np.arange(N) * dt).max())

    def c(name, value, unit, detail="", strict=False):
        t = th[name]
        ok = bool(np.isfinite(value) and (value < t if strict else value <= t))
        return Check(name, float(value), t, unit, ok, detail)

    checks = [
        c("momentum", mom, "kg m/s | kg m^2/s", "max |total momentum| at (q[i-1], v[i])"),
        c(
            "base_angular_velocity",
            float(np.linalg.norm(w_rec, axis=1).max()),
            "rad/s",
            "max |w_base| from zero momentum and the stored joint rates",
        ),
        c("base_velocity_consistency", twist_err, "m/s | rad/s", "stored vs recomputed base twist"),
        c("total_base_reaction", tbr, "rad", "sum |w_base| dt"),
        c("attitude_drift", drift, "rad", "max rotation of the base from the start"),
        c("feature_reprojection", reproj, "px", "stored vs re-projected features"),
        c(
            "integration_consistency",
            integ,
            "m | rad | rad/s",
            "q[i] vs the RK4 step of the law from q[i-1]; end rates vs the law at q[i]"
            if hermite
            else "q[i] vs integrate(q[i-1], v[i] dt)",
        ),
        c("time_consistency", tcons, "s", "time[i] = i dt"),
        Check(
            "joint_limits", worst_lim, 0.0, "rad", lim_ok, "max excess over the limits (<= 0 holds)"
        ),
        *([rate_check] if rate_check else []),
        Check(
            "field_of_view",
            float(fov_bad),
            0.0,
            "samples",
            fov_bad == 0,
            "camera views with a corner behind the camera or outside the image",
        ),
        Check(
            "singularity",
            float(mu[worst]),
            mu_min,
            "(kg m^2)^3",
            bool(np.all(np.isfinite(mu)) and mu[worst] >= mu_min),
            f"min mu recomputed from the configurations (sample {worst}); must be >= "
            "planner.mu_min",
        ),
    ]
    if "mu" in a:
        rel = np.abs(a["mu"] - mu) / np.maximum(np.maximum(mu, mu_min), 1e-300)
        checks.append(
            c(
                "mu_consistency",
                float(rel.max()) if np.all(np.isfinite(rel)) else np.inf,
                "-",
                "stored vs recomputed mu, relative",
            )
        )
    checks += clearance_checks(plan, robot, mounts, Q)  # reactionless.verify_clearance
    status = plan.meta["outcome"]["status"]
    checks.append(
        Check(
            "outcome",
            0.0 if status == "success" else 1.0,
            0.0,
            "-",
            status == "success",
            f"{status}: {plan.meta['outcome'].get('reason', '')}",
        )
    )
    for k, e in enumerate(final_err):
        checks.append(c("final_error", e, "px", f"camera {mounts[k].name}", strict=True))
    for k, v in enumerate(final_vel):
        checks.append(c("final_joint_velocity", v, "rad/s", f"arm {k + 1}"))
    if execution:
        if hermite:
            n_sub = EXECUTION_SUBSTEPS_HERMITE
            ex = simulate_execution(
                robot, Q[0], a["joint_velocities"], dt, n_sub, theta, plan.joint_velocities_end()
            )
            what = "the cubic-Hermite joint motion"
        else:
            n_sub = EXECUTION_SUBSTEPS
            ex = simulate_execution(robot, Q[0], a["joint_velocities"], dt, n_sub)
            what = "the held rates"
        ex_check = c(
            "executed_attitude_drift_hermite" if hermite else "executed_attitude_drift",
            ex.max_attitude_drift,
            "rad",
            f"max base rotation executing {what} (Magnus 4, {n_sub} substeps per interval)",
        )
        # one check name, whichever model (the threshold key says which limit applies)
        checks.append(replace(ex_check, name="executed_attitude_drift"))
        ex_err = per_camera_errors(system.features(ex.q[-1], feats[-1]), s_d, scale, slices)
        for k, e in enumerate(ex_err):
            checks.append(
                c(
                    "executed_final_error",
                    e,
                    "px",
                    f"camera {mounts[k].name}, executed",
                    strict=True,
                )
            )
    return Verdict(plan.path, status, tuple(checks))


def _mu(system: EyeInHandSystem, q: np.ndarray, reference: np.ndarray) -> float:
    """Singularity index (eq. 9) [(kg m^2)^3] recomputed at ``q`` (``reference``: the features
    there, for the orientation branch); NaN when it cannot be."""
    try:
        return float(system.evaluate(q, reference).mu)
    except ReactionlessError:
        return float("nan")


def _law_consistency(
    system: EyeInHandSystem,
    plan: PlanFile,
    Q: np.ndarray,
    feats: np.ndarray,
    dt: float,
    scale: np.ndarray,
) -> float:
    """Largest difference [m | rad | rad/s] between a cubic-Hermite plan's samples and the
    reactionless law: ``q[i]`` against the RK4 step of the law from ``q[i-1]`` with the stored
    feature rate, and the stored start and end joint rates against ``J_r s_dot`` at ``q[i-1]``
    and ``q[i]`` (eq. 7), the planner's self-motion climb (options ``mu_climb``,
    ``climb_profile``, ``climb_wall_band``, ``climb_wall_ramp``, ``climb_slope``, recomputed
    with the same function) added to the law when the plan used it, so is the clearance climb
    (options
    ``clearance_climb`` and ``clearance_home_share``; plans written before it have none), and
    on the settling rows (from ``settle_from``) the view-keeping self-motion (option
    ``settle_view_band``; plans
    written before it have none)."""
    robot = system.robot
    a = plan.arrays
    sdot, jv, jv_end = a["feature_velocities"], a["joint_velocities"], plan.joint_velocities_end()
    opts = plan.meta["planner"]
    mu_climb, mu_min = float(opts.get("mu_climb", 0.0)), float(opts.get("mu_min", 0.0))
    profile = str(opts.get("climb_profile", "sign"))  # plans written before the option: "sign"
    wall_band = float(opts.get("climb_wall_band", 0.0))  # plans written before it: none
    wall_ramp = float(opts.get("climb_wall_ramp", 0.0))  # plans written before it: linear
    slope = str(opts.get("climb_slope", "difference"))  # plans written before it: difference
    z_d = scale * a["desired_features"]
    band = float(opts.get("settle_view_band", 0.0))
    margin = float(opts.get("image_margin", 0.0))
    sf = plan.meta.get("settle_from")
    settle_from = Q.shape[0] if sf is None else int(sf)
    settling = False  # whether the row being checked is a settling step
    clear_band, min_clear = float(opts.get("clearance_climb", 0.0)), 0.0
    home_share = float(opts.get("clearance_home_share", 0.0))  # plans written before it: none
    collision = None
    if clear_band > 0:
        min_clear = float(opts.get("min_clearance", 0.0))
        check = bool(opts.get("collision_check", True))
        collision = collision_model(robot, system.mounts, PlannerOptions(collision_check=check))

    def extra_at(st):
        climb = faded_climb(
            system, st, scale, z_d, mu_climb, mu_min, profile, None, wall_band, wall_ramp, slope
        )
        clear = clearance_velocity(collision, st, scale, z_d, clear_band, min_clear, home_share)
        if clear is not None:
            climb = clear if climb is None else climb + clear
        view = view_velocity(system, st, band, margin) if settling else None
        if climb is None or view is None:
            return view if climb is None else climb
        return climb + view

    def law(st, sd):
        v = reactionless_velocity(st.law.J_r, st.B_r, sd)
        add = extra_at(st)
        return v if add is None else v + add

    worst = 0.0
    J_prev = system.evaluate(Q[0], feats[0])
    for i in range(1, Q.shape[0]):
        settling = i >= settle_from and band > 0.0
        st = system.evaluate(Q[i], feats[i])
        v0 = law(J_prev, sdot[i])
        q_next, _ = law_step(system, Q[i - 1], v0, sdot[i], dt, feats[i - 1], extra_at=extra_at)
        worst = max(
            worst,
            float(np.abs(pin.difference(robot.model, Q[i], q_next)).max()),
            float(np.abs(v0[6:] - jv[i]).max()),
            float(np.abs(law(st, sdot[i])[6:] - jv_end[i]).max()),
        )
        J_prev = st
    return worst
