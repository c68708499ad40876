"""Figures of a flight: base attitude drift, joint torques, planned vs measured image paths."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from reactionless.execution.run import ExecutionResult
from reactionless.figures import plt, save

__all__ = ["draw_execution_figures"]


def draw_execution_figures(result: ExecutionResult, out_dir: str | Path) -> list[Path]:
    """Write ``exec_attitude.png``, ``exec_torques.png`` and ``exec_image.png`` into
    ``out_dir``; return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = result.time
    paths = []

    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.semilogy(t, np.maximum(result.attitude_drift, 1e-18))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("base attitude drift [rad]")
    ax.set_title(f"{result.options.engine}: base rotation from the start")
    fig.tight_layout()
    paths.append(save(fig, out / "exec_attitude.png"))

    fig, ax = plt.subplots(figsize=(7, 3.8))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = result.joint_torques / result.effort_limits
    for j in range(ratio.shape[1]):
        ax.plot(t, ratio[:, j], lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("torque / effort limit [-]")
    ax.set_title("joint torques (one line per joint)")
    fig.tight_layout()
    paths.append(save(fig, out / "exec_torques.png"))

    ncam = len(result.camera_names)
    per = result.measured_features.shape[1] // ncam
    fig, axes = plt.subplots(1, ncam, figsize=(5 * ncam, 4), squeeze=False)
    for k in range(ncam):
        ax = axes[0, k]
        pl = result.planned_features[:, k * per : k * per + 2]
        me = result.measured_features[:, k * per : k * per + 2]
        ax.plot(pl[:, 0], pl[:, 1], "-", label="planned")
        ax.plot(me[:, 0], me[:, 1], ".", ms=2, label="measured (images)")
        sd = result.desired_features[k * per : k * per + 2]
        ax.plot(sd[0], sd[1], "x", color="k", label="desired")
        ax.invert_yaxis()
        ax.set_xlabel("x_g [px]")
        ax.set_ylabel("y_g [px]")
        ax.set_title(f"{result.camera_names[k]}: centroid")
        ax.legend(fontsize=7)
    fig.tight_layout()
    paths.append(save(fig, out / "exec_image.png"))
    return paths
