"""Options of the image-space RRT (paper Section III, Algorithm 1; DESIGN section 5)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any, Literal

from reactionless.errors import OptionsError

__all__ = ["PlannerOptions", "PRESETS", "DEFAULT_PRESET"]

FeatureUpdate = Literal["measured", "integrated"]
Integrator = Literal["rk4", "euler"]
ClimbProfile = Literal["smooth", "sign"]
ClimbSlope = Literal["analytic", "difference"]

#: Named sets of option values (docs/planner.md, "Presets"); every other option keeps the
#: dataclass default. ``paper`` is Algorithm 1 with the existing remedies (the dataclass defaults
#: themselves); ``default`` adds the hard-goal methods of issue 10 and a faster gain.
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {},
    "default": {
        "gain": 1.0,
        "max_joint_rate": 0.1,
        "connect_steps": 500,
        "mu_climb": 0.3,
        "climb_profile": "smooth",
        "climb_slope": "analytic",
        "clearance_climb": 0.08,
        "clearance_home_share": 0.5,
        "growth_exponent": 0.5,
        "settle_gain": 2.0,
        "settle_brake": True,
        "settle_retries": 3,
        "mu_drop_limit": 0.03,
        "mu_drop_regrowth": 2.0,
        "climb_wall_band": 0.3,
        "climb_wall_ramp": 0.1,
        "connect_repeat_radius": 0.05,
        "connect_stall": 0.01,
        "connect_handover": True,
        "drift_refine_order": 4.0,
        "drift_step_share": 0.015,
        "substeps": 2,  # RK4 at gain 1: executed drift 1.3e-8 rad (1), 7.8e-10 (2), roll15-one
    },
}
#: The preset of a scenario whose ``[planner]`` table names none.
DEFAULT_PRESET = "default"


@dataclass(frozen=True)
class PlannerOptions:
    """Every knob of the planner, with its unit. Validated on construction.

    Feature distances are taken in *scaled* feature units: centroid and corner coordinates in
    pixels, the area divided by ``2 sqrt(a_d)`` (so that one unit is about one pixel of change of
    the target's side length). Rates are in scaled units per second.

    ``PlannerOptions()`` is the ``paper`` preset; :meth:`from_preset` and a ``preset`` key in
    :meth:`from_dict` start from a named set of :data:`PRESETS` instead.

    Attributes:
        preset: the preset the values started from (a label recorded in plan files; the values
            are what counts).
        goal_bias_period: ``k``: every k-th iteration the random goal is ``s_d`` (paper: 20).
        radius: ``r``: stop when ``|s_new - s_d| < r`` [scaled px] (paper: 1).
        alpha_deg: half angle of the direction-criterion cone (eq. 1) [deg], in (0, 180].
        direction_criterion: apply eq. 1 (off: every node is a candidate; the Fig. 5 ablation).
        gain: ``lambda`` of the exponential error law in eq. 3 [1/s].
        beta: fraction of the velocity correction applied per step (eq. 3), in (0, 1].
        a_bound: upper bound ``a_bound`` on ``delta`` in eq. 3 [scaled px/s per step]; the
            feature acceleration is at most ``beta * a_bound / dt`` [scaled px/s^2].
        dt: time step of one extension [s].
        substeps: split each extension into this many equal parts, re-evaluating the
            reactionless map at each part's start (the plan then has ``substeps`` samples per
            extension). Reduces the base drift the robot *executes* between samples; 1 is the
            paper.
        integrator: how one extension integrates the reactionless law: ``"rk4"`` (default, in
            every preset) the fourth-order commutator-free Lie-group method, so that every node
            is a state of the continuous reactionless motion; ``"euler"`` the paper's step (joint
            rates held over the step). See :mod:`reactionless.planner.extension`.
        joint_velocity_limit: joint rate limit [rad/s], one number for every joint or a list
            with one per joint; ``None`` (default): the URDF's ``<limit velocity>`` of each joint.
            The rates at both ends of every step must satisfy ``|theta_dot_j| <= limit_j``.
        mu_min: lower bound of the singularity index (eq. 9) [(kg m^2)^3]; 0 disables it.
        joint_margin: joint angles must stay this far inside the model's limits [rad].
        collision_check: check collisions (robot-robot and robot-plate pairs of
            :mod:`reactionless.robot.collision`) at every node and every RK4 stage, for robots
            whose URDF has ``<collision>`` elements (the built-in robot has); false turns the
            check off.
        min_clearance: smallest distance [m] allowed between two checked geometries (the
            margin of the collision check), >= 0.
        image_margin: corners must stay this far inside the image border [px].
        max_iterations: iteration budget (the loop count of Algorithm 1).
        time_limit: wall-time budget [s]; ``math.inf`` for none.
        goal_extensions_per_node: how often one node may parent a goal-biased extension (the
            goal-biased extension is deterministic, so repeating it only duplicates a child;
            DESIGN section 5). 0 means unlimited (the paper as printed).
        feature_update: ``"measured"`` stores the features seen at the new configuration;
            ``"integrated"`` stores the paper's ``s_p + s_dot dt``.
        settle: after reaching the radius, continue the goal-directed law until the robot is at
            rest (bring the final segment to rest).
        settle_joint_velocity: settling stops when every arm's joint-rate norm is below this
            [rad/s] ...
        settle_error: ... and the scaled feature error is below this [scaled px].
        settle_max_steps: at most this many settling steps.
        settle_gain: ``lambda`` of eq. 3 while settling [1/s]; 0 (the paper): ``gain``. With
            ``beta = 1/2`` the settling error shrinks per step by the larger root of
            ``x^2 - (2 - beta (1 + lambda dt)) x + (1 - beta)``: 0.885 at ``lambda dt = 0.1``,
            the fastest possible ``sqrt(1 - beta) = 0.707`` from ``lambda dt = 0.18`` on.
        settle_view_band: while settling, a target corner closer than ``image_margin`` plus
            this to its image border [px] is moved back inward by a self-motion that changes
            neither the features (to first order) nor the base attitude, its distance
            recovering exponentially (:func:`reactionless.planner.steering.view_velocity`,
            gain ``VIEW_GAIN``): with 6 features the image
            rotation is free, and settling could otherwise carry a corner over the border on
            the last pixels (``edge-of-view``). 0 disables it (settling before it).
        settle_brake: while settling, once the error is below ``settle_error`` and the law's
            next step towards ``s_d`` needs joint rates above the weak-direction filter's bound
            (the error left lies along the map's weak directions, which the filter closes only
            at the bound's rate, moving the arms at that rate towards ``mu_min``), aim eq. 3 at
            the node's own features instead: the feature rate decays by ``1 - beta`` per step
            and the robot comes to rest within ``settle_error`` of the goal (depth-recede:
            0.087 px, instead of settling stopped at ``mu_min`` 0.023 px away). It waits until
            the faded climb moves every arm at less than half ``settle_joint_velocity`` (the
            climb does not brake). Needs ``max_joint_rate > 0``; false: the paper.
        settle_retries: how many goal nodes whose settling stops early at a constraint (or
            at ``settle_max_steps``) the search discards and goes on from
            (:mod:`reactionless.planner.goals`: their nodes are never parents again and count
            as an unsuccessful connect chain for ``connect_repeat_radius``); when the budget
            runs out the attempt that ended nearest the goal is the result (``unsettled``).
            ``hard/depth-opposite`` seeds 7 and 11 reached the radius on a branch whose
            settling ends at arm 1's roll-joint limit. 0: the first goal node ends the search
            (the paper; ``default``: 3).
        max_joint_rate: bound of the weak-direction filter of the feature velocity
            (:func:`reactionless.planner.steering.filter_weak`) [rad/s]: when the reactionless
            law would need a joint-rate norm above it, the components of the feature velocity
            along the map's weak directions are attenuated (damped least squares) until it does
            not. 0 disables it (the paper).
        growth_exponent: ``gamma``: the filter's bound ``max_joint_rate`` is divided by
            ``rho^gamma``, ``rho >= 1`` how much the joint-rate norm grew along the step that made
            the parent (:func:`reactionless.planner.rrt.rate_growth`). With the feature rate held
            over a step, the rates can double within it where the weak directions turn (rolls
            with 10 features: 0.10 -> 0.22 rad/s in 0.1 s, every step); the plan file's cubic
            Hermite follows such a profile only to ~4e-11 rad of base rotation per sample, which
            adds up to the 1e-9 rad limit of verify over a 90 deg roll. 0 disables it.
        mu_drop_limit: where the step that made the parent lost more than this share of its
            margin above ``mu_min`` (:func:`reactionless.planner.rrt.mu_drop`), the filter's
            bound is multiplied by ``mu_drop_limit / drop``: the chain slows where ``mu`` falls
            fast, so that the self-motion climb (``mu_climb``) acts before the wall
            (border-right: ``mu`` fell 2.75e5 -> 1.05e5 in six steps and every chain stopped
            there). Needs ``max_joint_rate > 0``; 0 disables it (``paper``). 0.03 in
            ``default``, with ``mu_drop_regrowth`` and ``climb_wall_band``: without them
            random-joints reaches the radius at mu = 1.15e5 and cannot settle (docs/planner.md).
        mu_drop_regrowth: after a step whose bound ``mu_drop_limit`` (or this rule) lowered,
            the filter's bound for the next step is at most this factor times that step's joint
            rate: the rate recovers gradually, as an ODE solver's step grows by a bounded factor
            after a rejected step, instead of jumping back to ``max_joint_rate`` after one slow
            step (random-joints' settling: 0.1, 0.009, 0.1, 0.004 ... rad/s, ``mu`` lost 4e3 at
            every fast step, ``mu_min`` reached 0.13 px from the goal). 0 disables it; else
            ``>= 1`` (``default``: 2).
        climb_wall_band: within this fraction of ``mu_min`` above ``mu_min`` the climb
            (``mu_climb``) is not faded near the goal: its rate is at least ``mu_climb`` times
            the depth into that band (:func:`reactionless.planner.steering.climb_velocity`), so
            a robot settling at the wall climbs off it along the self-motion and comes to rest
            near ``(1 + climb_wall_band) mu_min`` (mu-wall-depth reached the radius at ``mu =
            1.007e5`` and settling stopped at the bound 0.15 px from the goal, the faded climb
            at 0.001 rad/s). Far from the goal it changes nothing. 0 disables it; in [0, 1)
            (``default``: 0.3, with ``climb_wall_ramp``; 0.1 before session 6, when
            random-joints crept along the wall for 150 of its 223 settling steps).
        climb_wall_ramp: the shape of that floor: 0 (``paper``) the linear ramp over the whole
            band; ``w > 0``: ``mu_climb tanh(((1 + climb_wall_band) mu_min - mu) / (w mu_min))``
            (at most the band's own ramp), near ``mu_climb`` deep in the band and falling to 0
            over about ``w mu_min`` at its edge, so a wide band climbs fast at the wall and still
            comes to rest at its edge within a few steps
            (:func:`reactionless.planner.steering.climb_velocity`; mu-wall-depth seed 0, 0.3
            band: 49 settling steps, 69 with the linear floor). In [0, 1) (``default``: 0.1).
        connect_steps: after every new node, continue goal-directed extensions from it towards
            ``s_d`` (the local planner of eq. 3 with ``s_r = s_d``) for at most this many steps,
            while each step brings the tree closer to the goal (RRT-Connect's greedy "connect";
            every step counts as an iteration). 0 disables it (the paper).
        connect_repeat_radius: [rad] a connect chain that ended short of the goal radius is
            remembered (the joint angles of its nodes, per chain mode); a later chain of the
            same mode does not start from, and stops at, a node whose joint angles are within
            this distance (Euclidean norm over all joints) of a remembered node: the chain is a
            deterministic flow, so it would repeat the one that failed, and the iterations go
            to random extensions instead (:mod:`reactionless.planner.chains`; depth-opposite
            spent 2,990 of 3,000 iterations on ten such repeats). 0 disables it (both presets).
        connect_stall: a connect chain stops once its distance to the goal fell by less than
            this share of the distance over its last 10 steps (it has stalled; a stalled
            filtered chain hands over to the speed-bounded one from the same start, as a
            chain that stopped short does; :class:`reactionless.planner.chains.ChainProgress`:
            ``hard/depth-opposite`` seeds 1 and 2 crept 16.5 -> 15.565 px over 440 steps
            against the ``mu`` wall). In [0, 1); 0 disables it (``paper``; ``default``: 0.01).
        connect_handover: the speed-bounded chain starts where a filtered chain that stopped
            gaining ended (not at a rejected step) instead of at its start (``hard/depth-opposite``:
            the start's chain turned a roll joint 3.1 rad into its limit, 2,300 evaluations;
            docs/planner.md). ``default`` on, ``paper`` off.
        mu_climb: rate [rad/s] of the self-motion that raises ``mu`` (the one joint direction
            that changes neither the image nor the base attitude;
            :func:`reactionless.planner.steering.climb_velocity`), added to every extension
            from a node whose ``mu`` is below ``2 mu_min`` (full rate at ``mu_min``). 0 disables
            it (the paper).
        climb_profile: shape of that climb: ``"smooth"`` (default) a C2 function of the
            configuration that fades out at a ridge of ``mu``; ``"sign"`` the earlier ramp with
            the sign of the gradient, which chatters at a ridge and makes the executed cubic
            Hermite rotate the base (:func:`reactionless.planner.steering.climb_velocity`).
        climb_slope: how that climb finds the self-motion and the slope of ``mu`` along it:
            ``"difference"`` (``paper``; plans written before the option) an SVD and a
            one-sided difference, one more ``system.evaluate`` (a law evaluation) at every
            stage where the climb acts; ``"analytic"`` (``default``) from the law's QR factors,
            Pinocchio's rates of the momentum maps and one vision-only difference
            (:func:`reactionless.servo.mu_rate.self_motion_slope`; seed 0: mu-wall 3,030 ->
            2,224 law evaluations, random-joints 3,130 -> 1,760, the same iterations). The
            analytic slope agrees with a central difference to ~1e-7 relative (the one-sided
            difference is ~1e-4 off), so the plans change only slightly.
        clearance_climb: band [m] of the self-motion that raises the clearance
            (:func:`reactionless.planner.steering.clearance_velocity`): while a checked pair of
            collision geometries is closer than ``min_clearance`` plus this, a motion in the
            null space of the features and of the reactionless constraint (no feature changes
            to first order, the base does not rotate) pushes it apart, its distance recovering
            exponentially to the band's edge; added to every extension like the ``mu_climb``,
            faded out near the goal. Only for robots with collision geometry and
            ``collision_check`` on; 0 disables it (the paper).
        clearance_home_share: a robot pair closer than ``min_clearance + clearance_climb``
            at the robot's home configuration (parts near each other by design: four link
            pairs of ``panda-pair``, 0.070-0.073 m) gets the band ``clearance_home_share *
            (d_home - min_clearance)`` instead (:func:`reactionless.planner.steering.
            pair_bands`): it is neither queried nor pushed apart while it stays near its home
            distance (each query of such a pair is a distance on convex hulls). Plates keep the
            full band. In [0, 1]; 0: every pair the full band (plans written before it;
            ``default``: 0.5).
        drift_tolerance: error control on the plan's continuous representation [rad]: when the
            estimated base rotation that executing the found path's cubic Hermite causes
            (:func:`reactionless.planner.refine.path_drift`) exceeds it, the path is re-integrated
            from the root with twice the substeps (each edge's held feature rate, every
            constraint re-checked), doubling up to ``drift_max_substeps``
            (:mod:`reactionless.planner.refine`). Default 5e-10, half verify's 1e-9 rad limit
            for version-2 plans (the estimate agrees with verify to ~1e-4 relative); 0 disables
            it. Only for ``integrator = "rk4"`` and successful plans.
        drift_max_substeps: the largest substeps per extension the refinement may use (an
            integer >= 1; at or below ``substeps`` nothing is refined).
        drift_refine_order: how the refinement chooses the substeps of its next replay: 0
            (``paper``) doubles them (1 -> 2 -> 4 -> 8); ``p > 0`` takes the estimate to shrink
            as the sample interval to the power ``p`` and replays with the fewest substeps that
            bring it to 0.8 ``drift_tolerance``, at least one more than the last try
            (:func:`reactionless.planner.refine.next_substeps`): random-joints' and
            roll90-both's estimates, 8.3e-10 and 6.0e-10 rad at 2 substeps, need 3, not 4, and
            the replay costs 3/4 of the evaluations. 0 or a number >= 1 (``default``: 4, the
            order of RK4 samples joined by cubic Hermites).
        drift_step_share: speed control from the executed-drift estimate
            (:mod:`reactionless.planner.drift_speed`): where the step that made a node raised
            the norm of the base rotation its path's cubic Hermite executes from the root by
            more than this share of ``drift_tolerance``, the weak-direction filter's bound for
            the next step from it is that step's joint rate times ``(target / growth)^(1/5)``
            (at least half ``max_joint_rate``; not on settling steps, nor where the climb moved
            the joints faster than the law), so the path spends its drift budget slowly where
            it bends, instead of the whole path being replayed with more substeps afterwards
            (hard/roll90-both: a 2-substep estimate of 6.0e-10 rad from ~50 edges of ~1.9e-11
            each, 5,096 of 8,492 law evaluations in the refinement's replay). Needs
            ``max_joint_rate > 0``; 0 disables it (``paper``; ``default``: 0.015).
        max_edge_rotation: an extension (each of its substeps) whose cubic Hermite, the plan's
            motion between its two samples, rotates the base by more than this [rad]
            (:func:`reactionless.robot.hermite.interval_base_rotation`, two momentum maps) is
            rejected with cause ``drift``: it is no faithful sample of the continuous motion,
            and a finer integration may find what it steps over (near-singularity seed 16:
            one edge at 1.07 rad/s rotated the base 7.9e-5 rad, and the refinement's replay
            of its path broke the singularity bound). Default 1e-7 (the plans of the shipped
            scenarios have edges below 1e-8); 0 disables it. Only for ``integrator = "rk4"``.
    """

    preset: str = "paper"
    goal_bias_period: int = 20
    radius: float = 1.0
    alpha_deg: float = 60.0
    direction_criterion: bool = True
    gain: float = 0.4
    beta: float = 0.5
    a_bound: float = 20.0
    dt: float = 0.1
    substeps: int = 1
    integrator: Integrator = "rk4"
    joint_velocity_limit: float | list[float] | None = None
    mu_min: float = 1e5
    joint_margin: float = 0.0
    collision_check: bool = True
    min_clearance: float = 0.02
    image_margin: float = 0.0
    max_iterations: int = 20_000
    time_limit: float = 120.0
    goal_extensions_per_node: int = 1
    feature_update: FeatureUpdate = "measured"
    settle: bool = True
    settle_joint_velocity: float = 1e-4
    settle_error: float = 0.1
    settle_max_steps: int = 2000
    settle_gain: float = 0.0
    settle_view_band: float = 2.0
    settle_brake: bool = False
    settle_retries: int = 0
    max_joint_rate: float = 0.0
    growth_exponent: float = 0.0
    connect_steps: int = 0
    connect_repeat_radius: float = 0.0
    connect_stall: float = 0.0
    connect_handover: bool = False
    mu_drop_limit: float = 0.0
    mu_drop_regrowth: float = 0.0
    climb_wall_band: float = 0.0
    climb_wall_ramp: float = 0.0
    mu_climb: float = 0.0
    climb_profile: ClimbProfile = "smooth"
    climb_slope: ClimbSlope = "difference"
    clearance_climb: float = 0.0
    clearance_home_share: float = 0.0
    drift_tolerance: float = 5e-10
    drift_max_substeps: int = 8
    drift_refine_order: float = 0.0
    drift_step_share: float = 0.0
    max_edge_rotation: float = 1e-7

    def __post_init__(self) -> None:
        def need(cond: bool, name: str, what: str) -> None:
            if not cond:
                raise OptionsError(f"planner option {name} = {getattr(self, name)!r}: {what}")

        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and math.isnan(v):
                raise OptionsError(f"planner option {f.name} is NaN")
        need(self.preset in PRESETS, "preset", f"expected one of {', '.join(map(repr, PRESETS))}")
        need(
            _is_int(self.goal_bias_period) and self.goal_bias_period >= 1,
            "goal_bias_period",
            "expected an integer k >= 1",
        )
        need(_pos(self.radius), "radius", "expected a finite number > 0")
        need(
            _num(self.alpha_deg) and 0 < self.alpha_deg <= 180,
            "alpha_deg",
            "expected 0 < alpha <= 180",
        )
        need(
            isinstance(self.direction_criterion, bool), "direction_criterion", "expected true/false"
        )
        need(_pos(self.gain), "gain", "expected a finite number > 0 [1/s]")
        need(_num(self.beta) and 0 < self.beta <= 1, "beta", "expected 0 < beta <= 1")
        need(_pos(self.a_bound), "a_bound", "expected a finite number > 0")
        need(_pos(self.dt), "dt", "expected a finite number > 0 [s]")
        need(_is_int(self.substeps) and self.substeps >= 1, "substeps", "expected an integer >= 1")
        need(self.integrator in ("rk4", "euler"), "integrator", 'expected "rk4" or "euler"')
        lim = self.joint_velocity_limit
        need(
            lim is None
            or (_num(lim) and lim > 0)  # type: ignore[operator]
            or (
                isinstance(lim, list) and bool(lim) and all(_num(x) and x > 0 for x in lim)  # type: ignore[operator]
            ),
            "joint_velocity_limit",
            "expected a number > 0 [rad/s], a list of them (one per joint), or none",
        )
        need(
            _nonneg(self.mu_min),
            "mu_min",
            "expected a finite number >= 0",
        )
        need(
            _nonneg(self.joint_margin),
            "joint_margin",
            "expected >= 0 [rad]",
        )
        need(isinstance(self.collision_check, bool), "collision_check", "expected true/false")
        need(
            _nonneg(self.min_clearance),
            "min_clearance",
            "expected a finite number >= 0 [m]",
        )
        need(
            _nonneg(self.image_margin),
            "image_margin",
            "expected >= 0 [px]",
        )
        need(
            _is_int(self.max_iterations) and self.max_iterations >= 1,
            "max_iterations",
            "expected an integer >= 1",
        )
        need(
            _num(self.time_limit) and self.time_limit > 0, "time_limit", "expected a number > 0 [s]"
        )
        need(
            _is_int(self.goal_extensions_per_node) and self.goal_extensions_per_node >= 0,
            "goal_extensions_per_node",
            "expected an integer >= 0",
        )
        need(
            self.feature_update in ("measured", "integrated"),
            "feature_update",
            'expected "measured" or "integrated"',
        )
        need(isinstance(self.settle, bool), "settle", "expected true/false")
        need(_pos(self.settle_joint_velocity), "settle_joint_velocity", "expected > 0 [rad/s]")
        need(_pos(self.settle_error), "settle_error", "expected > 0")
        need(
            _is_int(self.settle_max_steps) and self.settle_max_steps >= 0,
            "settle_max_steps",
            "expected an integer >= 0",
        )
        need(
            _nonneg(self.settle_gain),
            "settle_gain",
            "expected a finite number >= 0 [1/s] (0: the gain)",
        )
        need(isinstance(self.settle_brake, bool), "settle_brake", "expected true/false")
        need(isinstance(self.connect_handover, bool), "connect_handover", "expected true/false")
        need(
            _nonneg(self.settle_view_band),
            "settle_view_band",
            "expected a finite number >= 0 [px] (0: off)",
        )
        need(
            _nonneg(self.max_joint_rate),
            "max_joint_rate",
            "expected a finite number >= 0 [rad/s]",
        )
        need(
            _nonneg(self.growth_exponent),
            "growth_exponent",
            "expected a finite number >= 0",
        )
        need(
            _nonneg(self.mu_drop_limit),
            "mu_drop_limit",
            "expected a finite number >= 0",
        )
        need(
            _num(self.mu_drop_regrowth)
            and math.isfinite(self.mu_drop_regrowth)
            and (self.mu_drop_regrowth == 0 or self.mu_drop_regrowth >= 1),
            "mu_drop_regrowth",
            "expected 0 (off) or a finite number >= 1",
        )
        need(
            _num(self.climb_wall_band)
            and math.isfinite(self.climb_wall_band)
            and 0 <= self.climb_wall_band < 1,
            "climb_wall_band",
            "expected a number in [0, 1) (a fraction of mu_min; 0: off)",
        )
        need(
            _num(self.climb_wall_ramp)
            and math.isfinite(self.climb_wall_ramp)
            and 0 <= self.climb_wall_ramp < 1,
            "climb_wall_ramp",
            "expected a number in [0, 1) (a fraction of mu_min; 0: the linear floor)",
        )
        need(
            _nonneg(self.mu_climb),
            "mu_climb",
            "expected a finite number >= 0 [rad/s]",
        )
        need(
            self.climb_profile in ("smooth", "sign"),
            "climb_profile",
            'expected "smooth" or "sign"',
        )
        need(
            self.climb_slope in ("analytic", "difference"),
            "climb_slope",
            'expected "analytic" or "difference"',
        )
        need(
            _nonneg(self.clearance_climb),
            "clearance_climb",
            "expected a finite number >= 0 [m] (0: off)",
        )
        need(
            _num(self.clearance_home_share) and 0 <= self.clearance_home_share <= 1,
            "clearance_home_share",
            "expected a number in [0, 1] (0: off)",
        )
        need(
            _is_int(self.settle_retries) and self.settle_retries >= 0,
            "settle_retries",
            "expected an integer >= 0 (0: off)",
        )
        need(
            _is_int(self.connect_steps) and self.connect_steps >= 0,
            "connect_steps",
            "expected an integer >= 0",
        )
        need(
            _nonneg(self.connect_repeat_radius),
            "connect_repeat_radius",
            "expected a finite number >= 0 [rad] (0: off)",
        )
        need(
            _num(self.connect_stall) and 0 <= self.connect_stall < 1,
            "connect_stall",
            "expected a number in [0, 1) (0: off)",
        )
        need(
            _nonneg(self.drift_tolerance),
            "drift_tolerance",
            "expected a finite number >= 0 [rad] (0: off)",
        )
        need(
            _is_int(self.drift_max_substeps) and self.drift_max_substeps >= 1,
            "drift_max_substeps",
            "expected an integer >= 1",
        )
        need(
            _num(self.drift_refine_order)
            and math.isfinite(self.drift_refine_order)
            and (self.drift_refine_order == 0 or self.drift_refine_order >= 1),
            "drift_refine_order",
            "expected 0 (doubling) or a finite number >= 1",
        )
        need(
            _nonneg(self.drift_step_share),
            "drift_step_share",
            "expected a finite number >= 0 (a share of drift_tolerance; 0: off)",
        )
        need(
            _nonneg(self.max_edge_rotation),
            "max_edge_rotation",
            "expected a finite number >= 0 (0: off)",
        )

    @property
    def alpha(self) -> float:
        """Cone half angle [rad]."""
        return math.radians(self.alpha_deg)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form (``inf`` time limit as ``None``)."""
        d = asdict(self)
        if math.isinf(d["time_limit"]):
            d["time_limit"] = None
        return d

    @classmethod
    def from_preset(cls, name: str, **overrides: Any) -> PlannerOptions:
        """The options of preset ``name`` (a key of :data:`PRESETS`), then ``overrides``."""
        return cls.from_dict({"preset": name, **overrides})

    @classmethod
    def from_dict(cls, data: dict[str, Any], preset: str | None = None) -> PlannerOptions:
        """Build from a mapping (a scenario's ``[planner]`` table); unknown keys are an error.

        The values of the preset named by ``preset`` (else by the mapping's ``preset`` key, else
        none: the dataclass defaults) come first, the mapping's other keys over them.
        """
        import difflib

        names = [f.name for f in fields(cls)]
        for key in data:
            if key not in names:
                close = difflib.get_close_matches(key, names, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise OptionsError(f"unknown planner option {key!r}{hint}")
        kw = dict(data)
        if preset is not None:
            kw["preset"] = preset
        name = kw.get("preset")
        if name is not None:
            if not isinstance(name, str) or name not in PRESETS:
                raise OptionsError(
                    f"planner option preset = {name!r}: expected one of "
                    f"{', '.join(map(repr, PRESETS))}"
                )
            kw = {**PRESETS[name], **kw}
        if kw.get("time_limit", 0) is None:
            kw["time_limit"] = math.inf
        for f in fields(cls):
            if f.name in kw and f.type == "float" and _is_int(kw[f.name]):
                kw[f.name] = float(kw[f.name])
        return cls(**kw)


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _num(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _pos(v: object) -> bool:
    return _num(v) and math.isfinite(v) and v > 0  # type: ignore[arg-type,operator]


def _nonneg(v: object) -> bool:
    """A finite number >= 0."""
    return _num(v) and math.isfinite(v) and v >= 0  # type: ignore[arg-type,operator]
