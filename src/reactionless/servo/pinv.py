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
(the SVD: 2e-13) and ``J_r`` 5e-9 away from the SVD's. The factorisation, ``R^{-1}`` and the
product are one compiled kernel (:mod:`reactionless.jit`; 9 x 14 is far too small for LAPACK:
its five calls through SciPy cost ~40 us, mostly call overhead).

The guards. The factor is used only where the policy is undamped, ``A`` finite without a zero
row, and

1. the exact reciprocal 1-norm condition number ``rc = 1 / (|R|_1 |R^{-1}|_1)`` of ``R`` (from
   the explicit ``R^{-1}``; LAPACK's ``dtrcon`` estimates ``|R^{-1}|_1`` from below, so this is
   at least as strict) is at least ``PinvPolicy.guard_rcond`` (default 1e-8: ``cond_2(D A) <~
   1e8``, ``cond_2 <= m / rc``), and
2. the SVD's truncation (``rtol``, ``atol``) provably keeps every singular value, so that both
   define the same pseudo-inverse and the same ranks: for a block of ``k`` rows (all of ``A``;
   for the law, ``J1`` and ``J_s = I~_bm P``, the trailing rows projected on the null space of
   the leading ones) with the diagonal block ``R_b`` of ``R`` (``D_b J1 = R_11^T Q_1^T``,
   ``D_b J_s = R_22^T Q_2^T``; ``R_b^{-1}`` is the same block of ``R^{-1}``),
   ``cond_2 <= (max d / min d) k |R_b|_1 |R_b^{-1}|_1`` (``|X|_2 <= sqrt(k) |X|_1``) must stay
   below ``1 / rtol``, and ``sigma_min >= 1 / (sqrt(k) |R_b^{-1}|_1 max d)`` above ``atol``.
   The row scales matter: a 10-feature ``J1`` mixes [px] and [px^2] rows (``max d / min d`` up
   to 60; 1.3e5 with the orientation row), so a matrix well conditioned after equilibration
   can have ``cond(J1) > 1e10``, where the SVD truncates; without this bound, ``rc >= 1e-6``
   alone accepted 10 of 891 matrices (below) on which the SVD truncates (``rc >= 1e-8``: 35
   of 1,114), with it none (1,052 accepted at 1e-8).

Otherwise the caller falls back to :func:`svd_pinv`. Measured (session 7, issue 13, ``python
tools/pinv_accuracy.py``): ``[J1; I~_bm]`` of 10-feature laws against a 60-digit ``decimal``
reference ``A^+ = A^T (A A^T)^{-1}`` (``mu = sqrt(det(A A^T) / det(J1 J1^T))``). 14,935 law
evaluations of short plans on the hard scenarios (random-joints, mu-wall, near-singularity,
mu-wall-depth, border-*, four of them with the orientation feature) have ``rc >= 4.6e-6``
except on border-both (down to 1.5e-8, ``cond_2(D A) = 3.9e7``); 781 of them compared (the
worst conditioned and a sample), and 810 synthetic ones made from 30 of them (the smallest
singular value of ``D A`` lowered, a ``J1`` row made nearly parallel to another, an
``I~_bm`` row brought near the row space of ``J1``; ``cond`` 1e4 to 1e12). Largest errors
per decade of ``rc`` (``[x, 10 x)``; the first row ``rc >= 1e-4``), QR / SVD, where the SVD
truncates nothing:

=======  =================  ====================  ===================  =================
``rc``   ``J_r`` rel.       ``|I~_bm J_r|`` rel.  ``|J1 J_r - I|``     ``mu`` rel.
=======  =================  ====================  ===================  =================
1e-4     1.2e-15 / 2.5e-13  1.1e-16 / 1.2e-15     1.8e-11 / 1.4e-10    2.7e-15 / 3.8e-15
1e-5     4.8e-12 / 2.2e-11  9.1e-15 / 7.0e-12     2.0e-07 / 2.6e-05    3.3e-12 / 6.4e-12
1e-6     4.2e-11 / 2.1e-10  1.4e-14 / 8.9e-11     1.3e-08 / 1.7e-03    2.7e-11 / 1.0e-10
1e-7     5.8e-10 / 3.1e-09  3.0e-14 / 1.7e-09     5.7e-08 / 1.3e-01    3.1e-10 / 1.2e-09
1e-8     4.1e-09 / 1.9e-08  4.2e-14 / 6.1e-09     1.8e-06 / 1.8e+01    2.2e-09 / 1.4e-08
1e-9     4.9e-08 / 2.5e-07  1.2e-13 / 1.4e-07     9.3e-06 / 1.7e+03    2.4e-08 / 8.9e-08
1e-10    1.0e-06 / 3.2e-06  3.7e-14 / 9.0e-07     1.2e-04 / 1.7e+05    3.2e-07 / 3.0e-07
1e-11    1.2e-06 / 5.4e-06  7.0e-14 / 3.4e-06     7.7e-04 / 3.8e+07    8.7e-07 / 1.4e-06
=======  =================  ====================  ===================  =================

The QR answer is as accurate as the SVD's at every conditioning measured (``J_r`` and ``mu``
within the same bound, 2-5x smaller), and keeps both tasks where the SVD's two-step solution
loses them (``J_s^+`` amplifies the rounding of ``P``: the base rotation and the task
residual grow with ``cond`` for the SVD only). The errors of both grow as ``eps cond``, so
``guard_rcond = 1e-8`` is chosen with a margin of 1,000 in ``rc`` below the last decade
measured where QR is still at least as accurate (1e-11); there ``J_r`` is within ~4e-9 of the
exact one (whether the SVD would truncate is guard 2's question, not left to a margin). The
old guard 1e-5 sent 2,424 of random-joints' 3,132 evaluations (``rc`` 4.6e-6 to 1e-5) to the
SVD.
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
            smallest reciprocal 1-norm condition number of the equilibrated matrix's ``R`` for
            which the QR fast path is used instead of the SVD (and only where the SVD's
            truncation would keep every singular value).
    """

    rtol: float = 1e-10
    atol: float = 1e-300
    damping: float = 0.0
    guard_rcond: float = 1e-8

    def __post_init__(self) -> None:
        for name in ("rtol", "atol", "damping", "guard_rcond"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise OptionsError(f"PinvPolicy.{name} must be finite and >= 0, got {value}")

    @property
    def qr_guards(self) -> tuple[float, float, float]:
        """``(guard_rcond, rtol, atol)``: what the QR kernel checks before it answers."""
        return self.guard_rcond, self.rtol, self.atol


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
    ok, A_pinv, r, d = _qr_pinv(A, *policy.qr_guards, A.shape[0])
    return (A_pinv, r, d) if ok else None
