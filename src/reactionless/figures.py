"""The paper's figures, drawn from a plan file alone (matplotlib, Agg backend).

Names follow the paper: ``fig3_robot.png`` (robot at start and end, end-effector paths, camera
frusta), ``fig4a_camera1.png`` / ``fig4b_camera2.png`` (image-plane trajectories with initial and
desired outlines), ``fig4c_feature_error.png``, ``fig4d_base_angular_velocity.png``,
``fig5a_joint_velocities.png``, ``fig5c_feature_velocities.png``, ``fig6_joint_angles.png``
(deviation from the start; limits in the caption), ``fig7b_mu.png``, and
``tree_camera<k>.png`` (the RRT in each image plane, when the plan holds its tree).

Every title of a plan that did not reach the goal says so (``FAILED`` / ``INTERRUPTED``, the
path is partial); legends sit outside the axes, never over data.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from reactionless.figures_3d import (  # noqa: E402
    COLORS,
    draw_frustum,
    draw_model,
    draw_robot,
    robot_polylines,
    save,
    set_equal,
)
from reactionless.planfile import PlanFile  # noqa: E402
from reactionless.vision import feature_scale  # noqa: E402

__all__ = ["draw_figures", "robot_polylines", "draw_robot", "draw_model", "plan_title"]

#: line styles cycled per feature: overlapping curves stay visible (a dashed line over a solid)
STYLES = ["-", "--", ":", "-.", (0, (6, 2, 1, 2, 1, 2))]
WIDTHS = [2.6, 2.0, 2.2, 1.6, 1.2]


def plan_title(plan: PlanFile, text: str) -> str:
    """``text``, marked when the plan did not reach the goal (its path is partial)."""
    outcome = plan.meta.get("outcome", {})
    status = outcome.get("status", "success")
    if status == "success":
        return text
    what = "FAILED" if status == "failure" else status.upper()
    return f"{text}\n{what} plan, partial path: {outcome.get('reason', '')}"


def _legend_below(ax, ncol: int = 3) -> None:
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=ncol, fontsize=7, frameon=False)


def _styled(ax, t, y, j: int, **kw) -> None:
    ax.plot(t, y, ls=STYLES[j % len(STYLES)], lw=WIDTHS[j % len(WIDTHS)], zorder=3 + j, **kw)


def _per_camera(plan, t, values, names, slices, ylabel, title, path, zero_line=False) -> Path:
    """One panel per camera of per-feature time series (``values`` (N, m), camera blocks
    ``slices``)."""
    ncam = len(slices)
    fig, axes = plt.subplots(1, ncam, figsize=(5 * ncam, 4.4), squeeze=False, layout="constrained")
    for k, sl in enumerate(slices):
        ax = axes[0, k]
        if zero_line:
            ax.axhline(0, color="k", lw=0.5)
        for n, j in enumerate(range(sl.start, sl.stop)):
            _styled(ax, t, values[:, j], n, label=names[j], color=COLORS[n % len(COLORS)])
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(f"camera {k + 1}")
        _legend_below(ax, ncol=min(sl.stop - sl.start, 5))
    fig.suptitle(plan_title(plan, title))
    return save(fig, path)


def _fig3(plan, robot, mounts, system, Q, out: Path) -> Path:
    """Robot at start (grey, dashed) and end (colour), camera frusta at both, the end-effector
    paths in the scene and, zoomed, one panel per arm."""
    ncam = len(mounts)
    fig = plt.figure(figsize=(11, 6.6), layout="constrained")
    gs = fig.add_gridspec(ncam, 2, width_ratios=(2.2, 1))
    ax = fig.add_subplot(gs[:, 0], projection="3d")
    ok = plan.meta.get("outcome", {}).get("status", "success") == "success"
    end_label = "end" if ok else "end of the partial path (goal not reached)"
    pts = [draw_robot(ax, robot, Q[0], "0.55", 0.9, "start", ls="--", lw=1.2)]
    pts.append(draw_robot(ax, robot, Q[-1], COLORS[0], 1.0, end_label))
    obs0 = system.observe(robot.camera_poses(Q[0]))
    paths = []
    for k, m in enumerate(mounts):
        depth = float(np.mean(obs0[k].depths))
        M0, M1 = robot.frame_placement(Q[0], m.frame), robot.frame_placement(Q[-1], m.frame)
        draw_frustum(ax, m.camera, M0, depth, "0.6", None, alpha=0.6)
        far = draw_frustum(ax, m.camera, M1, depth, COLORS[4], "camera frusta" if k == 0 else None)
        path = np.array([robot.frame_placement(qi, m.frame).translation for qi in Q])
        paths.append(path)
        ax.plot(*path.T, color=COLORS[2], lw=3, label="end-effector paths" if k == 0 else None)
        tc = np.vstack([m.target.corners, m.target.corners[:1]])
        ax.plot(*tc.T, color=COLORS[3], lw=2, label="targets" if k == 0 else None)
        pts += [path, m.target.corners, far]
    set_equal(ax, np.vstack(pts))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=28, azim=-70)
    fig.legend(loc="outside lower center", ncol=6, fontsize=8, frameon=False)
    for k, path in enumerate(paths):
        zx = fig.add_subplot(gs[k, 1], projection="3d")
        zx.plot(*path.T, color=COLORS[2], lw=2.5)
        zx.plot(*path[0], "o", color="0.4", ms=6)
        zx.plot(*path[-1], "*", color=COLORS[0], ms=11)
        set_equal(zx, path, margin=1.3)
        zx.set_title(
            f"arm {k + 1} end effector: start o, end *\n"
            f"path length {np.linalg.norm(np.diff(path, axis=0), axis=1).sum():.3f} m",
            fontsize=8,
        )
        zx.tick_params(labelsize=6)
        zx.locator_params(nbins=3)
    fig.suptitle(plan_title(plan, "Robot at start and end, end-effector paths (Fig. 3)"))
    return save(fig, out / "fig3_robot.png")


def _fig4_images(plan, system, mounts, obs, s_d, slices, out: Path) -> list[Path]:
    a = plan.arrays
    ok = plan.meta.get("outcome", {}).get("status", "success") == "success"
    desired_px = a.get("desired_corners_px")
    violation = plan.violation()
    obs_bad, bad_label = None, ""
    if violation is not None and np.all(np.isfinite(violation["q"])):
        obs_bad = system.observe(system.robot.camera_poses(violation["q"]))
        bad_label = (
            f"{violation['constraint'].replace('_', ' ')} violated, t = {violation['time']:.2f} s"
        )
    written = []
    for k, m in enumerate(mounts):
        fig, ax = plt.subplots(figsize=(6.4, 5.9), layout="constrained")
        cam = m.camera
        ax.add_patch(
            plt.Rectangle((-0.5, -0.5), cam.width, cam.height, fill=False, color="k", lw=1)
        )
        step = max(1, len(obs) // 25)
        for i in range(0, len(obs), step):
            uv = obs[i][k].corners_px
            ax.plot(
                *np.vstack([uv, uv[:1]]).T,
                color="0.75",
                lw=0.6,
                label="outlines along the path" if i == 0 else None,
            )
        cen = np.array([o[k].values[:2] for o in obs])
        ax.plot(*cen.T, color=COLORS[0], lw=1.5, label="centroid path")
        uv0 = obs[0][k].corners_px
        ax.plot(*np.vstack([uv0, uv0[:1]]).T, color=COLORS[0], lw=2, label="initial")
        uvf = obs[-1][k].corners_px
        ax.plot(
            *np.vstack([uvf, uvf[:1]]).T,
            color=COLORS[2],
            lw=1.5,
            label="final" if ok else "last (goal not reached)",
        )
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
        fig_id = f" (Fig. 4{'ab'[k]})" if k < 2 else ""
        ax.set_title(plan_title(plan, f"Images in camera {k + 1} ({m.name}){fig_id}"))
        _legend_below(ax, ncol=3)
        written.append(save(fig, out / f"fig4{'abcdefgh'[k]}_camera{k + 1}.png"))
    return written


def _fig_tree(plan, mounts, slices, out: Path) -> list[Path]:
    """The RRT of the plan in each camera's image plane: every edge parent -> child of the
    centroids (px), the returned path on top."""
    a = plan.arrays
    if "tree_parent" not in a or "tree_features" not in a:
        return []
    parent = a["tree_parent"]
    scale = a["feature_scale"] if "feature_scale" in a else np.ones(a["tree_features"].shape[1])
    z = a["tree_features"] / scale  # [px]
    s_d = a["desired_features"]
    written = []
    for k, m in enumerate(mounts):
        fig, ax = plt.subplots(figsize=(6.4, 5.9), layout="constrained")
        cam = m.camera
        ax.add_patch(
            plt.Rectangle((-0.5, -0.5), cam.width, cam.height, fill=False, color="k", lw=1)
        )
        child = np.flatnonzero(parent >= 0)
        c = slices[k].start  # the centroid (u, v) leads each camera's block
        xy = z[:, c : c + 2]
        segs = np.stack([xy[parent[child]], xy[child]], axis=1)
        from matplotlib.collections import LineCollection

        ax.add_collection(
            LineCollection(
                list(segs), colors="0.55", linewidths=0.5, label=f"tree ({len(parent)} nodes)"
            )
        )
        ax.plot(*a["features"][:, c : c + 2].T, color=COLORS[0], lw=2, label="returned path")
        ax.plot(*xy[0], "o", color=COLORS[0], ms=7, label="start")
        ax.plot(s_d[c], s_d[c + 1], "x", color=COLORS[3], ms=10, mew=2, label="goal")
        lo = np.minimum(xy.min(axis=0), s_d[c : c + 2])
        hi = np.maximum(xy.max(axis=0), s_d[c : c + 2])
        pad = 0.08 * (hi - lo).max() + 5
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(hi[1] + pad, lo[1] - pad)
        ax.set_aspect("equal")
        ax.set_xlabel("centroid u [px]")
        ax.set_ylabel("centroid v [px]")
        ax.set_title(plan_title(plan, f"The RRT in the image of camera {k + 1} ({m.name})"))
        _legend_below(ax, ncol=4)
        written.append(save(fig, out / f"tree_camera{k + 1}.png"))
    return written


def _fig6(plan, robot, t, arms, joint_names, out: Path) -> Path:
    """Joint angles as deviation from the start; the limits and the closest approach to them go
    in the caption (on a +-pi axis the motion would look flat)."""
    th = plan.arrays["joint_positions"]
    dev = th - th[0]
    fig, axes = plt.subplots(
        1, len(arms), figsize=(5 * len(arms), 4.6), squeeze=False, layout="constrained"
    )
    for k, idx in enumerate(arms):
        ax = axes[0, k]
        ax.axhline(0, color="k", lw=0.5)
        for n, j in enumerate(idx):
            _styled(ax, t, dev[:, j], n, label=joint_names[j], color=COLORS[n % len(COLORS)])
        ax.set_xlabel("time [s]")
        ax.set_ylabel("joint angle - start [rad]")
        ax.set_title(f"arm {k + 1}")
        _legend_below(ax, ncol=4)
    margin = np.minimum(th - robot.lower, robot.upper - th)  # (N, n) distance to a limit [rad]
    i, j = np.unravel_index(np.argmin(margin), margin.shape)
    lo, hi = robot.lower, robot.upper
    same = np.allclose(lo, lo[0]) and np.allclose(hi, hi[0])
    limits = f"[{lo[0]:.3f}, {hi[0]:.3f}] rad for every joint" if same else "per joint (URDF)"
    caption = (
        f"Joint limits {limits}; largest deviation from the start "
        f"{np.abs(dev).max():.3g} rad; closest approach to a limit {margin[i, j]:.3g} rad "
        f"({joint_names[j]} at t = {t[i]:.2f} s)."
    )
    fig.suptitle(plan_title(plan, "Joint angles, deviation from the start (Fig. 6)"))
    fig.supxlabel(caption, fontsize=8)
    return save(fig, out / "fig6_joint_angles.png")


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
    system = plan.system()
    robot, mounts, specs = system.robot, system.mounts, list(system.specs)
    a = plan.arrays
    t = a["time"]
    Q = plan.configurations()
    names = plan.meta["feature_names"]
    s_d = a["desired_features"]
    S = feature_scale(s_d, specs)
    slices = system.camera_slices()
    written = [_fig3(plan, robot, mounts, system, Q, out)]
    obs = [system.observe(robot.camera_poses(qi)) for qi in Q]
    written += _fig4_images(plan, system, mounts, obs, s_d, slices, out)
    written.append(
        _per_camera(
            plan,
            t,
            (a["features"] - s_d) * S,
            names,
            slices,
            "feature error [px] (area scaled)",
            "Convergence of the feature error (Fig. 4c)",
            out / "fig4c_feature_error.png",
            zero_line=True,
        )
    )

    fig, ax = plt.subplots(figsize=(6, 4.4), layout="constrained")
    for j, c in enumerate("xyz"):
        _styled(ax, t, a["base_angular_velocity"][:, j], j, label=f"w_{c}", color=COLORS[j])
    ax.set_xlabel("time [s]")
    ax.set_ylabel("base angular velocity [rad/s]")
    ax.set_title(plan_title(plan, "Angular velocity of the base (Fig. 4d)"))
    ax.ticklabel_format(axis="y", style="sci", scilimits=(0, 0))
    _legend_below(ax)
    written.append(save(fig, out / "fig4d_base_angular_velocity.png"))

    arms = [np.asarray(x) for x in plan.meta.get("arm_joints", [])] or list(robot.arm_joints)
    joint_names = plan.meta["joint_names"]
    fig, axes = plt.subplots(
        1, len(arms), figsize=(5 * len(arms), 4.4), squeeze=False, layout="constrained"
    )
    for k, idx in enumerate(arms):
        ax = axes[0, k]
        for n, j in enumerate(idx):
            _styled(
                ax,
                t,
                a["joint_velocities"][:, j],
                n,
                label=joint_names[j],
                color=COLORS[n % len(COLORS)],
            )
        ax.set_xlabel("time [s]")
        ax.set_ylabel("joint velocity [rad/s]")
        ax.set_title(f"arm {k + 1}")
        _legend_below(ax, ncol=4)
    fig.suptitle(plan_title(plan, "Joint velocities (Fig. 5a)"))
    written.append(save(fig, out / "fig5a_joint_velocities.png"))
    written.append(_fig6(plan, robot, t, arms, joint_names, out))
    written.append(
        _per_camera(
            plan,
            t,
            a["feature_velocities"] * S,
            names,
            slices,
            "feature velocity [px/s] (area scaled)",
            "Feature velocities (Fig. 5c)",
            out / "fig5c_feature_velocities.png",
        )
    )

    mu = a["mu"] if "mu" in a else np.array([system.evaluate(qi).mu for qi in Q])
    written.append(_fig7b(plan, t, mu, out))
    written += _fig_tree(plan, mounts, slices, out)
    return written


def _fig7b(plan: PlanFile, t: np.ndarray, mu: np.ndarray, out: Path) -> Path:
    """mu [(kg m^2)^3] along the plan (log scale), the bound mu_min the planner held drawn and
    labelled, the minimum marked with its margin over the bound."""
    fig, ax = plt.subplots(figsize=(6, 4.4), layout="constrained")
    ax.plot(t, mu, color="tab:blue", lw=2, label="mu along the plan")
    k = int(np.argmin(mu))
    mu_min = float(plan.meta.get("planner", {}).get("mu_min", 0.0) or 0.0)
    what = f"minimum {mu[k]:.3g} at t = {t[k]:.2f} s"
    if mu_min > 0:
        what += f" ({mu[k] / mu_min:.2f} x mu_min)"
        ax.axhline(mu_min, ls="--", color="tab:red", lw=1.2, label=f"bound mu_min = {mu_min:.3g}")
        ax.annotate(
            "mu_min (the planner's bound)",
            (t[0], mu_min),
            xytext=(0, 4),
            textcoords="offset points",
            color="tab:red",
            fontsize=8,
        )
    else:
        what += " (no bound: mu_min = 0)"
    ax.plot(t[k], mu[k], "v", color="k", ms=9, zorder=4, label=what)
    if np.all(mu > 0):
        ax.set_yscale("log")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("singularity index mu [(kg m^2)^3]")
    ax.set_title(plan_title(plan, "Singularity index along the path (Fig. 7b)"))
    _legend_below(ax, ncol=1)
    return save(fig, out / "fig7b_mu.png")
