"""Pseudo-inverse policy of the servo layer (DESIGN section 4).

The reference definition of every pseudo-inverse of the law is :func:`svd_pinv`: a thin SVD,
singular values below ``rtol * sigma_max`` (or below ``atol``) treated as exactly zero,
optionally damped (``sigma / (sigma^2 + damping^2)``, Tikhonov). The default policy is the
undamped truncated SVD, which keeps both tasks exact wherever the matrices have full rank; near a
singularity the truncation keeps every number finite and the singularity index reports the loss
of rank.

Fast path (issue 13), :func:`qr_pinv`: where a wide matrix ``A`` (m x n, m <= n) has full row
rank and is well conditioned, ``A^+ = Q R^{-T}`` from one Householder QR factorisation
``(D A)^T = Q R`` of the row-equilibrated matrix (``D = diag(1/|a_i|)``; exact for full row
rank: ``A^+ = (D A)^+ D``), and ``|det R| / det D`` is the product of ``A``'s singular values.
QR keeps the error at ``eps cond(D A)``, as the SVD does; the normal equations (a Cholesky
factor of ``A A^T``) were measured and rejected: they square the condition number, and on
10-feature configurations with ``cond(D J1) ~ 1e4`` left a base rotation 1e-10 of the joint rates
(the SVD: 2e-13) and ``J_r`` 5e-9 away from the SVD's. The conditioning guard: the factor is used
only when the reciprocal 1-norm condition number ``rcond = 1 / (|R|_1 |R^{-1}|_1)`` of ``R``
is at least ``PinvPolicy.guard_rcond`` (default 1e-5: ``cond(D A) <~ 1e5``, the fast path then
agrees with the SVD to ~1e-11 relative, and the SVD's truncation ``rtol = 1e-10`` would truncate
nothing, so both define the same pseudo-inverse), ``A`` is finite and the policy undamped.
Otherwise the caller falls back to :func:`svd_pinv`. The factorisation, ``R^{-1}`` and the
product are one compiled kernel (:mod:`reactionless.jit`; 9 x 14 is far too small for LAPACK:
its five calls through SciPy cost ~40 us, mostly call overhead); ``rcond`` is computed exactly
from the explicit ``R^{-1}`` (LAPACK's ``dtrcon``, used before, estimates ``|R^{-1}|_1`` from
below, so the guard is now at least as strict).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgesdd as _gesdd

from reactionless.errors import NumericalError, OptionsError
from reactionless.servo.kernels import _qr_pinv

__all__ = ["PinvPolicy", "qr_pinv", "svd_pinv"]


@dataclass(frozen=True)
class PinvPolicy:
    """How pseudo-inverses are taken.

    Attributes:
        rtol: singular values ``<= rtol * sigma_max`` count as zero (dimensionless).
        atol: singular values ``<= atol`` count as zero (units of the matrix).
        damping: Tikhonov damping ``d`` (units of the matrix); 0 gives the exact pseudo-inverse.
        guard_rcond: the conditioning guard of :func:`qr_pinv` (the module docstring): the
            smallest estimated reciprocal condition number of the equilibrated matrix for which
            the QR fast path is used instead of the SVD.
    """

    rtol: float = 1e-10
    atol: float = 1e-300
    damping: float = 0.0
    guard_rcond: float = 1e-5

    def __post_init__(self) -> None:
        for name in ("rtol", "atol", "damping", "guard_rcond"):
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


def qr_pinv(
    A: np.ndarray, policy: PinvPolicy = PinvPolicy()
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Pseudo-inverse of a wide ``A`` (m, n), ``m <= n``, from one QR factorisation of its
    row-equilibrated transpose (the module docstring), or ``None`` where the conditioning guard
    refuses (then use :func:`svd_pinv`).

    Returns ``(A_pinv (n, m), r (m,), d (m,))``: the pseudo-inverse, the diagonal of ``R`` in
    ``(D A)^T = Q R`` and the row scales ``d`` of ``D``; the singular values of ``A`` multiply to
    ``|prod(r)| / prod(d)``, and those of a trailing block of rows projected on the null space
    of the leading rows to ``|prod(r[i:])| / prod(d[i:])``. ``None`` also for a damped policy, a
    non-finite ``A`` or a zero row.
    """
    if policy.damping > 0.0:
        return None
    A = np.ascontiguousarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] > A.shape[1] or A.shape[0] == 0:
        raise ValueError(f"qr_pinv needs a wide matrix (m, n), 0 < m <= n, got {A.shape}")
    ok, A_pinv, r, d = _qr_pinv(A, policy.guard_rcond)
    return (A_pinv, r, d) if ok else None
