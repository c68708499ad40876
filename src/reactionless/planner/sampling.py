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
An orientation ``alpha`` is sampled uniformly between the initial and desired ones (padded by
``ANGLE_PAD``); with a corner as well, the corner direction turns with the sampled ``alpha``
(only its residual beyond the rotation is sampled), which keeps the sample a similarity too.
Blocks may differ between cameras (each camera's own ``FeatureSpec``).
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
        corners: list[tuple[int, int, int]] = []  # (block start, corner, alpha or -1)
        start = 0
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
            ia, ic = obs.spec.alpha_index, obs.spec.corner_index
            dal = 0.0
            if ia is not None:
                al_i, al_d = float(obs.values[ia]), float(s_d[ia])
                dal = al_d - al_i
                block_lo.append(min(al_i, al_d) - ANGLE_PAD)
                block_hi.append(max(al_i, al_d) + ANGLE_PAD)
            if ic is not None:
                off_i = obs.values[ic : ic + 2] - obs.values[:2]
                off_d = s_d[ic : ic + 2] - s_d[:2]
                phi_i = float(np.arctan2(off_i[1], off_i[0]))
                dphi = float(np.angle(np.exp(1j * (np.arctan2(off_d[1], off_d[0]) - phi_i - dal))))
                rho_i = float(np.hypot(*off_i) / np.sqrt(a_i))
                rho_d = float(np.hypot(*off_d) / np.sqrt(a_d))
                if ia is not None:  # the residual direction, turned by (alpha - alpha_i)
                    phi_i -= float(obs.values[ia])
                block_lo += [phi_i + min(0.0, dphi) - ANGLE_PAD, min(rho_i, rho_d)]
                block_hi += [phi_i + max(0.0, dphi) + ANGLE_PAD, max(rho_i, rho_d)]
            lo.append(block_lo)
            hi.append(block_hi)
            if ic is not None:
                corners.append((start, start + ic, -1 if ia is None else start + ia))
            start += len(block_lo)
        self.low = np.concatenate([np.asarray(b, float) for b in lo])
        self.high = np.concatenate([np.asarray(b, float) for b in hi])
        c = np.array(corners, dtype=int).reshape(-1, 3)
        self._start, self._corner, self._alpha = c[:, 0], c[:, 1], c[:, 2]
        self._turn = self._alpha >= 0

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A random goal ``s_r`` (m,) [px, px^2, rad]."""
        s = rng.uniform(self.low, self.high)
        if self._corner.size:  # corner = centroid + rho sqrt(a) (cos phi, sin phi)
            st, ic = self._start, self._corner
            phi = s[ic]
            if self._turn.any():  # the sampled residual direction turned by alpha
                phi = phi + np.where(self._turn, s[np.maximum(self._alpha, 0)], 0.0)
            r = s[ic + 1] * np.sqrt(s[st + 2])
            s[ic] = s[st] + r * np.cos(phi)
            s[ic + 1] = s[st + 1] + r * np.sin(phi)
        return s
