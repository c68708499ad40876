"""One extension step shared by the RRT, the settling and the direct servo: hold a feature rate
``s_dot`` for ``dt``, turn it into reactionless joint rates (eq. 7) and a zero-momentum base twist
(eq. 8), integrate on the manifold, and validate every (sub)step against the constraints.

Integrators (planner option ``integrator``):

* ``"rk4"`` (default): the reactionless motion ``q' = f(q) = [B_r(q); J_r(q)] s_dot`` (base twist
  in the base frame, eq. 8; joint rates, eq. 7) is integrated over each (sub)step of length ``h``
  by the fourth-order commutator-free Lie-group method of Celledoni, Marthinsen and Owren (CF4)
  on SE(3) x R^n, with ``exp`` the group exponential (``pin.integrate``: ``exp6`` on the base,
  addition on the joints)::

      F1 = f(q0)                        (the start node's map: stored, no new evaluation)
      Y2 = q0 exp(h/2 F1),              F2 = f(Y2)
      Y3 = q0 exp(h/2 F2),              F3 = f(Y3)
      Y4 = Y2 exp(h (F3 - F1/2)),       F4 = f(Y4)
      q1 = q0 exp(h (F1/4 + (F2 + F3)/6 - F4/12)) exp(h (-F1/12 + (F2 + F3)/6 + F4/4))

  On the joint angles (an abelian group) this is exactly the classical Runge-Kutta 4 method.
  The end state ``q1`` is evaluated anyway for the constraints; its map is the next step's
  ``F1`` (first-same-as-last), so a step costs 4 evaluations of the law (3 stages + the end).
  Every node is then a state of the continuous reactionless motion to O(h^4). Every stage
  must satisfy the constraints too (rate limits, ``mu >= mu_min``, ...): a step whose stages
  pass near a singularity is rejected (its stage rates blow up and the step is no accurate
  sample of the motion; measured: 0.64 rad off the fine solution, 1.7e-3 rad executed drift).
* ``"euler"``: the paper's step ``q1 = q0 exp(h F1)`` (1 evaluation, the end state).

Each :class:`Substep` carries the velocity at both ends of its interval, ``f(q0)`` and
``f(q1)`` with the same held ``s_dot`` (equal for ``"euler"``, whose rates are held): the plan
file's continuous representation (docs/plan-file.md).

Results are typed: :class:`Step` (the integrated substeps, or the violated constraint) from
:func:`integrate_step`, and :class:`Extension` (the new tree node, or why there is none) from the
planner's extension of a node.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from reactionless.errors import ConfigurationError, NumericalError
from reactionless.planner.constraints import Constraints
from reactionless.robot.hermite import interval_base_rotation
from reactionless.servo import EyeInHandSystem, SystemState, reactionless_velocity

__all__ = [
    "INTEGRATORS",
    "Extension",
    "StageRejected",
    "Step",
    "Substep",
    "integrate_step",
    "law_step",
]

#: Integration methods of one extension (planner option ``integrator``).
INTEGRATORS = ("rk4", "euler")


@dataclass(frozen=True, eq=False)
class Substep:
    """One integrated part of a step.

    Attributes:
        q: configuration reached at the end of the substep (nq,).
        v: velocity ``[v_b; theta_dot]`` (nv,) at the start of the substep (base frame twist);
            for ``"euler"`` the velocity held during the substep.
        state: the system evaluated at ``q`` (valid under every constraint).
        v_end: velocity at the end of the substep, ``f(q)`` with the same feature rate
            (``v`` itself for ``"euler"``).
    """

    q: np.ndarray
    v: np.ndarray
    state: SystemState
    v_end: np.ndarray


@dataclass(frozen=True, eq=False)
class Step:
    """What :func:`integrate_step` returns: every substep when ``ok``, else the ``cause`` (one of
    :data:`~reactionless.planner.constraints.CAUSES`) and no rows. ``evaluations``: how many
    times the law was evaluated (system evaluations, the rejected step's included).
    ``rotation`` (3,) [rad, base frame]: the base rotation the plan's cubic Hermite executes
    over the whole step, the sum over its substeps of
    :func:`~reactionless.robot.hermite.interval_base_rotation` (``None`` unless asked for with
    ``track_rotation``, or when ``max_rotation`` computed it anyway)."""

    rows: tuple[Substep, ...] = ()
    cause: str = ""
    evaluations: int = 0
    rotation: np.ndarray | None = None

    @property
    def ok(self) -> bool:
        return not self.cause

    @property
    def end(self) -> Substep:
        """The last substep (the configuration at the end of the whole step)."""
        return self.rows[-1]


@dataclass(frozen=True)
class Extension:
    """Outcome of extending a tree node: the new node's index when ``ok``, else ``node == -1``
    and the rejection ``cause`` (a key of the planner's rejection counters)."""

    node: int = -1
    cause: str = ""

    @property
    def ok(self) -> bool:
        return self.node >= 0


class StageRejected(Exception):
    """A stage of :func:`law_step` violates ``cause``; ``evaluations`` spent so far."""

    def __init__(self, cause: str, evaluations: int):
        super().__init__(cause)
        self.cause, self.evaluations = cause, evaluations


def law_step(
    system: EyeInHandSystem,
    q0: np.ndarray,
    v0: np.ndarray,
    sdot: np.ndarray,
    h: float,
    reference: np.ndarray | None = None,
    integrator: str = "rk4",
    constraints: Constraints | None = None,
    extra_at: Callable[[SystemState], np.ndarray | None] | None = None,
) -> tuple[np.ndarray, int]:
    """One step of ``h`` [s] of the reactionless motion from ``q0`` with the held raw feature
    rate ``sdot``, ``v0 = f(q0)`` given (see the module docstring for the methods). Returns the
    end configuration and the number of law evaluations spent (0 for ``"euler"``, 3 stages for
    ``"rk4"``; the end state is not evaluated here).

    With ``constraints``, every stage must satisfy them too (its state and its joint rates):
    a step whose stages pass near a singularity is not an accurate sample of the continuous
    motion (the stage rates blow up), so it is rejected like an invalid end state, by raising
    :class:`StageRejected`. Raises :class:`NumericalError` when a stage is not finite or its map
    cannot be evaluated. ``extra_at(state)``: a velocity (the planner's self-motion) added to
    the law at every stage, as :func:`integrate_step` adds it at the start and the end."""
    robot = system.robot
    if integrator == "euler":
        return robot.integrate(q0, v0, h), 0
    count = 0

    def f(q: np.ndarray) -> np.ndarray:
        nonlocal count
        if constraints is not None and not constraints.joints_ok(q[7:]):
            raise StageRejected("joint_limit", count)  # the first check, before evaluating
        count += 1
        try:
            st = system.evaluate(q, reference)
        except ConfigurationError as exc:  # a non-finite stage configuration
            raise NumericalError("non-finite stage configuration") from exc
        v = reactionless_velocity(st.law.J_r, st.B_r, sdot)
        add = extra_at(st) if extra_at is not None else None
        if add is not None:
            v = v + add
        if not math.isfinite(v.sum()):  # a sum is finite iff every term is (or it overflows)
            raise NumericalError("non-finite stage velocity")
        if constraints is not None:
            cause = constraints.check_evaluated(st) or (
                "" if constraints.rates_ok(v[6:]) else "joint_rate"
            )
            if cause:
                raise StageRejected(cause, count)
        return v

    F1 = v0
    Y2 = robot.integrate(q0, F1, h / 2)
    F2 = f(Y2)
    F3 = f(robot.integrate(q0, F2, h / 2))
    F4 = f(robot.integrate(Y2, F3 - 0.5 * F1, h))
    # the two exponents of the last line of CF4 in one product (module docstring)
    E = _CF4_OUT @ np.stack([F1, F2, F3, F4])
    q1 = robot.integrate(robot.integrate(q0, E[0], h), E[1], h)
    return q1, 3


#: The exponents of CF4's update, ``q1 = q0 exp(h E[0]) exp(h E[1])`` with ``E = W [F1..F4]``.
_CF4_OUT = np.array([[1 / 4, 1 / 6, 1 / 6, -1 / 12], [-1 / 12, 1 / 6, 1 / 6, 1 / 4]])


def integrate_step(
    system: EyeInHandSystem,
    constraints: Constraints,
    q_p: np.ndarray,
    J_r: np.ndarray,
    B_r: np.ndarray,
    sdot: np.ndarray,
    dt: float,
    substeps: int = 1,
    reference: np.ndarray | None = None,
    extra: np.ndarray | None = None,
    extra_at: Callable[[SystemState], np.ndarray | None] | None = None,
    integrator: str = "rk4",
    max_rotation: float = 0.0,
    track_rotation: bool = False,
) -> Step:
    """Integrate ``dt`` [s] from ``q_p`` holding the raw feature rate ``sdot``.

    ``J_r`` (n, m) and ``B_r`` (6, m) are the reactionless map at ``q_p``. With ``substeps = n``
    the step is split in ``n`` equal parts, each integrated by ``integrator`` (:func:`law_step`)
    from the map at its start (the end state of the previous part). Returns a :class:`Step` with
    one row per substep, or with the ``cause`` when a constraint or the numerics fail on the way.
    ``reference``: the raw features at ``q_p``, against which orientation features are unwrapped
    (each substep against the previous one), so that they stay continuous along the motion.
    ``extra`` (nv,) is a velocity added to the first part (the planner's self-motion,
    ``planner/steering.py``) and ``extra_at(state)`` the one added to each later part,
    evaluated at its start. ``max_rotation`` [rad] (> 0, ``"rk4"`` only): a substep whose cubic
    Hermite rotates the base by more than this is rejected with cause ``drift`` (planner option
    ``max_edge_rotation``). ``track_rotation`` (``"rk4"`` only): the step's ``rotation`` is the
    sum of those substep rotations (planner option ``drift_step_share``); ``max_rotation > 0``
    computes them anyway and returns it too.
    """
    h = dt / substeps
    q = q_p
    rows: list[Substep] = []
    evals = 0
    rotate = (max_rotation > 0 or track_rotation) and integrator != "euler"
    rotation = np.zeros(3) if rotate else None
    for k in range(substeps):
        if k > 0:
            st_k = rows[-1].state
            J_r, B_r = st_k.law.J_r, st_k.B_r
            reference = st_k.features
        if k > 0 and integrator != "euler":
            v = rows[-1].v_end  # f at the previous end: the same law, s_dot and extra_at
        else:
            v = reactionless_velocity(J_r, B_r, sdot)
            add = extra if k == 0 else (extra_at(rows[-1].state) if extra_at is not None else None)
            if add is not None:
                v = v + add
        if not math.isfinite(v.sum()):
            return Step(cause="numerical", evaluations=evals)
        if not constraints.rates_ok(v[6:]):
            return Step(cause="joint_rate", evaluations=evals)
        try:
            q, n_eval = law_step(
                system, q, v, sdot, h, reference, integrator, constraints, extra_at
            )
        except StageRejected as exc:
            return Step(cause=exc.cause, evaluations=evals + exc.evaluations)
        except NumericalError:
            return Step(cause="numerical", evaluations=evals + 3)
        evals += n_eval
        if not math.isfinite(q.sum()):
            return Step(cause="numerical", evaluations=evals)
        if not constraints.joints_ok(q[7:]):
            return Step(cause="joint_limit", evaluations=evals)
        evals += 1
        try:
            st = system.evaluate(q, reference)
        except NumericalError:
            return Step(cause="numerical", evaluations=evals)
        cause = constraints.check_evaluated(st)  # the joint limits were checked above
        if cause:
            return Step(cause=cause, evaluations=evals)
        if integrator == "euler":
            v_end = v
        else:
            v_end = reactionless_velocity(st.law.J_r, st.B_r, sdot)
            add = extra_at(st) if extra_at is not None else None
            if add is not None:
                v_end = v_end + add
        if not constraints.rates_ok(v_end[6:]):
            return Step(cause="joint_rate", evaluations=evals)
        if rotation is not None:
            q_start = rows[-1].q if rows else q_p
            d = interval_base_rotation(system.robot, q_start[7:], q[7:], v[6:], v_end[6:], h)
            if max_rotation > 0 and math.sqrt(d @ d) > max_rotation:
                return Step(cause="drift", evaluations=evals)
            rotation += d
        rows.append(Substep(q, v, st, v_end))
    return Step(tuple(rows), evaluations=evals, rotation=rotation)
