"""The ``[initial]`` and ``[desired]`` sections: where the motion starts and the image it aims at.

The start must be a valid planner node (each target fully in view, ``mu`` above its bound, the
reactionless law regular); the desired image must be one the cameras can show.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from reactionless.errors import ReactionlessError, one_line
from reactionless.planner.constraints import Constraints
from reactionless.planner.options import PlannerOptions
from reactionless.robot import FreeFloatingRobot
from reactionless.scenario.fields import DESIRED_KEYS, INITIAL_KEYS, Fields
from reactionless.servo import CameraMount, EyeInHandSystem


def initial_section(
    c: Fields,
    table: Any,
    robot: FreeFloatingRobot,
    robot_label: str,
    system: EyeInHandSystem,
    options: PlannerOptions,
    mu_min_relative: float | None = None,
) -> tuple[np.ndarray, PlannerOptions]:
    """The initial configuration (Pinocchio form, at rest), checked to be a valid planner node,
    and the options with ``mu_min`` resolved: ``mu_min_relative`` times ``mu`` at the start
    when given, else as they are."""
    n = robot.n_joints
    of_robot = f" (one per joint of {robot_label}, which has {n})"
    it = c.table(table, "initial", INITIAL_KEYS, ("joint_positions",))
    theta0 = c.vector(it["joint_positions"], "initial.joint_positions", n, of_robot)
    p0 = c.vector(it.get("base_position", [0.0, 0.0, 0.0]), "initial.base_position", 3)
    quat0 = c.vector(it.get("base_quaternion", [0.0, 0.0, 0.0, 1.0]), "initial.base_quaternion", 4)
    qn = float(np.linalg.norm(quat0))
    if not (math.isfinite(qn) and qn >= 1e-9):
        raise c.fail(
            "initial.base_quaternion",
            f"expected a non-zero quaternion [x, y, z, w], got norm {qn:.3g}",
        )
    _limits_error(c, "initial.joint_positions", theta0, robot, options.joint_margin, "at the start")
    try:
        q_init = robot.configuration(theta0, p0, quat0)
    except ReactionlessError as exc:
        raise c.fail("initial", one_line(exc)) from exc
    if mu_min_relative is not None:
        mu0 = _evaluate(c, system, q_init, "initial", "at the start").mu
        if np.isfinite(mu0):
            options = replace(options, mu_min=float(mu_min_relative * mu0))
    _check_start(c, system, q_init, options)
    return q_init, options


def _check_start(
    c: Fields, system: EyeInHandSystem, q_init: np.ndarray, options: PlannerOptions
) -> None:
    """The start must be valid: each target fully in view, above the singularity bound."""
    st = _evaluate(c, system, q_init, "initial", "at the start")
    for i, (m, o) in enumerate(zip(system.mounts, st.observations, strict=True)):
        _view_error(c, "initial", i, m, o, options.image_margin, "at the start")
    if not (np.isfinite(st.mu) and np.all(np.isfinite(st.features))):
        raise c.fail("initial", "numerical breakdown at the start (non-finite features or mu)")
    if st.mu < options.mu_min:
        raise c.fail(
            "initial",
            f"singularity index mu = {st.mu:.4g} below planner.mu_min = "
            f"{options.mu_min:.4g} at the start",
        )
    if not st.law.regular:
        raise c.fail(
            "initial",
            f"the reactionless law is singular at the start (rank of J1 {st.law.primary_rank} "
            f"of {system.m}, of the reactionless task {st.law.secondary_rank} of 3)",
        )
    constraints = Constraints(system, options)
    cause = constraints.check(st)
    if cause:  # the planner's own test, should a check above ever miss a case
        raise c.fail("initial", f"{constraints.describe(st, cause)} at the start")


def desired_section(
    c: Fields,
    table: Any,
    robot: FreeFloatingRobot,
    robot_label: str,
    system: EyeInHandSystem,
    q_init: np.ndarray,
) -> tuple[np.ndarray | None, np.ndarray]:
    """``(desired joint angles [rad] or None, desired features s_d [px, px^2])`` of
    ``[desired]``: given as joint angles (the features follow, reached reactionlessly from
    ``q_init``) or as features (each camera's centroid and corner in its image, area > 0)."""
    dt_ = c.table(table, "desired", DESIRED_KEYS)
    if ("joint_positions" in dt_) == ("features" in dt_):
        raise c.fail("desired", "give exactly one of 'joint_positions' or 'features'")
    if "joint_positions" in dt_:
        key = "desired.joint_positions"
        n = robot.n_joints
        of_robot = f" (one per joint of {robot_label}, which has {n})"
        desired_theta = c.vector(dt_["joint_positions"], key, n, of_robot)
        _limits_error(c, key, desired_theta, robot, 0.0, "at the desired configuration")
        try:
            q_d = desired_configuration(robot, q_init, desired_theta)
        except ReactionlessError as exc:
            raise c.fail(key, one_line(exc)) from exc
        obs = system.observe(robot.camera_poses(q_d))
        for i, (m, o) in enumerate(zip(system.mounts, obs, strict=True)):
            _view_error(c, key, i, m, o, 0.0, "at the desired configuration")
        # each orientation the representative nearest the start's (the shorter roll)
        return desired_theta, system.features(q_d, system.features(q_init))
    fnames = ", ".join(system.feature_names)
    s_d = c.vector(
        dt_["features"], "desired.features", system.m, f" for {system.m} features ({fnames})"
    )
    _desired_image_error(c, system, s_d)
    return None, s_d


def _desired_image_error(c: Fields, system: EyeInHandSystem, s_d: np.ndarray) -> None:
    """Raise when a camera's desired centroid or corner is outside its image, or its area is not
    in (0, image area]."""
    for i, (m, sl, sp) in enumerate(
        zip(system.mounts, system.camera_slices(), system.specs, strict=True)
    ):
        xg, yg, a = s_d[sl][:3]
        o = sl.start
        cam = m.camera
        who = f"camera {m.name!r} (cameras[{i}])"
        if not cam.contains(np.array([[xg, yg]]))[0]:
            raise c.fail(
                f"desired.features[{o}:{o + 2}]",
                f"{who}: centroid ({xg:g}, {yg:g}) px outside the {cam.width} x {cam.height} image",
            )
        if not a > 0:
            raise c.fail(
                f"desired.features[{o + 2}]",
                f"{who}: expected an area > 0 px^2, got {a:g}",
            )
        if a > cam.width * cam.height:
            raise c.fail(
                f"desired.features[{o + 2}]",
                f"{who}: area {a:g} px^2 larger than the {cam.width} x {cam.height} image",
            )
        ic = sp.corner_index
        if ic is not None:
            x, y = s_d[sl][ic : ic + 2]
            if not cam.contains(np.array([[x, y]]))[0]:
                raise c.fail(
                    f"desired.features[{o + ic}:{o + ic + 2}]",
                    f"{who}: corner {sp.corner} at ({x:g}, {y:g}) px outside the "
                    f"{cam.width} x {cam.height} image",
                )


def desired_configuration(
    robot: FreeFloatingRobot, q_init: np.ndarray, theta_d: np.ndarray
) -> np.ndarray:
    """Configuration with joint angles ``theta_d`` that the reactionless motion can reach from
    ``q_init``: base attitude unchanged, centre of mass where it was (zero momentum keeps both)."""
    q = robot.configuration(theta_d, q_init[:3], q_init[3:7])
    # the centre of mass is affine in the base position for a fixed attitude: one exact step
    q[:3] += robot.center_of_mass(q_init) - robot.center_of_mass(q)
    return q


def _limits_error(
    c: Fields, key: str, theta: np.ndarray, robot: FreeFloatingRobot, margin: float, where: str
) -> None:
    lo, hi = robot.lower + margin, robot.upper - margin
    bad = (theta < lo) | (theta > hi)
    if not np.any(bad):
        return
    j = int(np.argmax(bad))
    if margin > 0 and robot.lower[j] <= theta[j] <= robot.upper[j]:
        raise c.fail(
            f"{key}[{j}]",
            f"{theta[j]:.6g} rad is within planner.joint_margin = {margin:g} rad of the limits "
            f"[{robot.lower[j]:.6g}, {robot.upper[j]:.6g}] of joint {robot.joint_names[j]!r} "
            f"{where}",
        )
    raise c.fail(
        f"{key}[{j}]",
        f"{theta[j]:.6g} rad outside the joint limits [{robot.lower[j]:.6g}, "
        f"{robot.upper[j]:.6g}] of joint {robot.joint_names[j]!r} {where}",
    )


def _view_error(
    c: Fields,
    key: str,
    index: int,
    mount: CameraMount,
    obs: Any,
    margin: float,
    where: str,
) -> None:
    """Raise when camera ``mount`` does not see its whole target (with ``margin``) in ``obs``."""
    who = f"camera {mount.name!r} (cameras[{index}])"
    if not obs.in_front:
        behind = [int(i) for i in np.flatnonzero(~(obs.depths > 0))]
        which = "target" if len(behind) == len(obs.depths) else f"target corner(s) {behind}"
        raise c.fail(key, f"{who}: {which} behind the camera {where}")
    uv = obs.corners_px
    inside = np.asarray(mount.camera.contains(uv, margin)) & np.all(np.isfinite(uv), axis=1)
    if not np.all(inside):
        i = int(np.argmin(inside))
        cam = mount.camera
        extra = f" (minus planner.image_margin = {margin:g} px)" if margin > 0 else ""
        raise c.fail(
            key,
            f"{who}: target corner {i} at ({uv[i, 0]:.1f}, {uv[i, 1]:.1f}) px outside the "
            f"{cam.width} x {cam.height} image{extra} {where}",
        )
    if not obs.visible:
        raise c.fail(key, f"{who}: target not visible (zero area or non-finite features) {where}")


def _evaluate(c: Fields, system: EyeInHandSystem, q: np.ndarray, key: str, where: str) -> Any:
    try:
        return system.evaluate(q)
    except ReactionlessError as exc:
        raise c.fail(key, f"cannot evaluate the robot {where}: {one_line(exc)}") from exc
    except np.linalg.LinAlgError as exc:
        raise c.fail(
            key,
            f"the robot's mass matrix is singular {where} (a link without mass or inertia?)",
        ) from exc
