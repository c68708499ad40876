"""Independent re-check of a plan from its file alone (``reactionless verify``).

Nothing the planner computed is trusted: the robot is rebuilt from the stored URDF, momentum and
base rotation are recomputed with Pinocchio at every sample, the targets are re-projected
through the camera poses, the singularity index is recomputed from each configuration and held
to the plan's bound, and consecutive samples are re-integrated from their velocities. A plan
whose outcome is not ``success`` does not pass, whatever its samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from reactionless.errors import PlanFileError, ReactionlessError
from reactionless.execute import simulate_execution
from reactionless.metrics import per_arm_norms, per_camera_errors, total_base_reaction
from reactionless.planfile import PlanFile
from reactionless.servo import EyeInHandSystem, PinvPolicy, ReactionlessLaw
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
    "executed_final_error": 1.0,  # [px] per camera, same
    "mu_consistency": 1e-6,  # |stored - recomputed mu| / max(recomputed mu, mu_min, 1e-300)
}
#: Magnus substeps per sample interval of the execution re-simulation (converged: see tests).
EXECUTION_SUBSTEPS = 2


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
    robot = plan.robot()
    mounts = plan.mounts()
    names = plan.meta["feature_names"]
    specs = plan.feature_specs()
    system = EyeInHandSystem(robot, mounts, specs, _law(plan))
    if list(system.feature_names) != list(names):
        raise PlanFileError(f"{plan.path}: feature names in the file do not match its cameras")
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
    for i in range(1, N):
        st = robot.evaluate(Q[i - 1])
        h = robot.centroidal_momentum(Q[i - 1], V[i])
        mom = max(mom, float(np.abs(h).max()))
        tb = st.base_twist(V[i, 6:])
        twist_err = max(twist_err, float(np.abs(tb - V[i, :6]).max()))
        w_rec[i] = st.base_rotation @ tb[3:]
        q_next = pin.integrate(robot.model, Q[i - 1], V[i] * dt)
        integ = max(integ, float(np.abs(pin.difference(robot.model, Q[i], q_next)).max()))
    R0 = pin.Quaternion(Q[0, 3:7]).toRotationMatrix()
    drift = max(
        float(np.linalg.norm(pin.log3(R0.T @ pin.Quaternion(qi[3:7]).toRotationMatrix())))
        for qi in Q
    )
    feats = system.features_along(Q)  # orientations continuous along the motion
    mu = np.array([_mu(system, qi, f) for qi, f in zip(Q, feats, strict=True)])
    mu_min = float(plan.meta["planner"].get("mu_min", 0.0))
    worst = int(np.argmin(np.where(np.isfinite(mu), mu, -np.inf)))
    s_d = a["desired_features"]
    scale = feature_scale(s_d, specs)
    slices = system.camera_slices()
    reproj = float(np.abs((feats - a["features"]) * scale).max())
    theta = a["joint_positions"]
    lim_ok = bool(np.all(theta >= robot.lower) and np.all(theta <= robot.upper))
    worst_lim = float(max(np.max(robot.lower - theta), np.max(theta - robot.upper)))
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
        c("integration_consistency", integ, "m | rad", "q[i] vs integrate(q[i-1], v[i] dt)"),
        c("time_consistency", tcons, "s", "time[i] = i dt"),
        Check(
            "joint_limits", worst_lim, 0.0, "rad", lim_ok, "max excess over the limits (<= 0 holds)"
        ),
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
        ex = simulate_execution(robot, Q[0], a["joint_velocities"], dt, EXECUTION_SUBSTEPS)
        checks.append(
            c(
                "executed_attitude_drift",
                ex.max_attitude_drift,
                "rad",
                f"max base rotation executing the held rates (Magnus 4, {EXECUTION_SUBSTEPS} "
                "substeps per interval)",
            )
        )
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


def _law(plan: PlanFile) -> ReactionlessLaw:
    """The reactionless law of the plan's scenario (its pseudo-inverse policy, ``law`` table),
    else the default law."""
    table = plan.meta["scenario"].get("law") or {}
    try:
        return ReactionlessLaw(PinvPolicy(**table))
    except (TypeError, ReactionlessError) as exc:
        raise PlanFileError(f"{plan.path}: meta.scenario.law: {exc}") from exc


def _mu(system: EyeInHandSystem, q: np.ndarray, reference: np.ndarray) -> float:
    """Singularity index (eq. 9) [(kg m^2)^3] recomputed at ``q`` (``reference``: the features
    there, for the orientation branch); NaN when it cannot be."""
    try:
        return float(system.evaluate(q, reference).mu)
    except ReactionlessError:
        return float("nan")
