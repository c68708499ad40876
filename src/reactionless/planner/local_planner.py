"""The local planner in image space (paper eq. 3).

With the error ``e = s_p - s_r`` and ``u = -lambda e - s_dot_p``:

    s_dot_new = s_dot_p + beta * u / |u| * min(|u|, a_bound)

so the feature velocity moves towards the exponential-decay law ``-lambda e`` by at most
``beta * a_bound`` per step. All quantities in scaled feature units.
"""

from __future__ import annotations

import numpy as np

__all__ = ["local_plan"]


def local_plan(
    z_p: np.ndarray, zdot_p: np.ndarray, z_r: np.ndarray, gain: float, beta: float, a_bound: float
) -> np.ndarray:
    """New feature velocity [scaled px/s] from the parent state and the random goal (eq. 3)."""
    u = -gain * (z_p - z_r) - zdot_p
    nu = float(np.sqrt(u @ u))
    if nu == 0.0:
        return zdot_p.copy()
    return zdot_p + (beta * min(nu, a_bound) / nu) * u
