"""Accuracy of the law's QR fast path against its SVD fallback and a 60-digit reference.

Regenerates the table of ``servo/pinv.py``'s docstring (issue 13): the matrices
``A = [J1; I~_bm]`` of every law evaluation of short plans on the hard scenarios, and synthetic
ones made from them with a chosen conditioning, are solved by the QR kernel (guard off), by the
two truncated SVDs (``ReactionlessLaw`` with a guard no matrix passes) and by a ``decimal``
reference at 60 digits (``A^+ = A^T (A A^T)^{-1}``, exact for full row rank; ``mu =
sqrt(det(A A^T) / det(J1 J1^T))``). Prints, per decade of the guard's ``rc``, the largest
relative error of ``J_r``, the base-rotation residual ``|I~_bm J_r| / (|I~_bm| |J_r|)``, the
task residual ``|J1 J_r - I|`` and the error of ``mu``, then how many matrices each guard
accepts where the SVD truncates (with and without the truncation bound).

    python tools/pinv_accuracy.py [--iterations 150] [--per-scenario 80]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from reactionless.planner import ImageSpaceRRT
from reactionless.scenario import load_scenario
from reactionless.servo.kernels import _fast_map
from reactionless.servo.pinv import PinvPolicy
from reactionless.servo.reactionless import ReactionlessLaw

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference_chain import law_exact  # noqa: E402 (the tests' reference)

SCENARIOS = (
    "hard/random-joints",
    "hard/mu-wall",
    "near-singularity",
    "hard/mu-wall-depth",
    "hard/border-both",
    "hard/border-right",
    "hard/border-both-orientation",
    "hard/border-right-orientation",
    "hard/random-joints-orientation",
    "hard/mu-wall-depth-orientation",
)
SVD = ReactionlessLaw(PinvPolicy(guard_rcond=2.0))  # rc <= 1: never the fast path


def collect(name: str, iterations: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(J1, I~_bm)`` of every ``map_system`` call of a plan of ``name`` (seed 0)."""
    seen: list[tuple[np.ndarray, np.ndarray]] = []
    orig = ReactionlessLaw.map_system

    def spy(self, L, starts, G, Ibm, base_map):
        out = orig(self, L, starts, G, Ibm, base_map)
        seen.append((out[0].copy(), np.array(Ibm, dtype=float)))
        return out

    sc = load_scenario(name)
    opts = replace(sc.options, time_limit=float("inf"), max_iterations=iterations)
    ReactionlessLaw.map_system = spy  # type: ignore[method-assign]
    try:
        ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    finally:
        ReactionlessLaw.map_system = orig  # type: ignore[method-assign]
    return seen


def rcond(J1: np.ndarray, Ibm: np.ndarray) -> float:
    """The guard's ``1 / (|R|_1 |R^-1|_1)`` of the equilibrated ``[J1; I~_bm]``."""
    A = np.concatenate([J1, Ibm])
    R = np.linalg.qr((A / np.linalg.norm(A, axis=1, keepdims=True)).T, mode="r")
    return float(1.0 / (np.abs(R).sum(0).max() * np.abs(np.linalg.inv(R)).sum(0).max()))


def errors(J1, Ibm, J_r, mu, J_ref, mu_ref) -> tuple[float, float, float, float]:
    return (
        float(np.linalg.norm(J_r - J_ref) / np.linalg.norm(J_ref)),
        float(np.linalg.norm(Ibm @ J_r) / (np.linalg.norm(Ibm) * np.linalg.norm(J_r))),
        float(np.linalg.norm(J1 @ J_r - np.eye(J1.shape[0]))),
        abs(mu / mu_ref - 1.0),
    )


