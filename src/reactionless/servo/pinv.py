"""Pseudo-inverse policy of the servo layer (DESIGN section 4).

Every pseudo-inverse of the law goes through :func:`svd_pinv`: a thin SVD, singular values below
``rtol * sigma_max`` (or below ``atol``) treated as exactly zero, optionally damped
(``sigma / (sigma^2 + damping^2)``, Tikhonov). The default policy is the undamped truncated SVD,
which keeps both tasks exact wherever the matrices have full rank; near a singularity the
truncation keeps every number finite and the singularity index reports the loss of rank.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgesdd as _gesdd

from reactionless.errors import NumericalError, OptionsError

__all__ = ["PinvPolicy", "svd_pinv"]


@dataclass(frozen=True)
class PinvPolicy:
    """How pseudo-inverses are taken.

    Attributes:
        rtol: singular values ``<= rtol * sigma_max`` count as zero (dimensionless).
        atol: singular values ``<= atol`` count as zero (units of the matrix).
        damping: Tikhonov damping ``d`` (units of the matrix); 0 gives the exact pseudo-inverse.
    """

    rtol: float = 1e-10
    atol: float = 1e-300
    damping: float = 0.0

    def __post_init__(self) -> None:
        for name in ("rtol", "atol", "damping"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise OptionsError(f"PinvPolicy.{name} must be finite and >= 0, got {value}")


def svd_pinv(
    A: np.ndarray, policy: PinvPolicy = PinvPolicy()
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Pseudo-inverse of ``A`` (m, n) by thin SVD.

    Returns ``(A_pinv (n, m), sigma (min(m, n),), Vt_r (r, n), r)``: the pseudo-inverse, all
    singular values (descending), the right singular vectors of the ``r`` retained singular values
    (an orthonormal basis of the row space, so ``I - Vt_r.T @ Vt_r`` projects on the null space).
    Raises :class:`NumericalError` when ``A`` has non-finite entries.
    """
    if not np.isfinite(A).all():
        raise NumericalError("pseudo-inverse of a matrix with non-finite entries")
    U, s, Vt, info = _gesdd(A, compute_uv=1, full_matrices=0)
    if info != 0:  # divide and conquer failed to converge: fall back to numpy's driver
        U, s, Vt = np.linalg.svd(A, full_matrices=False)
    tol = max(policy.rtol * float(s[0]), policy.atol) if s.size else 0.0
    r = int((s > tol).sum())  # s is sorted descending
    Vr = Vt[:r]
    sk = s[:r]
    inv = sk / (sk * sk + policy.damping**2) if policy.damping > 0 else 1.0 / sk
    A_pinv = (Vr.T * inv) @ U[:, :r].T
    return A_pinv, s, Vr, r
