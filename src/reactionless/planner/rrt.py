"""The image-space RRT for reactionless visual servoing (paper Algorithm 1, DESIGN section 5).

Each iteration: a random goal ``s_r`` (every ``k``-th iteration the desired features ``s_d``),
the parent by the direction and distance criteria (eqs. 1, 2), a new feature velocity by the
local planner (eq. 3), joint rates by the reactionless law at the parent (eq. 7) and the base
twist from zero momentum (eq. 8), one step ``dt`` of integration, then the constraints (joint
limits, singularity index, field of view, finite numbers). The run stops when a new node is within
``r`` of ``s_d`` (then settles to rest and backtracks), or at a budget (failure with the best node
reached), or when asked to stop (interrupted).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from reactionless.errors import ReactionlessError
from reactionless.planner.chains import ChainMemory, ChainProgress
from reactionless.planner.constraints import Constraints
from reactionless.planner.criteria import ParentSelector
from reactionless.planner.drift_speed import drift_bound
from reactionless.planner.extension import Extension, Step, integrate_step
from reactionless.planner.goals import SettleRetry
from reactionless.planner.layout import lay_out
from reactionless.planner.local_planner import local_plan
from reactionless.planner.options import PlannerOptions
from reactionless.planner.refine import path_drift, refine_path, replay_path
from reactionless.planner.result import (
    REJECTION_CAUSES,
    Outcome,
    PlanResult,
    PlanStats,
    Progress,
    Trajectory,
    start_only_result,
)
from reactionless.planner.sampling import FeatureSampler
from reactionless.planner.steering import (
    clearance_velocity,
    faded_climb,
    filter_weak,
    plus,
    view_velocity,
)
from reactionless.planner.tree import Tree, drop_bound, rate_growth
from reactionless.servo import EyeInHandSystem, SystemState
from reactionless.vision import feature_scale

__all__ = [
    "ImageSpaceRRT",
    "Progress",
    "REJECTION_CAUSES",
    "faded_climb",
    "rate_growth",
]


class ImageSpaceRRT:
    """Plans a reactionless visual-servoing path for an :class:`EyeInHandSystem`."""

    def __init__(self, system: EyeInHandSystem, options: PlannerOptions | None = None):
        self.system = system
        self.options = options or PlannerOptions()
        self.constraints = Constraints(system, self.options)
        #: whether extensions carry a self-motion climb (``mu_climb``, ``clearance_climb``)
        self._climbs = self.options.mu_climb > 0 or (
            self.options.clearance_climb > 0 and self.constraints.collision is not None
        )
        self._law_evaluations = 0  # of the current plan() call
        self._view_used = False  # whether the last extension's view-keeping motion acted
        self._slowed: set[int] = set()  # nodes whose step's bound drop_bound lowered (plan())

    def check(self, st: SystemState) -> str | None:
        """Name of the first violated constraint at an evaluated state, or ``None``."""
        return self.constraints.check(st)

    # -- planning -------------------------------------------------------------------------------
    def plan(
        self,
        q_init: np.ndarray,
        s_d: np.ndarray,
        seed: int | np.random.Generator | None = 0,
        progress: Callable[[Progress], None] | None = None,
        should_stop: Callable[[], bool] | None = None,
        progress_every: int = 100,
    ) -> PlanResult:
        """Run Algorithm 1 from ``q_init`` (at rest) to the desired features ``s_d``.

        ``seed`` seeds a ``numpy.random.Generator`` (or is one); the same seed gives the same
        plan. Never raises for planning failures: the outcome says what happened.
        """
        self._law_evaluations = 0
        self._climb_at: tuple[SystemState | None, np.ndarray | None] = (None, None)  # _climb's
        # the budget that connect chains and settling honour too (see _budget_cut)
        self._deadline, self._should_stop, self._cut = 0.0, should_stop, ""
        # with substeps: each node's substeps (q, v, v_end, mu), kept for the result so that
        # building the trajectory evaluates nothing (it used to replay every edge of the path)
        # (and settling steps that moved a corner off the border: _view)
        self._substeps: dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray, float]]] = {}
        self._last: tuple[int, SystemState | None] = (-1, None)  # the last node added, its state
        self._viewed: set[int] = set()  # settling nodes whose step moved a corner off the border
        self._slowed = set()
        self._chains = ChainMemory(self.options.connect_repeat_radius, self.system.robot.n_joints)
        t0 = time.perf_counter()
        o = self.options
        self._deadline = t0 + o.time_limit
        sys_ = self.system
        robot = sys_.robot
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        seed_value = None if isinstance(seed, np.random.Generator) else seed
        s_d = np.asarray(s_d, dtype=float)
        S = feature_scale(s_d, sys_.specs)
        z_d = S * s_d
        self._S, self._z_d = S, z_d  # the goal of this plan (the climb fades near it)
        rej = dict.fromkeys(REJECTION_CAUSES, 0)
        counters = {"root_only": 0, "goal": 0, "settle": 0, "connect": 0}
        tree = Tree(sys_.m, robot.nq, robot.n_joints)

        def finish(outcome: Outcome, last: int, iterations: int) -> PlanResult:
            return self._result(
                outcome, tree, last, iterations, t0, rej, counters, S, s_d, seed_value
            )

        # root
        try:
            st0 = sys_.evaluate(np.asarray(q_init, dtype=float))
        except ReactionlessError as exc:
            root_state = None
            reason = f"invalid start: {exc}"
        else:
            root_state = st0
            bad = self.check(st0)
            reason = f"invalid start: {self.constraints.describe(st0, bad)}" if bad else ""
        if root_state is None or reason:
            if root_state is None:
                return start_only_result(
                    self.system, q_init, s_d, S, Outcome("failure", reason), t0, seed_value
                )
            tree.add(
                -1, S * st0.features, np.zeros(sys_.m), st0.robot.q, st0.law.J_r, st0.B_r, st0.mu
            )
            return finish(Outcome("failure", reason), 0, 0)
        if not np.all(np.isfinite(s_d)) or s_d.shape != (sys_.m,):
            tree.add(
                -1, S * st0.features, np.zeros(sys_.m), st0.robot.q, st0.law.J_r, st0.B_r, st0.mu
            )
            return finish(Outcome("failure", "invalid goal: desired features must be finite"), 0, 0)
        tree.add(
            -1,
            S * st0.features,
            np.zeros(sys_.m),
            st0.robot.q,
            st0.law.J_r,
            st0.B_r,
            st0.mu,
            climb=self._climb(st0),
        )
        sampler = FeatureSampler(
            [m.camera for m in sys_.mounts],
            list(st0.observations),
            [s_d[sl] for sl in sys_.camera_slices()],
            o.image_margin,
        )
        best = 0
        best_d = float(np.linalg.norm(tree.z[0] - z_d))
        if best_d < o.radius:
            return finish(Outcome("success", "start already within the radius of the goal"), 0, 0)
        cos_alpha = math.cos(o.alpha) if o.direction_criterion else None
        selector = ParentSelector()
        limit_goal = o.goal_extensions_per_node
        it = 0
        goal_node, retry = -1, SettleRetry(o.settle_retries)
        outcome: Outcome | None = None
        while True:
            if it >= o.max_iterations:
                outcome = Outcome(
                    "failure", f"iteration budget exhausted ({o.max_iterations} iterations)"
                )
                break
            elapsed = time.perf_counter() - t0
            cut = self._budget_cut(elapsed >= o.time_limit)
            if cut == "time":
                outcome = Outcome("failure", f"time budget exhausted ({o.time_limit:g} s)")
                break
            if cut == "stop":
                outcome = Outcome("interrupted", f"interrupted after {it} iterations")
                break
            if progress is not None and it % progress_every == 0:
                progress(Progress(it, tree.size, best_d, elapsed, o.max_iterations))
            it += 1
            goal = it % o.goal_bias_period == 0
            if goal:
                counters["goal"] += 1
                z_r = z_d
            else:
                z_r = S * sampler.sample(rng)
            n = tree.size
            goal_mask = tree.goal_ext >= limit_goal if (goal and limit_goal > 0) else None
            exclude = retry.exclude(tree, goal_mask)  # and discarded goal attempts
            choice = selector.select(tree, n, z_r, cos_alpha, exclude)
            if choice.root_only:
                counters["root_only"] += 1
            if choice.node < 0:
                rej["no_parent"] += 1
                continue
            p = choice.node
            if goal:
                tree.goal_ext[p] += 1
            ext = self._extend(tree, p, z_r, S)
            if not ext.ok:
                rej[ext.cause] += 1
                continue
            node = ext.node
            d = float(np.linalg.norm(tree.z[node] - z_d))
            if o.connect_steps > 0 and d >= o.radius:
                steps = min(o.connect_steps, o.max_iterations - it)
                start, d0, r0 = node, d, sum(rej.values())
                node, d, used = self._connect(tree, start, d0, z_d, S, rej, steps)
                if d >= o.radius and o.max_joint_rate > 0 and used < steps and not self._cut:
                    # the filtered chain stalled: the speed-bounded law from the same start, or
                    # from its end if no step was rejected there (option connect_handover)
                    if o.connect_handover and sum(rej.values()) == r0:
                        start, d0 = node, d
                    node2, d2, used2 = self._connect(
                        tree, start, d0, z_d, S, rej, steps - used, "scale"
                    )
                    used += used2
                    if d2 < d:
                        node, d = node2, d2
                it += used
                counters["connect"] += used
            if d < best_d:
                best, best_d = node, d
            if d < o.radius:
                settled = self._settle(tree, node, z_d, S, counters) if o.settle else (node, "")
                if retry.ends(self, tree, n, node, settled, counters, it):  # settle_retries
                    goal_node, (last, note), it_goal = node, settled, it
                    break
        if goal_node < 0 and retry.fallback is not None:  # the attempt that ended nearest
            goal_node, last, note, it_goal = retry.restore(counters)
        if goal_node >= 0:
            return finish(Outcome.goal_reached(it_goal, note), last, it)
        assert outcome is not None
        return finish(outcome, best, it)

    def _step(self, q_p, J_r, B_r, sdot, s_p, climb=None, at=None) -> Step:
        o = self.options
        step = integrate_step(
            self.system,
            self.constraints,
            q_p,
            J_r,
            B_r,
            sdot,
            o.dt,
            o.substeps,
            s_p,
            climb,
            at,
            integrator=o.integrator,
            max_rotation=o.max_edge_rotation,
            track_rotation=o.drift_step_share > 0,
        )
        self._law_evaluations += step.evaluations
        return step

    def _climb(self, st: SystemState) -> np.ndarray | None:
        """The self-motion velocity added to extensions from ``st`` (options ``mu_climb`` and
        ``clearance_climb``), faded out near the goal (so the plan still ends at rest)."""
        if self._climb_at[0] is st:  # the end state of a step: its v_end computed it
            return self._climb_at[1]
        o = self.options
        mu = faded_climb(
            self.system,
            st,
            *(self._S, self._z_d, o.mu_climb, o.mu_min, o.climb_profile, self._eval),
            *(o.climb_wall_band, o.climb_wall_ramp),
            o.climb_slope,
        )
        band = (o.clearance_climb, o.min_clearance, o.clearance_home_share)
        clear = clearance_velocity(self.constraints.collision, st, self._S, self._z_d, *band)
        v = plus(mu, clear)
        self._climb_at = (st, v)
        return v

    def _view(self, st: SystemState) -> np.ndarray | None:
        """The settling's view-keeping self-motion at ``st`` (option ``settle_view_band``;
        :func:`~reactionless.planner.steering.view_velocity`); sets
        ``_view_used`` when it acts."""
        o = self.options
        v = view_velocity(self.system, st, o.settle_view_band, o.image_margin)
        if v is not None:
            self._view_used = True
        return v

    def _settle_extra(self, st: SystemState) -> np.ndarray | None:
        """The velocity added to the law at a state of a settling step: climb plus view."""
        climb = self._climb(st) if self._climbs else None
        return plus(climb, self._view(st))

    def _eval(self, q: np.ndarray) -> SystemState:
        """``system.evaluate``, counted in ``law_evaluations`` (the climb's finite difference)."""
        self._law_evaluations += 1
        return self.system.evaluate(q)

    def _extend(
        self,
        tree: Tree,
        p: int,
        z_r: np.ndarray,
        S: np.ndarray,
        mode: str = "filter",
        gain: float = 0.0,
        view: SystemState | None = None,
        settle: bool = False,
    ) -> Extension:
        """Extend the tree from node ``p`` towards ``z_r``: the local planner (eq. 3) with
        ``gain`` (0: the option ``gain``), one integrated step, and the new node when every
        constraint holds. ``view``: the state of node ``p`` when settling keeps the corners off
        the border (``settle_view_band``): its self-motion joins the climb. ``settle``: settling."""
        o = self.options
        zdot = local_plan(tree.z[p], tree.zdot[p], z_r, gain or o.gain, o.beta, o.a_bound)
        slowed = False
        if o.max_joint_rate > 0:
            bound, slowed = self._bounds(tree, p, S, settle)
            zdot = filter_weak(zdot, tree.J_r[p], S, bound, mode)
        climb = tree.climb[p] if self._climbs else None
        at = self._climb if self._climbs else None
        self._view_used = False
        if view is not None:
            climb, at = plus(climb, self._view(view)), self._settle_extra
        step = self._step(tree.q[p], tree.J_r[p], tree.B_r[p], zdot / S, tree.z[p] / S, climb, at)
        if not step.ok:
            return Extension(cause=step.cause)
        node = self._add(tree, p, zdot, step, S)
        if slowed:
            self._slowed.add(node)
        return Extension(node)

    def _add(self, tree: Tree, p: int, zdot: np.ndarray, step: Step, S: np.ndarray) -> int:
        """Add the node a valid ``step`` from ``p`` with the feature rate ``zdot`` reached."""
        o = self.options
        q_new, st = step.end.q, step.end.state
        z_meas = S * st.features
        z_int = tree.z[p] + zdot * o.dt
        z_store = z_meas if o.feature_update == "measured" else z_int
        drift = float(np.linalg.norm(z_int - z_meas))
        climb, rot = self._climb(st), step.rotation  # rot: the step's base rotation
        node = tree.add(p, z_store, zdot, q_new, st.law.J_r, st.B_r, st.mu, drift, climb, rot)
        if o.substeps > 1 or self._view_used:  # the view's rates are in the rows only
            self._substeps[node] = [(r.q, r.v, r.v_end, r.state.mu) for r in step.rows]
        if self._view_used:
            self._viewed.add(node)
        self._last = (node, st)
        return node

    def _bounds(self, tree: Tree, p: int, S: np.ndarray, settle: bool = False):
        """The weak-direction filter's bound for extensions from node ``p`` [rad/s]: option
        ``max_joint_rate`` lowered by the parent step's rate growth (``growth_exponent``), where
        ``mu`` falls fast (:func:`drop_bound`) and, but on a ``settle`` step, where the steps
        turn the base (:func:`drift_bound`); and whether :func:`drop_bound` lowered it (then
        ``mu_drop_regrowth`` caps the next step's bound: such nodes are kept in ``_slowed``)."""
        o = self.options
        bound = o.max_joint_rate / rate_growth(tree, p, S) ** o.growth_exponent
        slowed = p in self._slowed
        drop = drop_bound(tree, p, S, o.mu_min, o.mu_drop_limit, o.mu_drop_regrowth, slowed)
        drift = drift_bound(tree, p, S, o, settle)
        return min(bound, drop, drift), drop < bound

    def _goal_is_weak(self, tree: Tree, p: int, z_d: np.ndarray, S: np.ndarray) -> bool:
        """Whether settling's next step from ``p`` to ``z_d`` (eq. 3, ``settle_gain``) needs joint
        rates above the filter's bound: the error left is weak (option ``settle_brake``)."""
        o = self.options
        if o.max_joint_rate <= 0:
            return False
        zdot = local_plan(tree.z[p], tree.zdot[p], z_d, o.settle_gain or o.gain, o.beta, o.a_bound)
        rate = float(np.linalg.norm(tree.J_r[p] @ (zdot / S)))
        return rate > self._bounds(tree, p, S, True)[0]

    def _connect(
        self,
        tree: Tree,
        node: int,
        d: float,
        z_d: np.ndarray,
        S: np.ndarray,
        rej: dict,
        steps: int,
        mode: str = "filter",
    ) -> tuple[int, float, int]:
        """Greedy goal-directed chain from a new node (option ``connect_steps``): extend towards
        ``s_d`` while every step brings the chain closer to it, at most ``steps`` times.
        Returns the chain's last node, its distance to ``s_d`` and the extensions tried."""
        limit = self.options.goal_extensions_per_node
        used = 0
        first = True
        start, n0 = node, tree.size  # the chain: start, then the nodes from n0 on
        progress = ChainProgress(self.options.connect_stall, d)
        while used < steps and d >= self.options.radius:
            # the start node may host one chain per mode; chain nodes one goal extension each
            if not first and limit > 0 and tree.goal_ext[node] >= limit:
                break
            if self._chains.repeats(tree.q[node], mode):  # it would repeat a chain that failed
                break
            if self._budget_cut():
                break
            first = False
            tree.goal_ext[node] += 1
            used += 1
            ext = self._extend(tree, node, z_d, S, mode)
            if not ext.ok:
                rej[ext.cause] += 1
                break
            d_new = float(np.linalg.norm(tree.z[ext.node] - z_d))
            if d_new >= d:  # kept in the tree, but the chain stops
                break
            node, d = ext.node, d_new
            if progress.stalled(d):  # option connect_stall: the last steps gained too little
                break
        if d >= self.options.radius and self._chains.active:  # connect_repeat_radius
            self._chains.record(tree.q[[start, *range(n0, tree.size)]], mode)
        return node, d, used

    def _settle(
        self,
        tree: Tree,
        node: int,
        z_d: np.ndarray,
        S: np.ndarray,
        counters: dict,
    ) -> tuple[int, str]:
        """Continue the goal-directed law from ``node`` until the robot is at rest (DESIGN §5),
        within the plan's budget (:meth:`_budget_cut`, before every step).
        Returns the last node and why settling stopped early ("" when at rest)."""
        o = self.options
        arms = self.system.robot.arm_joints
        st = None
        if o.settle_view_band > 0:  # the state of the goal node, for the view-keeping motion
            st = self._last[1] if self._last[0] == node else None
            if st is None:
                st = self._eval_node(tree, node, S)
        brake = False  # option settle_brake: once on, the rest of the settling brakes
        for _ in range(o.settle_max_steps):
            if self._at_rest(tree, node, z_d, S, arms):
                return node, ""
            cut = self._budget_cut()
            if cut == "time":
                return node, "settling cut by the time budget"
            if cut == "stop":
                return node, "settling interrupted"
            if o.settle_brake and not brake:
                near = float(np.linalg.norm(tree.z[node] - z_d)) < o.settle_error
                brake = near and self._climb_at_rest(tree, node, arms)
                brake = brake and self._goal_is_weak(tree, node, z_d, S)
            # braking: eq. 3 towards the node's own features, the feature rate decays by 1 - beta
            target = tree.z[node] if brake else z_d
            ext = self._extend(tree, node, target, S, gain=o.settle_gain, view=st, settle=True)
            if not ext.ok:  # keep the last valid node; the summary reports the final rates
                return node, f"settling stopped by the {ext.cause.replace('_', ' ')} constraint"
            node = ext.node
            st = self._last[1] if st is not None else None
            counters["settle"] += 1
        return node, "" if self._at_rest(tree, node, z_d, S, arms) else "settling step limit"

    def _budget_cut(self, expired: bool | None = None) -> str:
        """Whether the plan's budget is spent, checked before every extension of the loop, of
        a connect chain and of settling: ``"time"`` past the wall-time budget (``time_limit``;
        ``expired``: the caller's own reading of the clock), ``"stop"`` when ``should_stop()``
        says so, else ``""``. The first cut sticks (the caller that meets it next reports it;
        ``should_stop`` is not asked again). Checking changes no result before the cut."""
        if not self._cut:
            if expired is None:
                expired = time.perf_counter() >= self._deadline
            if expired:
                self._cut = "time"
            elif self._should_stop is not None and self._should_stop():
                self._cut = "stop"
        return self._cut

    def _eval_node(self, tree: Tree, node: int, S: np.ndarray) -> SystemState:
        """The system evaluated at a tree node (counted in ``law_evaluations``)."""
        self._law_evaluations += 1
        return self.system.evaluate(tree.q[node], tree.z[node] / S)

    def _climb_at_rest(self, tree: Tree, node: int, arms) -> bool:
        """Whether the (faded) climb from ``node`` moves every arm below half the at-rest rate:
        only there can braking end at rest (the climb does not brake)."""
        if not self._climbs:
            return True
        c = tree.climb[node][6:]
        return all(np.linalg.norm(c[a]) < 0.5 * self.options.settle_joint_velocity for a in arms)

    def _at_rest(self, tree: Tree, node: int, z_d: np.ndarray, S: np.ndarray, arms) -> bool:
        p = int(tree.parent[node])
        if p < 0:
            return True
        theta_dot = tree.J_r[p] @ (tree.zdot[node] / S)
        if self._climbs:
            theta_dot = theta_dot + tree.climb[p][6:]
        if node in self._viewed:  # a view-keeping step: its start rates as integrated
            theta_dot = self._substeps[node][0][1][6:]
        rates_ok = all(
            np.linalg.norm(theta_dot[a]) < self.options.settle_joint_velocity for a in arms
        )
        return rates_ok and float(np.linalg.norm(tree.z[node] - z_d)) < self.options.settle_error

    # -- results --------------------------------------------------------------------------------
    def _trajectory(self, tree: Tree, last: int, S: np.ndarray, settle_steps: int) -> Trajectory:
        """The found path as the plan's samples (:func:`reactionless.planner.layout.lay_out`)."""
        return lay_out(self, tree, last, S, settle_steps)

    def _refine(self, tree: Tree, last: int, S: np.ndarray, settle: int, traj, estimate, ok):
        """The drift refinement of a successful (``ok``) or unsettled path (option
        ``drift_tolerance``, :func:`reactionless.planner.refine.refine_path`), replaying with
        this planner's own step (:func:`reactionless.planner.refine.replay_path`)."""
        path = tree.path_to(last)
        replay = lambda n: replay_path(self, tree, path, S, settle, n, ok)  # noqa: E731
        return refine_path(self.options, traj, estimate, self.system.robot, replay)

    def _result(
        self, outcome, tree, last, iterations, t0, rej, counters, S, s_d, seed
    ) -> PlanResult:
        settle = counters["settle"]
        traj = self._trajectory(tree, last, S, settle)
        self._substeps, self._viewed, self._slowed, self._last = {}, set(), set(), (-1, None)
        self._climb_at = (None, None)
        refined, estimate = 0, None
        if self.options.integrator == "rk4" and len(traj) > 1:
            estimate = path_drift(self.system.robot, traj)
            if outcome.status in ("success", "unsettled"):
                # settle_steps stays the search's (tree nodes); a replay's own settling steps
                # are in the trajectory's settle_from
                traj, refined, estimate, _, note = self._refine(
                    tree, last, S, settle, traj, estimate, outcome.status == "success"
                )
                if note:
                    outcome = Outcome(outcome.status, f"{outcome.reason}; {note}")
        law_evaluations = self._law_evaluations  # the refinement's replays included
        d = np.linalg.norm(tree.z[: tree.size] - S * s_d, axis=1)
        stats = PlanStats(
            iterations=iterations,
            nodes=tree.size,
            wall_time_s=time.perf_counter() - t0,
            rejections=dict(rej),
            root_only=counters["root_only"],
            goal_iterations=counters["goal"],
            settle_steps=settle,
            best_distance=float(d.min()),
            max_feature_drift=float(tree.drift[: tree.size].max()),
            min_mu=float(traj.mu.min()),
            law_evaluations=law_evaluations,
            refined_substeps=refined,
            estimated_drift_rad=estimate,
        )
        exported = tree.export(release=True)  # the tree's last use
        return PlanResult(
            outcome, traj, stats, s_d.copy(), self.system.feature_names, S, seed, exported
        )
