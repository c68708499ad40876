"""The paper's figures, drawn from a plan file alone (matplotlib, Agg backend).

Names follow the paper: ``fig3_robot.png`` (robot at start and end with both end-effector
paths), ``fig4a_camera1.png`` / ``fig4b_camera2.png`` (image-plane trajectories with initial and
desired outlines), ``fig4c_feature_error.png``, ``fig4d_base_angular_velocity.png``,
``fig5a_joint_velocities.png``, ``fig5c_feature_velocities.png``, ``fig6_joint_angles.png``,
``fig7b_mu.png``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from reactionless.planfile import PlanFile, atomic_write_bytes  # noqa: E402
from reactionless.servo import EyeInHandSystem  # noqa: E402
from reactionless.vision import feature_scale  # noqa: E402

__all__ = ["draw_figures", "robot_polylines", "draw_robot", "draw_model"]

DPI = 90
COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def _save(fig, path: Path) -> Path:
    def write(f):
        fig.savefig(f, dpi=DPI, format="png")

    atomic_write_bytes(path, write)
    plt.close(fig)
    return path


def _per_camera(t, values, names, slices, ylabel, title, path, zero_line=False) -> Path:
    """One panel per camera of per-feature time series (``values`` (N, m), camera blocks
    ``slices``)."""
    ncam = len(slices)
    fig, axes = plt.subplots(1, ncam, figsize=(5 * ncam, 3.8), squeeze=False)
    for k, sl in enumerate(slices):
        ax = axes[0, k]
        for j in range(sl.start, sl.stop):
            ax.plot(t, values[:, j], label=names[j])
        if zero_line:
            ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(f"camera {k + 1}")
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def robot_polylines(robot, q: np.ndarray) -> list[np.ndarray]:
    """World points [m] of each arm's chain, base origin to camera frame (one array per arm)."""
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    lines = []
    for frame in robot.camera_frames:
        fid = model.getFrameId(frame)
        joints = [j for j in model.supports[model.frames[fid].parentJoint] if j >= 1]
        pts = [data.oMi[j].translation.copy() for j in joints]
        pts.append(data.oMf[fid].translation.copy())
        lines.append(np.array(pts))
    return lines


def _cube(ax, R: np.ndarray, p: np.ndarray, size: float, color: str, alpha: float) -> None:
    h = size / 2
    c = np.array([[x, y, z] for x in (-h, h) for y in (-h, h) for z in (-h, h)])
    w = c @ R.T + p
    for i in range(8):
        for j in range(i + 1, 8):
            if np.sum(np.abs(c[i] - c[j]) > 1e-9) == 1:
                ax.plot(*w[[i, j]].T, color=color, alpha=alpha, lw=1)


def _set_equal(ax, pts: np.ndarray) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, r = (lo + hi) / 2, (hi - lo).max() / 2 * 1.05
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)


def draw_robot(ax, robot, q: np.ndarray, color: str, alpha: float = 1.0, label: str | None = None):
    """Base cube and arms of ``robot`` at ``q`` on a 3-D axis; returns the points drawn."""
    R = pin.Quaternion(q[3:7]).toRotationMatrix()
    _cube(ax, R, q[:3], 0.5, color, alpha)
    pts = [q[:3][None]]
    for k, line in enumerate(robot_polylines(robot, q)):
        ax.plot(
            *line.T, "-o", color=color, alpha=alpha, ms=2.5, lw=2, label=label if k == 0 else None
        )
        pts.append(line)
    return np.vstack(pts)


def _mark_violation(ax, ob, label: str) -> None:
    """Mark the sample that broke a constraint (``meta.violation``) on an image-plane figure:
    its target outline (when in front of the camera) and a labelled cross at its centroid."""
    if ob.in_front and np.all(np.isfinite(ob.corners_px)):
        uv = ob.corners_px
        ax.plot(*np.vstack([uv, uv[:1]]).T, ":", color="magenta", lw=1.5)
        ax.plot(*ob.values[:2], "X", color="magenta", ms=10, label=label)
    else:
        ax.text(
            0.02,
            0.02,
            label + " (target behind the camera)",
            color="red",
            transform=ax.transAxes,
            fontsize=8,
        )


