"""Random goals in image space (paper Section III-B).

Per camera the centroid is sampled uniformly inside the image, kept away from the border by the
target's half extent (the larger of the initial and desired one) plus ``image_margin``, so the
whole target can stay in view; the area uniformly in ``[min(a_ini, a_d), max(a_ini, a_d)]``.
For corner features the corner's offset from the centroid is sampled in the box spanned by its
initial and desired offsets, padded by a quarter of the target's half extent.
"""

from __future__ import annotations

import numpy as np

from reactionless.vision import Observation, PinholeCamera

__all__ = ["FeatureSampler"]


class FeatureSampler:
    """Uniform sampler of raw feature vectors (one block per camera)."""

    def __init__(
        self,
        cameras: list[PinholeCamera],
        initial: list[Observation],
        desired: list[np.ndarray],
        image_margin: float = 0.0,
    ):
        lo, hi, self._corner = [], [], []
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
                pad = 0.25 * ext
                block_lo += list(np.minimum(off_i, off_d) - pad)
                block_hi += list(np.maximum(off_i, off_d) + pad)
            lo.append(block_lo)
            hi.append(block_hi)
        self.k = len(lo[0])
        self.low = np.concatenate([np.asarray(b, float) for b in lo])
        self.high = np.concatenate([np.asarray(b, float) for b in hi])

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A random goal ``s_r`` (m,) [px, px^2]."""
        s = rng.uniform(self.low, self.high)
        if self.k == 5:  # corner = centroid + sampled offset
            blocks = s.reshape(-1, 5)
            blocks[:, 3:5] += blocks[:, :2]
        return s