def synthetic(J1: np.ndarray, Ibm: np.ndarray, cond: float, rng: np.random.Generator):
    """Three matrices of conditioning ~``cond`` made from a real one: the smallest singular
    value of ``D A`` lowered, ``J1``'s last row nearly parallel to its first, an ``I~_bm`` row
    near the row space of ``J1`` (the reactionless task loses rank)."""
    A = np.concatenate([J1, Ibm])
    m = J1.shape[0]
    d = np.linalg.norm(A, axis=1, keepdims=True)
    U, s, Vt = np.linalg.svd(A / d, full_matrices=False)
    s[-1] = s[0] / cond
    B = (U * s) @ Vt * d
    yield B[:m], B[m:]
    e = rng.normal(size=J1.shape[1])
    e /= np.linalg.norm(e)
    J = J1.copy()
    J[-1] = (
        J[0] * np.linalg.norm(J1[-1]) / np.linalg.norm(J1[0]) + np.linalg.norm(J1[-1]) / cond * e
    )
    yield J, Ibm
    v = rng.normal(size=m) @ J1
    Ib = Ibm.copy()
    Ib[0] = v * np.linalg.norm(Ibm[0]) / np.linalg.norm(v) + np.linalg.norm(Ibm[0]) / cond * e
    yield J1, Ib


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=150, help="plan budget per scenario")
    ap.add_argument("--per-scenario", type=int, default=80, help="real matrices compared")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    real, seeds = [], []
    total = 0
    for name in SCENARIOS:
        seen = collect(name, args.iterations)
        total += len(seen)
        rc = np.array([rcond(*x) for x in seen])
        print(
            f"{name:32s} {len(seen):5d} evaluations, rc >= {rc.min():.1e}, "
            f"{int((rc < 1e-5).sum())} below 1e-5"
        )
        low = np.argsort(rc)[: args.per_scenario // 2]  # the worst conditioned, and a sample
        pick = np.unique(np.concatenate([low, rng.choice(len(seen), args.per_scenario // 2)]))
        real += [seen[i] for i in pick]
        seeds += [seen[i] for i in rng.choice(len(seen), 3, replace=False)]
    synth = [
        x for c in 10.0 ** np.arange(4, 13) for J1, Ibm in seeds for x in synthetic(J1, Ibm, c, rng)
    ]
    print(f"{total} evaluations; compared: {len(real)} real, {len(synth)} synthetic")
    rows = []
    for J1, Ibm in real + synth:
        J_ref, mu_ref = law_exact(J1, Ibm)
        ok, J_q, mu_q = _fast_map(
            np.ascontiguousarray(J1), np.ascontiguousarray(Ibm), 0.0, 0.0, 0.0
        )
        s = SVD.map(J1, Ibm)
        full = (s.primary_rank, s.secondary_rank) == (J1.shape[0], 3)
        q = errors(J1, Ibm, J_q, mu_q, J_ref, mu_ref) if ok else None
        rows.append((rcond(J1, Ibm), full, q, errors(J1, Ibm, s.J_r, s.mu, J_ref, mu_ref), J1, Ibm))
    head = "QR / SVD: J_r rel.       |I~bm J_r|     |J1 J_r - I|       mu rel."
    print(f"rc from     N    trunc | {head}")
    edges = [2.0, *10.0 ** -np.arange(4, 14)]  # rc >= 1e-4, then one decade each
    for hi, lo in zip(edges[:-1], edges[1:], strict=True):
        sel = [r for r in rows if lo <= r[0] < hi]
        ok = [r for r in sel if r[1] and r[2] is not None]
        if not ok:
            print(f"{lo:8.0e} {len(sel):4d} {len(sel):8d} | (the SVD truncates)") if sel else None
            continue
        q, s = np.array([r[2] for r in ok]).max(0), np.array([r[3] for r in ok]).max(0)
        cols = "  ".join(f"{a:7.1e} / {b:7.1e}" for a, b in zip(q, s, strict=True))
        print(f"{lo:8.0e} {len(sel):4d} {len(sel) - len(ok):8d} | {cols}")
    print("accepted where the SVD truncates (synthetic and real), with / without the bound:")
    for guard in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9):
        counts = []
        for rt, at in ((1e-10, 1e-300), (0.0, 0.0)):
            acc = [
                _fast_map(np.ascontiguousarray(r[4]), np.ascontiguousarray(r[5]), guard, rt, at)[0]
                for r in rows
            ]
            counts.append((sum(acc), sum(a and not r[1] for a, r in zip(acc, rows, strict=True))))
        (a1, b1), (a0, b0) = counts
        print(f"  guard {guard:.0e}: {b1} of {a1} accepted / {b0} of {a0} accepted")


if __name__ == "__main__":
    main()