def draw_figures(plan: PlanFile, out_dir: str | Path) -> list[Path]:
    """Draw every figure of a plan into ``out_dir`` (created); returns the written paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    robot = plan.robot()
    mounts = plan.mounts()
    a = plan.arrays
    t = a["time"]
    Q = plan.configurations()
    names = plan.meta["feature_names"]
    specs = plan.feature_specs()
    s_d = a["desired_features"]
    S = feature_scale(s_d, specs)
    system = EyeInHandSystem(robot, mounts, specs)
    slices = system.camera_slices()
    written = []

    # Fig. 3: robot at start and end, end-effector paths, targets
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    pts = [draw_robot(ax, robot, Q[0], "0.6", 0.8, "start")]
    pts.append(draw_robot(ax, robot, Q[-1], COLORS[0], 1.0, "end"))
    for k, m in enumerate(mounts):
        path = np.array([robot.frame_placement(qi, m.frame).translation for qi in Q])
        ax.plot(*path.T, color="green", lw=2, label="end-effector path" if k == 0 else None)
        tc = np.vstack([m.target.corners, m.target.corners[:1]])
        ax.plot(*tc.T, color="red", lw=1.5, label="targets" if k == 0 else None)
        pts += [path, m.target.corners]
    _set_equal(ax, np.vstack(pts))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("Robot at start and end (Fig. 3)")
    ax.legend(loc="upper left", fontsize=8)
    written.append(_save(fig, out / "fig3_robot.png"))

    # Fig. 4a, 4b: image-plane trajectories
    obs = [system.observe(robot.camera_poses(qi)) for qi in Q]
    desired_px = a.get("desired_corners_px")
    violation = plan.violation()
    obs_bad, bad_label = None, ""
    if violation is not None and np.all(np.isfinite(violation["q"])):
        obs_bad = system.observe(robot.camera_poses(violation["q"]))
        bad_label = (
            f"{violation['constraint'].replace('_', ' ')} violated, t = {violation['time']:.2f} s"
        )
    for k, m in enumerate(mounts):
        fig, ax = plt.subplots(figsize=(6.4, 5.2))
        cam = m.camera
        ax.add_patch(
            plt.Rectangle((-0.5, -0.5), cam.width, cam.height, fill=False, color="k", lw=1)
        )
        step = max(1, len(Q) // 25)
        for i in range(0, len(Q), step):
            uv = obs[i][k].corners_px
            ax.plot(*np.vstack([uv, uv[:1]]).T, color="0.75", lw=0.6)
        cen = np.array([o[k].values[:2] for o in obs])
        ax.plot(*cen.T, color=COLORS[0], lw=1.5, label="centroid path")
        uv0 = obs[0][k].corners_px
        ax.plot(*np.vstack([uv0, uv0[:1]]).T, color=COLORS[0], lw=2, label="initial")
        uvf = obs[-1][k].corners_px
        ax.plot(*np.vstack([uvf, uvf[:1]]).T, color=COLORS[2], lw=1.5, label="final")
        if desired_px is not None:
            uvd = desired_px[k]
            ax.plot(*np.vstack([uvd, uvd[:1]]).T, "--", color=COLORS[3], lw=2, label="desired")
        if obs_bad is not None:
            _mark_violation(ax, obs_bad[k], bad_label)
        blk = s_d[slices[k]]
        ax.plot(blk[0], blk[1], "x", color=COLORS[3], ms=9, mew=2, label="desired centroid")
        ax.set_xlim(-0.5 - 0.05 * cam.width, cam.width * 1.05)
        ax.set_ylim(cam.height * 1.05, -0.5 - 0.05 * cam.height)
        ax.set_aspect("equal")
        ax.set_xlabel("u [px]")
        ax.set_ylabel("v [px]")
        ax.set_title(f"Images in camera {k + 1} ({m.name}) (Fig. 4{'ab'[k] if k < 2 else ''})")
        ax.legend(fontsize=8, loc="best")
        written.append(_save(fig, out / f"fig4{'abcdefgh'[k]}_camera{k + 1}.png"))

    # Fig. 4c: feature error
    err = (a["features"] - s_d) * S
    written.append(
        _per_camera(
            t,
            err,
            names,
            slices,
            "feature error [px] (area scaled)",
            "Convergence of the feature error (Fig. 4c)",
            out / "fig4c_feature_error.png",
            zero_line=True,
        )
    )

    # Fig. 4d: base angular velocity
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for j, c in enumerate("xyz"):
        ax.plot(t, a["base_angular_velocity"][:, j], label=f"w_{c}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("base angular velocity [rad/s]")
    ax.set_title("Angular velocity of the base (Fig. 4d)")
    ax.ticklabel_format(axis="y", style="sci", scilimits=(0, 0))
    ax.legend(fontsize=8)
    fig.tight_layout()
    written.append(_save(fig, out / "fig4d_base_angular_velocity.png"))

    arms = [np.asarray(x) for x in plan.meta.get("arm_joints", [])] or list(robot.arm_joints)
    joint_names = plan.meta["joint_names"]
    # Fig. 5a: joint velocities; Fig. 6: joint angles with limits
    for fname, key, ylabel, title, limits in (
        (
            "fig5a_joint_velocities.png",
            "joint_velocities",
            "joint velocity [rad/s]",
            "Joint velocities (Fig. 5a)",
            False,
        ),
        (
            "fig6_joint_angles.png",
            "joint_positions",
            "joint angle [rad]",
            "Joint angles (Fig. 6)",
            True,
        ),
    ):
        fig, axes = plt.subplots(1, len(arms), figsize=(5 * len(arms), 3.8), squeeze=False)
        for k, idx in enumerate(arms):
            ax = axes[0, k]
            for j in idx:
                ax.plot(t, a[key][:, j], label=joint_names[j])
            if limits:
                ax.axhline(robot.upper[idx[0]], ls=":", color="k")
                ax.axhline(robot.lower[idx[0]], ls=":", color="k")
            ax.set_xlabel("time [s]")
            ax.set_ylabel(ylabel)
            ax.set_title(f"arm {k + 1}")
            ax.legend(fontsize=6, ncol=2)
        fig.suptitle(title)
        fig.tight_layout()
        written.append(_save(fig, out / fname))

    # Fig. 5c: feature velocities of camera 1 (and the others)
    written.append(
        _per_camera(
            t,
            a["feature_velocities"] * S,
            names,
            slices,
            "feature velocity [px/s] (area scaled)",
            "Feature velocities (Fig. 5c)",
            out / "fig5c_feature_velocities.png",
        )
    )

    # Fig. 7b: singularity index
    fig, ax = plt.subplots(figsize=(6, 3.8))
    mu = a["mu"] if "mu" in a else np.array([system.evaluate(qi).mu for qi in Q])
    ax.plot(t, mu, label="mu")
    mu_min = plan.meta.get("planner", {}).get("mu_min", 0.0)
    if mu_min:
        ax.axhline(mu_min, ls="--", color="r", label=f"mu_min = {mu_min:.3g}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("singularity index mu [(kg m^2)^3]")
    ax.set_title("Singularity index along the path (Fig. 7b)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    written.append(_save(fig, out / "fig7b_mu.png"))
    return written


def draw_model(robot, mounts, q: np.ndarray, path: str | Path, depth: float = 2.0) -> Path:
    """The robot at ``q`` with each camera's frustum out to ``depth`` [m] and its target
    (the picture of ``docs/model.md``; ``reactionless robot --figure PATH``)."""
    fig = plt.figure(figsize=(7.5, 6))
    ax = fig.add_subplot(projection="3d")
    pts = [draw_robot(ax, robot, q, COLORS[0], 1.0, "robot at home")]
    for k, m in enumerate(mounts):
        M = robot.frame_placement(q, m.frame)
        cam = m.camera
        px = np.array(
            [
                [-0.5, -0.5],
                [cam.width - 0.5, -0.5],
                [cam.width - 0.5, cam.height - 0.5],
                [-0.5, cam.height - 0.5],
            ]
        )
        xy = cam.to_normalized(px)
        far = np.hstack([xy * depth, np.full((4, 1), depth)]) @ M.rotation.T + M.translation
        o = M.translation
        for c in far:
            ax.plot(*np.vstack([o, c]).T, color=COLORS[1], lw=0.8)
        ax.plot(
            *np.vstack([far, far[:1]]).T,
            color=COLORS[1],
            lw=0.8,
            label="camera frusta" if k == 0 else None,
        )
        for j, col in enumerate(("r", "g", "b")):  # camera axes x (image right), y (down), z
            ax.plot(*np.vstack([o, o + 0.6 * M.rotation[:, j]]).T, color=col, lw=2)
        tc = np.vstack([m.target.corners, m.target.corners[:1]])
        ax.plot(*tc.T, color="red", lw=1.5, label="targets" if k == 0 else None)
        ax.text(*(o + [0, 0, 0.4]), m.name, fontsize=8)
        pts += [far, m.target.corners]
    _set_equal(ax, np.vstack(pts))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=35, azim=-60)
    ax.set_title("Dual-arm robot at home; camera axes x red, y green, z blue")
    ax.legend(loc="upper left", fontsize=8)
    return _save(fig, Path(path))
