"""Fly a plan: joint torques on the true dynamics (``mujoco``) or perfect tracking (``kinematic``),
cameras rendering images, features measured from them, optionally closing the loop.

Loop, at the control rate (default 1 kHz, step ``h``), from ``t = 0`` to the plan's end plus
``hold`` seconds:

1. on a camera tick (default 30 Hz): render each camera and measure the features from the
   images (``cameras.py``); check every line of sight from a camera to its target's corners
   against the link geometry (``occlusion.py``: a hidden corner fails the flight);
2. open loop, the joint reference is the plan's own joint motion between samples
   (``reference.py``).
   Closed loop, the reactionless law flies the planned feature trajectory: at every control
   step, ``theta_dot_ref = J_r(q) (s_dot_planned(t) - gain (s_measured - s_planned(t)))``
   (eq. 6 at the current state: no base rotation there), with the error of the last image and
   ``s_planned`` the plan's features, linear in time between samples; the reference angles
   integrate that rate and the feed-forward acceleration is the Hermite curve's. (Two earlier
   versions added a correction to the Hermite reference: that turned the base by ~7e-5 rad on a
   10-feature row, because the plan's rates are reactionless only on the planned path, not at
   the corrected angles.)
3. ``mujoco``: joint torques from the free-floating inverse dynamics of the reference
   acceleration plus PD on the joint error (``reference.py``), held over the step; MuJoCo
   integrates the true dynamics (RK4, timestep ``h``). ``kinematic``: the joints follow the
   reference exactly and the base follows momentum conservation (the ``execute.py`` Magnus
   integrator generalised to varying joint rates: twists at the two Gauss points of each step).

The base is never commanded; its attitude drift is the rotation from the start [rad].
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from reactionless.errors import ConfigurationError, ModelError
from reactionless.execute import attitude_angle
from reactionless.execution.cameras import CameraRig, measure_features
from reactionless.execution.mjmodel import (
    build_mujoco,
    check_physical,
    from_mujoco_state,
    import_mujoco,
    to_mujoco_state,
)
from reactionless.execution.occlusion import OcclusionCheck, OcclusionReport
from reactionless.execution.perturb import ModelErrors
from reactionless.execution.reference import FreeFloatingInverseDynamics, HermiteReference
from reactionless.metrics import per_camera_errors
from reactionless.planfile import PlanFile
from reactionless.servo import CameraMount, EyeInHandSystem
from reactionless.vision import PinholeCamera, feature_scale

__all__ = ["ExecutionOptions", "ExecutionResult", "execute_plan", "plan_system", "LIMITS"]

ENGINES = ("kinematic", "mujoco")
#: Targets of issue 11 that decide ``status``: attitude drift [rad], final error per camera [px],
#: peak |torque| / URDF effort limit [-].
LIMITS = {"attitude_drift": 1e-6, "final_error": 1.0, "torque_ratio": 1.0}


@dataclass(frozen=True)
class ExecutionOptions:
    """How to fly a plan.

    Attributes:
        engine: ``"mujoco"`` (torques on the true dynamics) or ``"kinematic"`` (perfect tracking).
        rate: control rate [Hz] (MuJoCo timestep ``1/rate``).
        camera_rate: image rate [Hz].
        noise: measurement noise [px] (``cameras.py``); needs ``seed``.
        closed_loop: correct the measured feature error with the reactionless law.
        gain: closed-loop gain [1/s].
        error_filter: closed loop: time constant [s] of the first-order low-pass on the image
            error (0: the last image's error as it is). Default 1 s, the inverse of the default
            gain: noise and the per-image steps of the error no longer jump the joint rates
            (measured on moderately-unsymmetric-physical, 10 features, 0.5 px noise: peak
            torque 24x the effort limit without, 0.8x with).
        kp, kd: PD gains on the joint error [1/s^2], [1/s] (critically damped at 20 rad/s).
        hold: time [s] flown after the plan's last sample (holding its last position).
        renderer: ``"auto"``, ``"mujoco"`` or ``"opencv"``.
        seed: seed of the noise generator.
    """

    engine: str = "mujoco"
    rate: float = 1000.0
    camera_rate: float = 30.0
    noise: float = 0.0
    closed_loop: bool = False
    gain: float = 1.0
    error_filter: float = 1.0
    kp: float = 400.0
    kd: float = 40.0
    hold: float = 1.0
    renderer: str = "auto"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise ConfigurationError(f"unknown engine {self.engine!r}; valid: {', '.join(ENGINES)}")
        for k in ("rate", "camera_rate"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v > 0):
                raise ConfigurationError(f"--{k.replace('_', '-')} must be a positive number [Hz]")
        if self.camera_rate > self.rate:
            raise ConfigurationError("--camera-rate must not exceed --rate")
        for k in ("noise", "gain", "error_filter", "kp", "kd", "hold"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v >= 0):
                raise ConfigurationError(f"{k} must be a finite number >= 0, got {v!r}")


@dataclass
class ExecutionResult:
    """What a flight recorded. Per control step (K rows): ``time``, ``q`` (K, nq) Pinocchio
    configuration, ``joint_velocities``, ``joint_reference``, ``joint_torques`` (K, n),
    ``attitude_drift`` (K,) [rad], ``momentum`` (K,) norm of the total momentum [SI]. Per camera
    tick (C rows): ``camera_time``, ``measured_features`` and ``planned_features`` (C, m), and
    ``final_images`` (one per camera, the last tick); ``occlusion``: at each camera tick,
    whether a link hides a target corner from its camera (``occlusion.py``)."""

    options: ExecutionOptions
    renderer: str
    renderer_note: str
    time: np.ndarray
    q: np.ndarray
    joint_velocities: np.ndarray
    joint_reference: np.ndarray
    joint_torques: np.ndarray
    attitude_drift: np.ndarray
    momentum: np.ndarray
    camera_time: np.ndarray
    measured_features: np.ndarray
    planned_features: np.ndarray
    final_images: list[np.ndarray]
    desired_features: np.ndarray
    effort_limits: np.ndarray
    final_error_px: list[float] = field(default_factory=list)
    camera_names: list[str] = field(default_factory=list)
    final_error_clean_px: list[float] = field(default_factory=list)
    occlusion: OcclusionReport | None = None
    occlusion_note: str = ""

    def summary(self) -> dict[str, Any]:
        """The numbers of the report (``--json``)."""
        peak = np.abs(self.joint_torques).max(axis=0)
        with np.errstate(divide="ignore"):
            ratio = float(np.max(peak / self.effort_limits))
        track = np.abs(self.joint_reference - self.q[:, 7:])
        drift_max = float(self.attitude_drift.max())
        drift_final = float(self.attitude_drift[-1])
        reasons = []
        if not drift_max <= LIMITS["attitude_drift"]:
            reasons.append(f"attitude drift {drift_max:.3g} rad > {LIMITS['attitude_drift']:g}")
        bad = [e for e in self.final_error_px if not e <= LIMITS["final_error"]]
        if bad:
            reasons.append(f"final error {max(bad):.3g} px > {LIMITS['final_error']:g}")
        if self.options.engine == "mujoco" and not ratio <= LIMITS["torque_ratio"]:
            reasons.append(f"peak torque {ratio:.3g} x the effort limit")
        occ = self.occlusion
        occluded = sum(occ.occluded_samples) if occ is not None else 0
        if occ is not None and occluded:
            k = next(i for i, n in enumerate(occ.occluded_samples) if n)
            reasons.append(
                f"a link hides a target corner from {occ.camera_names[k]} "
                f"(first at {occ.first_time_s[k]:.3f} s)"
            )
        return {
            "engine": self.options.engine,
            "renderer": self.renderer,
            "renderer_note": self.renderer_note,
            "closed_loop": self.options.closed_loop,
            "noise_px": self.options.noise,
            "rate_hz": self.options.rate,
            "camera_rate_hz": self.options.camera_rate,
            "duration_s": float(self.time[-1]),
            "attitude_drift_max_rad": drift_max,
            "attitude_drift_final_rad": drift_final,
            "final_error_px": dict(zip(self.camera_names, self.final_error_px, strict=True)),
            "final_error_noise_free_px": dict(
                zip(self.camera_names, self.final_error_clean_px, strict=True)
            ),
            "peak_torque_nm": [float(x) for x in peak],
            "peak_torque_ratio": ratio,
            "tracking_error_max_rad": float(track.max()),
            "tracking_error_final_rad": float(track[-1].max()),
            "momentum_max": float(self.momentum.max()),
            "occluded_samples": occluded,
            "occlusion": occ.to_dict() if occ is not None else {},
            "occlusion_note": self.occlusion_note,
            "status": "failure" if reasons else "success",
            "reasons": reasons,
        }


def plan_system(plan: PlanFile) -> EyeInHandSystem:
    """The eye-in-hand system of a plan file (robot, cameras, each camera's features). The
    orientation feature is not measured from images here: refused in one line."""
    if any(sp.orientation for sp in plan.feature_specs()):
        raise ConfigurationError(
            f"{plan.path}: execute measures centroid, area and corner features from images; "
            "the orientation feature is not supported yet"
        )
    return plan.system()


_INTRINSICS = ("fx", "fy", "cx", "cy", "width", "height")


def _planned(plan_time: np.ndarray, feats: np.ndarray, t: float) -> np.ndarray:
    return np.array([np.interp(t, plan_time, feats[:, j]) for j in range(feats.shape[1])])


def execute_plan(
    plan: PlanFile,
    options: ExecutionOptions = ExecutionOptions(),  # noqa: B008 (immutable)
    progress: Callable[[float], None] | None = None,
    errors: ModelErrors | None = None,
) -> ExecutionResult:
    """Fly ``plan`` (module docstring). ``progress(fraction)`` is called now and then.

    ``errors``: the simulated robot and cameras differ from the plan's model by a draw of
    these errors, and the flight starts with that draw's base rate (``perturb.py``; ``mujoco``
    engine only); the controller, the feed-forward and the law keep the plan's model.

    Raises :class:`ModelError` (one line, naming the ``physical`` variant) for a robot whose
    inertias are not physical, for either engine (the kinematic engine needs ``H_b`` too)."""
    system = plan_system(plan)
    robot = system.robot
    check_physical(robot)
    mujoco = import_mujoco()
    a = plan.arrays
    cams = plan.meta["cameras"]
    h = 1.0 / options.rate
    truth = errors.draw(robot, cams) if errors is not None else None
    if truth is not None and options.engine != "mujoco":
        raise ConfigurationError("model errors need the mujoco engine (true dynamics)")
    true_robot, true_cams = (truth.robot, truth.cameras) if truth else (robot, cams)
    mj = build_mujoco(true_robot, h, true_cams, [m.target.corners for m in system.mounts])
    data = mujoco.MjData(mj.model)
    true_mounts = [
        CameraMount(m.name, m.frame, PinholeCamera(*(c[k] for k in _INTRINSICS)), m.target)
        for m, c in zip(system.mounts, true_cams, strict=True)
    ]
    rig = CameraRig(mj, true_mounts, options.renderer)
    try:
        sight: OcclusionCheck | None = OcclusionCheck(robot, system.mounts)
    except ModelError as exc:  # e.g. a mesh that cannot be read: fly, say it was not checked
        sight, occlusion_note = None, f"occlusion not checked: {exc}"
    else:
        occlusion_note = ""
    occlusion = sight.report() if sight is not None else None
    ref = HermiteReference.from_plan(plan)
    ID = FreeFloatingInverseDynamics(robot)
    rng = np.random.default_rng(options.seed)
    s_d = np.asarray(a["desired_features"], dtype=float)
    scale = feature_scale(s_d, list(system.specs))
    slices = system.camera_slices()
    plan_feats = np.asarray(a["features"], dtype=float)
    n = robot.n_joints
    q = plan.configurations()[0].copy()
    v = np.zeros(robot.nv)
    if truth is not None:
        v[:6] = truth.base_twist
    steps = int(np.ceil((ref.duration + options.hold) * options.rate - 1e-9))
    every = max(1, int(round(options.rate / options.camera_rate)))
    rows = steps + 1
    T = np.arange(rows) * h
    Q = np.empty((rows, robot.nq))
    TD = np.empty((rows, n))
    REF = np.empty((rows, n))
    TAU = np.zeros((rows, n))
    DRIFT = np.empty(rows)
    MOM = np.empty(rows)
    cam_t, meas, planned = [], [], []
    theta_cl = q[7:].copy()  # closed loop: the reference, integrated from the law's rates
    error = np.zeros(len(s_d))  # closed loop: measured - planned features of the last image
    filtered = np.zeros(len(s_d))  # closed loop: the error low-passed
    images: list[np.ndarray] = []
    dof = mj.dof_joint
    kinematic = options.engine == "kinematic"

    def sync() -> None:  # MuJoCo state from (q, v)
        data.qpos[:], data.qvel[:] = to_mujoco_state(q, v)

    sync()
    for k in range(rows):
        t = T[k]
        if kinematic:
            mujoco.mj_kinematics(mj.model, data)
            mujoco.mj_camlight(mj.model, data)
        else:
            mujoco.mj_forward(mj.model, data)
        th_r, thd_r, thdd_r = ref(t)
        if k % every == 0 or k == rows - 1:
            images = rig.images(data)
            if sight is not None and occlusion is not None:
                occlusion.record(t, sight.hidden(q))
            s = _measure(images, system, plan_feats, a["time"], t, options.noise, scale, rng)
            sp = _planned(a["time"], plan_feats, t)
            cam_t.append(t)
            meas.append(s)
            planned.append(sp)
            if options.closed_loop and np.all(np.isfinite(s)):
                error = s - sp
        if options.closed_loop:  # the law at the current state: reactionless at every step
            # the image error, low-passed (time constant ``error_filter``): a continuous rate
            if options.error_filter > 0:
                de = (error - filtered) / options.error_filter
                filtered = filtered + h * de
            else:
                de, filtered = np.zeros_like(error), error
            law = system.evaluate(q)
            s_dot = _planned_rate(a, t) - options.gain * filtered
            th_r, thd_r = theta_cl, law.theta_dot(s_dot)
            thdd_r = thdd_r - options.gain * law.theta_dot(de)  # the correction's own rate
        Q[k], TD[k], REF[k] = q, v[6:], th_r
        DRIFT[k] = attitude_angle(Q[0], q)
        MOM[k] = float(np.linalg.norm(robot.centroidal_momentum(q, v)))
        if k == rows - 1:
            break
        if kinematic:
            q, v = _kinematic_step(robot, _path(ref, options.closed_loop, t, th_r, thd_r), q, t, h)
        else:
            acc = thdd_r + options.kp * (th_r - q[7:]) + options.kd * (thd_r - v[6:])
            tau = ID.torque(q, v, acc)
            TAU[k] = tau
            data.qfrc_applied[:] = 0.0
            data.qfrc_applied[dof] = tau
            mujoco.mj_step(mj.model, data)
            q, v = from_mujoco_state(data.qpos, data.qvel)
        theta_cl = th_r + h * thd_r
        if kinematic:
            sync()
        if progress is not None and k % 1000 == 0:
            progress(k / rows)
    TAU[-1] = TAU[-2] if rows > 1 else 0.0
    rig.close()
    meas_a = np.array(meas)
    final_err = per_camera_errors(meas_a[-1], s_d, scale, slices)
    # the same last images measured without the measurement noise (what the cameras saw)
    clean = _measure(images, system, plan_feats, a["time"], T[-1], 0.0, scale, rng)
    clean_err = per_camera_errors(clean, s_d, scale, slices)
    limits = np.asarray(robot.model.effortLimit[6:], dtype=float)
    return ExecutionResult(
        options,
        rig.renderer,
        rig.why,
        T,
        Q,
        TD,
        REF,
        TAU,
        DRIFT,
        MOM,
        np.array(cam_t),
        meas_a,
        np.array(planned),
        images,
        s_d,
        limits,
        [float(e) for e in final_err],
        [m.name for m in system.mounts],
        [float(e) for e in clean_err],
        occlusion,
        occlusion_note,
    )


def _measure(images, system, plan_feats, plan_time, t, noise, scale, rng) -> np.ndarray:
    """Stacked measured features of all cameras, with noise (``cameras.py``)."""
    hint_all = _planned(plan_time, plan_feats, t)
    out = []
    for k, img in enumerate(images):
        sl, sp = system.camera_slices()[k], system.specs[k]
        hint = hint_all[sl][3:5] if sp.corner is not None else None
        out.append(measure_features(img, sp, hint))
    s = np.concatenate(out)
    if noise > 0.0:
        s = s + rng.normal(0.0, noise, size=s.shape) / scale
    return s


def _planned_rate(a: dict, t: float) -> np.ndarray:
    """The plan's feature rate [px/s] at ``t``: ``feature_velocities[i]``, the raw rate the
    plan holds over the interval ``(t_{i-1}, t_i]`` (0 after the end)."""
    plan_time = a["time"]
    if t >= plan_time[-1]:
        return np.zeros(a["feature_velocities"].shape[1])
    i = min(max(int(np.searchsorted(plan_time, t, side="right")), 1), len(plan_time) - 1)
    return np.asarray(a["feature_velocities"][i], dtype=float)


def _path(ref: HermiteReference, closed: bool, t: float, th: np.ndarray, thd: np.ndarray):
    """Joint reference over one step from ``t``: the Hermite curve, or (closed loop) the law's
    rate held from ``th``."""
    if closed:
        return lambda tt: (th + (tt - t) * thd, thd)
    return lambda tt: ref(tt)[:2]


def _kinematic_step(robot, path, q, t, h) -> tuple[np.ndarray, np.ndarray]:
    """Perfect tracking of ``path(tt) -> (theta, theta_dot)`` over ``[t, t + h]``, the base from
    zero momentum (4th-order commutator-free Magnus, as ``execute.py``)."""
    c1, c2 = 0.5 - np.sqrt(3) / 6, 0.5 + np.sqrt(3) / 6
    wa, wb = 0.25 + np.sqrt(3) / 6, 0.25 - np.sqrt(3) / 6
    qj = np.zeros(robot.nq)
    qj[6] = 1.0

    def twist(tt: float) -> np.ndarray:
        th, thd = path(tt)
        qj[7:] = th
        return robot.base_map(qj) @ thd

    A1, A2 = twist(t + c1 * h), twist(t + c2 * h)
    g = pin.XYZQUATToSE3(q[:7])
    g = (
        g
        * pin.exp6(pin.Motion(h * (wa * A1 + wb * A2)))
        * pin.exp6(pin.Motion(h * (wb * A1 + wa * A2)))
    )
    theta, thd = path(t + h)
    qn = np.concatenate([pin.SE3ToXYZQUAT(g), theta])
    qj[7:] = theta
    vn = np.concatenate([robot.base_map(qj) @ thd, thd])
    return qn, vn
