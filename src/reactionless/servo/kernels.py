"""The compiled kernels of the servo layer (issue 13; :mod:`reactionless.jit`): the QR
pseudo-inverse of ``pinv.py`` (its docstring: the method and the guard), and the law's fast
path, the block products ``J1 = L_m J_g`` and a system's whole law in one call
(``reactionless.py``). One file, because a kernel calls only kernels of its own file (numba's
cache is invalidated per source file; ``vision/kernels.py``).
"""

from __future__ import annotations

import math

import numpy as np

from reactionless.jit import kernel


@kernel
def _qr_pinv(
    A: np.ndarray, guard: float, rtol: float, atol: float, split: int
) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`qr_pinv` as ``(ok, A_pinv, r, d)``: Householder QR of ``T = (D A)^T`` (n, m)
    (LAPACK's ``dgeqr2`` reflectors: ``beta = -sign(alpha) |x|``), the exact 1-norm reciprocal
    condition number ``rc = 1 / (|R|_1 |R^{-1}|_1)`` of ``R`` (LAPACK's ``dtrcon`` estimates the
    same number from below: the guard is at least as strict) from the explicit ``R^{-1}``, and
    ``A^+ = Q R^{-T} D``. ``ok`` false where ``rc < guard``, where the SVD's truncation
    (``rtol``, ``atol``) might drop a singular value of the rows ``[0, split)`` or of the rows
    ``[split, m)`` projected on the null space of the first ones (bounds from the 1-norms of
    the block's ``R`` and ``R^{-1}`` and its row scales: pinv.py's docstring), where a row is
    zero or ``A`` is not finite (the other outputs are then meaningless)."""
    m, n = A.shape
    A_pinv = np.zeros((n, m))
    rdiag = np.zeros(m)
    d = np.empty(m)
    T = np.empty((n, m))
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += A[i, j] * A[i, j]
        if not (s > 0.0 and math.isfinite(s)):  # a zero row, NaN or inf
            return False, A_pinv, rdiag, d
        d[i] = 1.0 / math.sqrt(s)
        for j in range(n):
            T[j, i] = A[i, j] * d[i]
    tau = np.zeros(m)
    for j in range(m):  # reflector j annihilates T[j+1:, j]
        xn = 0.0
        for i in range(j + 1, n):
            xn += T[i, j] * T[i, j]
        alpha = T[j, j]
        if xn == 0.0:
            continue  # tau = 0: H_j = I
        beta = -math.copysign(math.sqrt(alpha * alpha + xn), alpha)
        tau[j] = (beta - alpha) / beta
        scale = 1.0 / (alpha - beta)
        for i in range(j + 1, n):
            T[i, j] *= scale
        T[j, j] = beta
        for c in range(j + 1, m):  # H_j T[j:, c], v = [1; T[j+1:, j]]
            w = T[j, c]
            for i in range(j + 1, n):
                w += T[i, j] * T[i, c]
            w *= tau[j]
            T[j, c] -= w
            for i in range(j + 1, n):
                T[i, c] -= w * T[i, j]
    # R^{-1} (upper triangular) by back substitution, and the 1-norms of R and R^{-1}
    Ri = np.zeros((m, m))
    nR = 0.0
    for c in range(m):
        if T[c, c] == 0.0:
            return False, A_pinv, rdiag, d
        rdiag[c] = T[c, c]
        col = 0.0
        for i in range(c + 1):
            col += abs(T[i, c])
        nR = max(nR, col)
    for c in range(m):
        Ri[c, c] = 1.0 / T[c, c]
        for i in range(c - 1, -1, -1):
            t = 0.0
            for k in range(i + 1, c + 1):
                t += T[i, k] * Ri[k, c]
            Ri[i, c] = -t / T[i, i]
    nRi = 0.0
    for c in range(m):
        col = 0.0
        for i in range(c + 1):
            col += abs(Ri[i, c])
        nRi = max(nRi, col)
    rc = 1.0 / (nR * nRi)
    if not rc >= guard:
        return False, A_pinv, rdiag, d
    for lo, hi in ((0, split), (split, m)):  # the SVD's truncation keeps every value
        k = hi - lo
        if k == 0:
            continue
        bR = 0.0  # 1-norms of the diagonal block of R and of R^{-1} (the block's inverse)
        bRi = 0.0
        for c in range(lo, hi):
            a = 0.0
            b = 0.0
            for i in range(lo, c + 1):
                a += abs(T[i, c])
                b += abs(Ri[i, c])
            bR = max(bR, a)
            bRi = max(bRi, b)
        dmax = d[lo:hi].max()
        if not (
            k * rtol * (dmax / d[lo:hi].min()) * bR * bRi < 1.0
            and math.sqrt(k) * bRi * dmax * atol < 1.0
        ):
            return False, A_pinv, rdiag, d
    # Q (n, m) = H_0 ... H_{m-1} [I; 0], then A^+ = Q R^{-T} D
    Q = np.zeros((n, m))
    for j in range(m):
        Q[j, j] = 1.0
    for j in range(m - 1, -1, -1):
        if tau[j] == 0.0:
            continue
        for c in range(j, m):
            w = Q[j, c]
            for i in range(j + 1, n):
                w += T[i, j] * Q[i, c]
            w *= tau[j]
            Q[j, c] -= w
            for i in range(j + 1, n):
                Q[i, c] -= w * T[i, j]
    for i in range(n):
        for c in range(m):
            t = 0.0
            for k in range(c, m):
                t += Q[i, k] * Ri[c, k]
            A_pinv[i, c] = t * d[c]
    return True, A_pinv, rdiag, d


@kernel
def _fast_map(
    J1: np.ndarray, Ibm: np.ndarray, guard: float, rtol: float, atol: float
) -> tuple[bool, np.ndarray, float]:
    """The fast path of :meth:`ReactionlessLaw.map`: ``(ok, J_r (n, m) C order, mu)`` from one
    QR factorisation of ``[J1; I~_bm]`` (:func:`_qr_pinv` with the blocks ``J1`` and
    ``J_s = I~_bm P`` of the law's two SVDs; ``ok`` false where it refuses).
    ``mu = |prod r[m:]| / prod d[m:]`` (module docstring)."""
    m, n = J1.shape
    A = np.empty((m + Ibm.shape[0], n))
    for c in range(n):
        for i in range(m):
            A[i, c] = J1[i, c]
        for i in range(Ibm.shape[0]):
            A[m + i, c] = Ibm[i, c]
    ok, A_pinv, r, d = _qr_pinv(A, guard, rtol, atol, m)
    J_r = np.empty((n, m))
    if not ok:  # (r and d may be unset)
        return False, J_r, 0.0
    for i in range(n):
        for c in range(m):
            J_r[i, c] = A_pinv[i, c]
    num = 1.0
    den = 1.0
    for i in range(m, A.shape[0]):
        num *= r[i]
        den *= d[i]
    return ok, J_r, abs(num) / den


@kernel
def _block_products(L: np.ndarray, starts: np.ndarray, G: np.ndarray) -> np.ndarray:
    """``J1 = L_m J_g`` (m, n) for the block-diagonal ``L_m``: rows ``starts[k]:starts[k + 1]``
    of the stacked interaction rows ``L`` (m, 6) times camera ``k``'s rows ``6k:6k + 6`` of the
    stacked generalized Jacobians ``G`` (6C, n)."""
    n = G.shape[1]
    J1 = np.empty((L.shape[0], n))
    for k in range(starts.shape[0] - 1):
        for i in range(starts[k], starts[k + 1]):
            for c in range(n):
                t = 0.0
                for j in range(6):
                    t += L[i, j] * G[6 * k + j, c]
                J1[i, c] = t
    return J1


@kernel
def _system_law(
    L: np.ndarray,
    starts: np.ndarray,
    G: np.ndarray,
    Ibm: np.ndarray,
    base_map: np.ndarray,
    guard: float,
    rtol: float,
    atol: float,
) -> tuple[np.ndarray, bool, np.ndarray, float, np.ndarray]:
    """``(J1, ok, J_r, mu, B_r)`` of a system at one configuration in one call:
    :func:`_block_products`, :func:`_fast_map` and ``B_r = base_map @ J_r`` (6, m; ``ok``
    false: the fast path refused, ``J_r``, ``mu`` and ``B_r`` are meaningless)."""
    J1 = _block_products(L, starts, G)
    ok, J_r, mu = _fast_map(J1, Ibm, guard, rtol, atol)
    m = J1.shape[0]
    B_r = np.zeros((base_map.shape[0], m))
    if ok:
        for i in range(base_map.shape[0]):
            for c in range(m):
                t = 0.0
                for k in range(base_map.shape[1]):
                    t += base_map[i, k] * J_r[k, c]
                B_r[i, c] = t
    return J1, ok, J_r, mu, B_r


@kernel
def _self_motion(
    J1: np.ndarray, Ibm: np.ndarray
) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray]:
    """``(ok, t, A^+, J1^+)`` for :mod:`reactionless.servo.mu_rate`: the pseudo-inverses of ``A =
    [J1; I~_bm]`` and ``J1`` from :func:`_qr_pinv` without the guard, and the unit self-motion
    ``t`` (n,): the largest column of ``P = I - A^+ A``, normalised and projected once more onto
    the null space. ``ok`` false where a factorisation fails or the null space is empty."""
    m, n = J1.shape
    k = m + Ibm.shape[0]
    A = np.empty((k, n))
    J = np.empty((m, n))
    for c in range(n):
        for i in range(m):
            A[i, c] = J1[i, c]
            J[i, c] = J1[i, c]
        for i in range(Ibm.shape[0]):
            A[m + i, c] = Ibm[i, c]
    ok, Ap, _, _ = _qr_pinv(A, 0.0, 0.0, 0.0, k)  # no guard, no truncation test
    ok1, J1p, _, _ = _qr_pinv(J, 0.0, 0.0, 0.0, m)
    t = np.zeros(n)
    if not (ok and ok1) or k >= n:
        return False, t, Ap, J1p
    best, j = -1.0, 0
    for i in range(n):
        p = 1.0
        for r in range(k):
            p -= Ap[i, r] * A[r, i]
        if p > best:
            best, j = p, i
    if not best > 0.0:
        return False, t, Ap, J1p
    for i in range(n):
        p = 1.0 if i == j else 0.0
        for r in range(k):
            p -= Ap[i, r] * A[r, j]
        t[i] = p
    At = np.zeros(k)  # one refinement: t -= A^+ (A t)
    for r in range(k):
        for c in range(n):
            At[r] += A[r, c] * t[c]
    norm = 0.0
    for i in range(n):
        for r in range(k):
            t[i] -= Ap[i, r] * At[r]
        norm += t[i] * t[i]
    norm = math.sqrt(norm)
    for i in range(n):
        t[i] /= norm
    return math.isfinite(norm) and norm > 0.0, t, Ap, J1p


@kernel
def _log_mu_slope(
    Ap: np.ndarray,
    J1p: np.ndarray,
    L0: np.ndarray,
    L_d: np.ndarray,
    starts: np.ndarray,
    G: np.ndarray,
    G_d: np.ndarray,
    Ibm_d: np.ndarray,
) -> float:
    """``tr(A^+ A_dot) - tr(J1^+ J1_dot)`` with ``J1_dot = L_dot J_g + L J_g_dot`` (block by
    block, :func:`_block_products`) and ``A_dot = [J1_dot; I~_bm_dot]``: the rate of ``log mu``
    (:mod:`reactionless.servo.mu_rate`)."""
    J1_d = _block_products(L_d, starts, G) + _block_products(L0, starts, G_d)
    m, n = J1_d.shape
    s = 0.0
    for i in range(n):
        for r in range(m):
            s += (Ap[i, r] - J1p[i, r]) * J1_d[r, i]
        for r in range(Ibm_d.shape[0]):
            s += Ap[i, m + r] * Ibm_d[r, i]
    return s


@kernel
def _moved_placements(H: np.ndarray, G: np.ndarray, t: np.ndarray, eps: float) -> np.ndarray:
    """The world-from-camera poses ``H`` (k, 4, 4) moved by ``eps`` along the camera twists
    ``xi_k = G_k t`` (LOCAL, ``G`` (6k, n) the stacked generalized Jacobians): ``H_k exp(eps
    xi_k^)`` with the exponential's series to second order (the rest is ``O(eps^3 |xi|^3)``,
    below rounding for the ``eps`` of :mod:`reactionless.servo.mu_rate`)."""
    k = H.shape[0]
    out = np.empty((k, 4, 4))
    X = np.zeros((4, 4))
    for c in range(k):
        xi = np.zeros(6)
        for r in range(6):
            s = 0.0
            for j in range(t.shape[0]):
                s += G[6 * c + r, j] * t[j]
            xi[r] = eps * s
        X[:, :] = 0.0  # the twist matrix [w^ v; 0 0], xi = [v; w]
        X[0, 1], X[0, 2], X[1, 2] = -xi[5], xi[4], -xi[3]
        X[1, 0], X[2, 0], X[2, 1] = xi[5], -xi[4], xi[3]
        X[0, 3], X[1, 3], X[2, 3] = xi[0], xi[1], xi[2]
        E = np.eye(4) + X + 0.5 * (X @ X)
        out[c] = H[c] @ E
    return out
