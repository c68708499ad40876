"""The execution file (``.npz``, written atomically, read with ``allow_pickle=False``).

Layout (docs/execution.md), K control steps, C camera ticks, n joints, m features:

- ``time`` (K,) [s]; ``base_position`` (K, 3) [m] world; ``base_quaternion`` (K, 4) ``[x, y, z,
  w]`` world from base; ``joint_positions``, ``joint_velocities`` (K, n) [rad, rad/s];
  ``joint_reference`` (K, n) [rad] the tracked reference; ``joint_torques`` (K, n) [N m] applied
  over ``(t_k, t_{k+1}]``; ``attitude_drift`` (K,) [rad]; ``momentum`` (K,) norm of the total
  momentum about the centre of mass [SI];
- ``camera_time`` (C,) [s]; ``measured_features``, ``planned_features`` (C, m) [px, px^2], in
  ``meta.feature_names`` order; ``desired_features`` (m,);
- ``final_image_<k>`` (H, W) uint8: camera k's last image;
- ``meta``: a 0-d string array, one JSON object: ``format`` = ``"reactionless-execution"``,
  ``version`` = 1, ``plan_file``, ``feature_names``, ``camera_names``, ``joint_names``,
  ``options`` (every :class:`ExecutionOptions` field), ``summary`` (the ``--json`` object),
  ``versions``.
"""

from __future__ import annotations

import io
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from reactionless.execution.run import ExecutionResult
from reactionless.planfile import PlanFile, atomic_write_bytes, versions

__all__ = ["write_execution", "EXECUTION_FORMAT"]

EXECUTION_FORMAT = ("reactionless-execution", 1)


def write_execution(path: str | Path, result: ExecutionResult, plan: PlanFile) -> Path:
    """Write ``result`` of flying ``plan`` to ``path`` (atomic)."""
    q = result.q
    arrays = {
        "time": result.time,
        "base_position": q[:, :3],
        "base_quaternion": q[:, 3:7],
        "joint_positions": q[:, 7:],
        "joint_velocities": result.joint_velocities,
        "joint_reference": result.joint_reference,
        "joint_torques": result.joint_torques,
        "attitude_drift": result.attitude_drift,
        "momentum": result.momentum,
        "camera_time": result.camera_time,
        "measured_features": result.measured_features,
        "planned_features": result.planned_features,
        "desired_features": result.desired_features,
    }
    for k, img in enumerate(result.final_images):
        arrays[f"final_image_{k}"] = np.asarray(img, dtype=np.uint8)
    meta = {
        "format": EXECUTION_FORMAT[0],
        "version": EXECUTION_FORMAT[1],
        "plan_file": plan.path,
        "feature_names": list(plan.meta["feature_names"]),
        "camera_names": list(result.camera_names),
        "joint_names": list(plan.meta["joint_names"]),
        "options": asdict(result.options),
        "summary": result.summary(),
        "versions": versions(),
    }
    arrays["meta"] = np.array(json.dumps(meta))
    buf = io.BytesIO()
    np.savez_compressed(buf, allow_pickle=False, **arrays)
    p = Path(path)
    atomic_write_bytes(p, lambda f: f.write(buf.getvalue()))
    return p
