"""Random goals in image space (paper Section III-B).

Per camera the centroid is sampled uniformly inside the image, kept away from the border by the
target's half extent (the larger of the initial and desired one) plus ``image_margin``, so the
whole target can stay in view; the area uniformly in ``[min(a_ini, a_d), max(a_ini, a_d)]``.
For corner features the corner is placed relative to the sampled centroid in polar form, scaled
with the sampled area so that the sample stays close to a similarity of the target's image: its
direction between the initial and desired directions (padded by ``ANGLE_PAD``), its distance
``rho sqrt(a)`` with ``rho`` between the initial and desired ``|offset| / sqrt(a)``. Corner and
area are otherwise nearly redundant (both measure depth), and independent samples ask for
near-impossible feature velocities that the law can only meet with large joint rates.
"""

from __future__ import annotations

import numpy as np

from reactionless.vision import Observation, PinholeCamera

__all__ = ["FeatureSampler", "ANGLE_PAD"]

#: Padding of the sampled corner direction beyond the initial and desired ones [rad].
ANGLE_PAD = np.deg2rad(5.0)


class FeatureSampler:
    """Uniform sampler of raw feature vectors (one block per camera)."""

    def __init__(
        self,
        cameras: list[PinholeCamera],
        initial: list[Observation],
        desired: list[np.ndarray],
        image_margin: float = 0.0,
    ):
        lo: list[list[float]] = []
        hi: list[list[float]] = []
        for cam, obs, s_d in zip(cameras, initial, desired, strict=True):
            uv = obs.corners_px
            a_i, a_d = float(obs.values[2]), float(s_d[2])
            ext = 0.5 * (uv.max(axis=0) - uv.min(axis=0)) * max(1.0, np.sqrt(a_d / a_i))
            m = ext + image_margin
            xlo, xhi = -0.5 + m[0], cam.width - 0.5 - m[0]
            ylo, yhi = -0.5 + m[1], cam.height - 0.5 - m[1]
            if xlo > xhi:
                xlo = xhi = 0.5 * (cam.width - 1)
            if ylo > yhi:
                ylo = yhi = 0.5 * (cam.height - 1)
            block_lo = [xlo, ylo, min(a_i, a_d)]
            block_hi = [xhi, yhi, max(a_i, a_d)]
            if obs.values.shape[0] == 5:
                off_i = obs.values[3:5] - obs.values[:2]
                off_d = s_d[3:5] - s_d[:2]
                phi_i = float(np.arctan2(off_i[1], off_i[0]))
                dphi = float(np.angle(np.exp(1j * (np.arctan2(off_d[1], off_d[0]) - phi_i))))
                rho_i = float(np.hypot(*off_i) / np.sqrt(a_i))
                rho_d = float(np.hypot(*off_d) / np.sqrt(a_d))
                block_lo += [phi_i + min(0.0, dphi) - ANGLE_PAD, min(rho_i, rho_d)]
                block_hi += [phi_i + max(0.0, dphi) + ANGLE_PAD, max(rho_i, rho_d)]
            lo.append(block_lo)
            hi.append(block_hi)
        self.k = len(lo[0])
        self.low = np.concatenate([np.asarray(b, float) for b in lo])
        self.high = np.concatenate([np.asarray(b, float) for b in hi])

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A random goal ``s_r`` (m,) [px, px^2]."""
        s = rng.uniform(self.low, self.high)
        if self.k == 5:  # corner = centroid + rho sqrt(a) (cos phi, sin phi)
            b = s.reshape(-1, 5)
            phi, r = b[:, 3].copy(), b[:, 4] * np.sqrt(b[:, 2])
            b[:, 3] = b[:, 0] + r * np.cos(phi)
            b[:, 4] = b[:, 1] + r * np.sin(phi)
        return s
