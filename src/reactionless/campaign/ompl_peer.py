"""OMPL's control planners on this project's problem: a run kind (``kind = "ompl"``) of the one
campaign harness (``docs/campaigns.md``, "OMPL peers"; the ``[peers]`` extra, ``ompl``).

The problem OMPL is given is ours, with nothing re-implemented:

* **state**: a compound state, the scaled features ``z = S s`` (weight 1: OMPL's distance is
  the feature distance our planner uses) and the configuration ``q`` (weight 0: carried along,
  it is what propagation needs). Feature bounds: each camera's image for centroids and corners,
  ``[min, max]`` of the initial and desired areas (our sampler's), orientations likewise;
* **control**: a desired scaled feature velocity ``z_dot`` [scaled px/s], each component in
  ``[-control_bound, control_bound]``, held for ``min_steps .. max_steps`` steps of ``dt``;
* **propagation**: one step of ``dt`` is :func:`reactionless.planner.extension.integrate_step`,
  the planner's own extension step (the reactionless law, eqs. 7-8, RK4 on the manifold, every
  stage checked, the joint-rate limits). A step that fails leaves a NaN state, which the
  validity checker rejects;
* **validity**: :meth:`reactionless.planner.constraints.Constraints.check` (joint limits, field
  of view, ``mu >= mu_min``, a regular law, finite numbers) at the state's configuration;
* **goal**: ``|z - z_d| < radius`` (:class:`ompl.base.GoalSampleableRegion`; a goal sample is
  ``z_d``, so that goal-biased planners aim at it).

The solution path is replayed control by control through the same extension step from the
start (bit for bit the path's states) into a :class:`PlanResult`, which the campaign verifies
like any plan. OMPL paths end moving (there is no settling to rest): a path that reaches the
goal radius has status ``unsettled``. ``ompl`` is imported only when a run starts.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from reactionless.errors import CampaignError

__all__ = ["PLANNERS", "UNAVAILABLE", "OmplSettings", "OmplProblem", "plan_ompl", "need_ompl"]

#: The control planners of ompl 2.0.1's Python bindings that can be constructed.
PLANNERS = ("RRT", "KPIECE1", "EST")
#: Planners of OMPL's control module that the bindings of ompl 2.0.1 cannot construct.
UNAVAILABLE = {
    "SST": "ompl 2.0.1's bindings define no constructor for ompl.control.SST",
    "PDST": "ompl 2.0.1's bindings define no constructor for ompl.control.PDST",
}
EXTRA_HINT = "pip install 'reactionless[peers]'"
#: width of the configuration's bounds above the start (OMPL's samples are feature targets)
Q_WIDTH = 1e-9


def need_ompl() -> Any:
    """The ``ompl`` modules ``(base, control, util)``, or a one-line :class:`CampaignError`
    naming the extra."""
    try:
        import ompl.base as ob
        import ompl.control as oc
        import ompl.util as ou
    except ImportError as exc:
        raise CampaignError(f"OMPL peers need ompl: {EXTRA_HINT}") from exc
    return ob, oc, ou


@dataclass(frozen=True)
class OmplSettings:
    """The OMPL side of a run (a spec's ``ompl`` table).

    Attributes:
        planner: one of :data:`PLANNERS`.
        goal_bias: RRT's goal bias (the bindings expose no setter for KPIECE1's and EST's: they
            keep OMPL's defaults, 0.05).
        control_bound: bound of each component of the control ``z_dot`` [scaled px/s].
        min_steps, max_steps: control durations, in propagation steps of ``dt``.
    """

    planner: str = "RRT"
    goal_bias: float = 0.05
    control_bound: float = 20.0
    min_steps: int = 1
    max_steps: int = 10

    @classmethod
    def from_dict(cls, data: Any, fail=None) -> OmplSettings:
        """Validated settings; ``fail(key, message)`` builds the error (default: a
        :class:`CampaignError` naming ``ompl.KEY``)."""
        fail = fail or (lambda k, m: CampaignError(f"{k}: {m}"))
        if not isinstance(data, dict):
            raise fail("ompl", f"expected a table, got {type(data).__name__}")
        names = [f for f in cls.__dataclass_fields__]
        for k in data:
            if k not in names:
                raise fail(f"ompl.{k}", f"unknown key; expected one of {', '.join(names)}")
        d = cls().__dict__ | data
        p = d["planner"]
        if p in UNAVAILABLE:
            raise fail("ompl.planner", f"{p!r}: {UNAVAILABLE[p]}")
        if p not in PLANNERS:
            raise fail("ompl.planner", f"expected one of {', '.join(PLANNERS)}, got {p!r}")
        for k in ("goal_bias", "control_bound"):
            v = d[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise fail(f"ompl.{k}", f"expected a finite number, got {v!r}")
        if not 0.0 <= d["goal_bias"] <= 1.0:
            raise fail("ompl.goal_bias", f"expected 0 <= goal_bias <= 1, got {d['goal_bias']!r}")
        if d["control_bound"] <= 0:
            raise fail("ompl.control_bound", f"expected > 0, got {d['control_bound']!r}")
        for k in ("min_steps", "max_steps"):
            v = d[k]
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise fail(f"ompl.{k}", f"expected an integer >= 1, got {v!r}")
        if d["max_steps"] < d["min_steps"]:
            raise fail("ompl.max_steps", f"expected >= min_steps = {d['min_steps']}")
        return cls(
            str(p), float(d["goal_bias"]), float(d["control_bound"]), d["min_steps"], d["max_steps"]
        )

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def feature_box(system, st0, s_d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the raw features (m,): the image for centroids and corners [px], the initial
    and desired areas [px^2] and orientations [rad] (padded as our sampler pads them)."""
    from reactionless.planner.sampling import ANGLE_PAD

    lo, hi = [], []
    for sl, m, obs in zip(system.camera_slices(), system.mounts, st0.observations, strict=True):
        s_i, s_dc = st0.features[sl], s_d[sl]
        blo = [-0.5, -0.5, min(s_i[2], s_dc[2])]
        bhi = [m.camera.width - 0.5, m.camera.height - 0.5, max(s_i[2], s_dc[2])]
        spec = obs.spec
        for j in range(3, sl.stop - sl.start):
            if j == spec.alpha_index:
                blo.append(min(s_i[j], s_dc[j]) - ANGLE_PAD)
                bhi.append(max(s_i[j], s_dc[j]) + ANGLE_PAD)
            else:  # a corner coordinate (u, then v)
                first = spec.corner_index is not None and j == spec.corner_index
                blo.append(-0.5)
                bhi.append((m.camera.width if first else m.camera.height) - 0.5)
        lo += blo
        hi += bhi
    return np.array(lo, float), np.array(hi, float)


#: states whose evaluation :class:`OmplProblem` keeps (a few kB each)
CACHE_SIZE = 100_000


class _Node(NamedTuple):
    """The reactionless map at a state (``J_r`` (n, m), ``B_r`` (6, m)), its raw features and
    the constraint it violates ("" when valid)."""

    J_r: np.ndarray
    B_r: np.ndarray
    features: np.ndarray
    cause: str


class OmplProblem:
    """Our problem in OMPL's terms (module docstring): space, propagator, validity checker,
    goal. ``propagate`` and ``is_valid`` work on any object indexable as the compound state
    (``state[0][i]`` features, ``state[1][i]`` configuration), so they are tested without OMPL.
    """

    def __init__(self, system, options, q_init: np.ndarray, s_d: np.ndarray):
        from reactionless.planner.constraints import Constraints
        from reactionless.vision import feature_scale

        self.system, self.options = system, options
        self.constraints = Constraints(system, options)
        self.s_d = np.asarray(s_d, float)
        self.S = feature_scale(self.s_d, system.specs)
        self.z_d = self.S * self.s_d
        self.q_init = np.asarray(q_init, float)
        self.m, self.nq = system.m, system.robot.nq
        self._cache: dict[bytes, Any] = {}
        self.propagations = 0
        self.law_evaluations = 0
        self.valid_states = 0
        self.rejections: dict[str, int] = {}
        self.best_distance = math.inf

    # -- state access --------------------------------------------------------------------------
    def read(self, state) -> tuple[np.ndarray, np.ndarray]:
        """``(z, q)`` of a state."""
        zs, qs = state[0], state[1]
        z = np.array([zs[i] for i in range(self.m)])
        return z, np.array([qs[i] for i in range(self.nq)])

    def write(self, state, z: np.ndarray, q: np.ndarray) -> None:
        zs, qs = state[0], state[1]
        for i in range(self.m):
            zs[i] = float(z[i])
        for i in range(self.nq):
            qs[i] = float(q[i])

    def node(self, q: np.ndarray, st=None) -> _Node:
        """What propagation and validity need of the state at ``q``, cached (propagation
        evaluates the state it reaches anyway): ``st`` is that evaluation when known."""
        key = q.tobytes()
        n = self._cache.get(key)
        if n is None:
            if len(self._cache) >= CACHE_SIZE:
                self._cache.clear()
            st = self.system.evaluate(q) if st is None else st
            cause = self.constraints.check(st) or ""
            n = self._cache[key] = _Node(st.law.J_r, st.B_r, st.features, cause)
        return n

    # -- OMPL's callbacks ----------------------------------------------------------------------
    def step(self, q: np.ndarray, zdot: np.ndarray, dt: float):
        """One step of ``dt`` [s] from ``q`` holding the scaled feature rate ``zdot``: the
        planner's extension step (:func:`integrate_step`, no self-motion)."""
        from reactionless.planner.extension import integrate_step

        o = self.options
        n = self.node(q)
        return integrate_step(
            self.system,
            self.constraints,
            q,
            n.J_r,
            n.B_r,
            zdot / self.S,
            dt,
            o.substeps,
            n.features,
            integrator=o.integrator,
        )

    def propagate(self, start, control, duration: float, result) -> None:
        """OMPL's state propagator: one step of ``duration`` with the control ``z_dot``."""
        self.propagations += 1
        _, q = self.read(start)
        zdot = np.array([control[i] for i in range(self.m)])
        nan = np.full(self.m, np.nan)
        if not np.isfinite(q).all():
            self.write(result, nan, np.full(self.nq, np.nan))
            return
        step = self.step(q, zdot, duration)
        self.law_evaluations += step.evaluations
        if not step.ok:
            self.rejections[step.cause] = self.rejections.get(step.cause, 0) + 1
            self.write(result, nan, np.full(self.nq, np.nan))
            return
        end = step.end
        self.node(end.q, end.state)
        self.write(result, self.S * end.state.features, end.q)

    def is_valid(self, state) -> bool:
        """OMPL's validity checker: our constraints at the state's configuration."""
        z, q = self.read(state)
        if not (np.isfinite(q).all() and np.isfinite(z).all()):
            return False
        from reactionless.errors import ReactionlessError

        try:
            cause = self.node(q).cause  # Constraints.check at q
        except ReactionlessError:
            self.rejections["numerical"] = self.rejections.get("numerical", 0) + 1
            return False
        if cause:
            self.rejections[cause] = self.rejections.get(cause, 0) + 1
            return False
        self.valid_states += 1
        self.best_distance = min(self.best_distance, self.distance(z))
        return True

    def distance(self, z: np.ndarray) -> float:
        """Scaled feature distance to the goal [scaled px]."""
        return float(np.linalg.norm(z - self.z_d))

    # -- OMPL's objects -------------------------------------------------------------------------
    def setup(self, settings: OmplSettings):
        """``(SimpleSetup, goal)`` of this problem with ``settings`` (imports ``ompl``)."""
        ob, oc, _ = need_ompl()
        st0 = self.system.evaluate(self.q_init)
        lo, hi = feature_box(self.system, st0, self.s_d)
        zlo, zhi = np.minimum(self.S * lo, self.S * hi), np.maximum(self.S * lo, self.S * hi)
        # the configuration's bounds are the start (OMPL needs a positive width): OMPL's samples
        # are targets in feature space; propagation carries the configuration (module docstring)
        qlo, qhi = self.q_init, self.q_init + Q_WIDTH
        space = ob.CompoundStateSpace()
        for dim, low, high, weight in ((self.m, zlo, zhi, 1.0), (self.nq, qlo, qhi, 0.0)):
            sub = ob.RealVectorStateSpace(dim)
            b = ob.RealVectorBounds(dim)
            for i in range(dim):
                b.setLow(i, float(low[i]))
                b.setHigh(i, float(high[i]))
            sub.setBounds(b)
            space.addSubspace(sub, weight)
        space.registerDefaultProjection(ob.SubspaceProjectionEvaluator(space, 0))
        cspace = oc.RealVectorControlSpace(space, self.m)
        cb = ob.RealVectorBounds(self.m)
        cb.setLow(-settings.control_bound)
        cb.setHigh(settings.control_bound)
        cspace.setBounds(cb)
        ss = oc.SimpleSetup(cspace)
        ss.setStatePropagator(self.propagate)
        ss.setStateValidityChecker(self.is_valid)
        si = ss.getSpaceInformation()
        si.setPropagationStepSize(self.options.dt)
        si.setMinMaxControlDuration(settings.min_steps, settings.max_steps)
        start = space.allocState()
        self.write(start, self.S * st0.features, self.q_init)
        ss.addStartState(start)
        goal = _goal_class(ob)(si, self)
        ss.setGoal(goal)
        planner = getattr(oc, settings.planner)(si)
        if settings.planner == "RRT":
            planner.setGoalBias(settings.goal_bias)
        ss.setPlanner(planner)
        ss.setup()
        # keep the Python objects alive as long as the setup
        ss._keep = (space, cspace, start, goal, planner)  # type: ignore[attr-defined]
        return ss, goal

    def controls(self, path) -> list[tuple[np.ndarray, int]]:
        """``[(z_dot, steps), ...]`` of an OMPL control path."""
        out = []
        for i in range(path.getControlCount()):
            c = path.getControl(i)
            steps = int(round(path.getControlDuration(i) / self.options.dt))
            out.append((np.array([c[j] for j in range(self.m)]), steps))
        return out


def _goal_class(ob):
    class FeatureGoal(ob.GoalSampleableRegion):
        """``|z - z_d| < radius`` [scaled px]; a goal sample is ``z_d`` (with the start's
        configuration, which OMPL's weight-0 distance ignores)."""

        def __init__(self, si, problem: OmplProblem):
            super().__init__(si)
            self.problem = problem
            self.setThreshold(problem.options.radius)

        def distanceGoal(self, state) -> float:
            return self.problem.distance(self.problem.read(state)[0])

        def sampleGoal(self, state) -> None:
            self.problem.write(state, self.problem.z_d, self.problem.q_init)

        def maxSampleCount(self) -> int:
            return 1

    return FeatureGoal


def replay(problem: OmplProblem, controls: list[tuple[np.ndarray, int]]):
    """The trajectory of ``controls`` from the start through the extension step (the
    propagation's operations, so the same states), or ``(None, cause)`` when a step fails."""
    from reactionless.planner.result import Trajectory

    system, o, S = problem.system, problem.options, problem.S
    st = system.evaluate(problem.q_init)
    nv = system.robot.nv
    qs, vs, ves = [problem.q_init.copy()], [np.zeros(nv)], [np.zeros(nv)]
    feats, zdots, mus = [st.features], [np.zeros(system.m)], [st.mu]
    q = problem.q_init
    for zdot, steps in controls:
        for _ in range(steps):
            step = problem.step(q, zdot, o.dt)
            if not step.ok:
                return None, step.cause
            for r in step.rows:
                qs.append(r.q)
                vs.append(r.v)
                ves.append(r.v_end)
                feats.append(r.state.features)
                zdots.append(zdot / S)
                mus.append(r.state.mu)
            q = step.end.q
    n = len(qs)
    traj = Trajectory(
        time=np.arange(n) * (o.dt / o.substeps),
        q=np.array(qs),
        v=np.array(vs),
        features=np.array(feats),
        feature_velocities=np.array(zdots),
        mu=np.array(mus),
        settle_from=n,
        v_end=np.array(ves),
    )
    return traj, ""


def plan_ompl(system, options, q_init, s_d, seed: int, settings: OmplSettings):
    """Solve with OMPL's ``settings.planner`` within ``options.time_limit`` (stop at the first
    exact solution) and return a :class:`PlanResult` (its ``stats.wall_time_s``: the time to
    the first solution, or the budget). OMPL's RNG is seeded with ``seed + 1`` (OMPL turns a
    seed 0 into 1): in a fresh process, before any random number (docs/campaigns.md)."""
    from reactionless.planner.result import REJECTION_CAUSES, Outcome, PlanResult, PlanStats

    ob, oc, ou = need_ompl()
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed) + 1)
    problem = OmplProblem(system, options, q_init, s_d)
    t0 = time.perf_counter()
    ss, _ = problem.setup(settings)
    pdef = ss.getProblemDefinition()
    limit = options.time_limit if math.isfinite(options.time_limit) else 1e9
    ptc = ob.plannerOrTerminationCondition(
        ob.timedPlannerTerminationCondition(float(limit)),
        ob.exactSolnPlannerTerminationCondition(pdef),
    )
    ss.solve(ptc)
    wall = time.perf_counter() - t0
    exact = bool(ss.haveExactSolutionPath())
    path = ss.getSolutionPath() if ss.haveSolutionPath() else None
    controls = problem.controls(path) if path is not None else []
    traj, cause = replay(problem, controls)
    if traj is not None and path is not None:  # the replay is OMPL's path, bit for bit
        last = problem.read(path.getState(path.getStateCount() - 1))[1]
        if not np.array_equal(last, traj.q[-1]):
            traj, cause = None, "its end differs from OMPL's last state"
    if traj is None:  # cannot happen for a path OMPL built from our propagator
        traj, _ = replay(problem, [])
        outcome = Outcome("failure", f"the solution path does not replay: {cause}")
    elif exact:
        outcome = Outcome(
            "unsettled",
            f"{settings.planner} reached the goal radius after {problem.propagations} "
            "propagation steps; an OMPL path ends moving (no settling to rest)",
        )
    else:
        outcome = Outcome(
            "failure",
            f"time budget exhausted ({options.time_limit:g} s, {problem.propagations} "
            "propagation steps)",
        )
    rej = dict.fromkeys(REJECTION_CAUSES, 0)
    for k, v in problem.rejections.items():
        rej[k] = rej.get(k, 0) + v
    stats = PlanStats(
        iterations=problem.propagations,
        nodes=problem.valid_states,
        wall_time_s=wall,
        rejections=rej,
        root_only=0,
        goal_iterations=0,
        settle_steps=0,
        best_distance=problem.best_distance,
        max_feature_drift=0.0,
        min_mu=float(traj.mu.min()),
        law_evaluations=problem.law_evaluations,
    )
    return PlanResult(
        outcome, traj, stats, problem.s_d.copy(), system.feature_names, problem.S, seed, {}
    )
