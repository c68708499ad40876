"""Steering aids for hard goals (issue 10): the weak-direction filter of the feature velocity,
and the climb of the singularity index along the self-motion.

With 10 features the centroid, area and corner of a camera's target are nearly redundant (area
and corner offset both measure depth; see ``planner/sampling.py``), so the reactionless map
``J_r`` (eq. 7) has directions in feature space that cost joint rates 10^3-10^4 times larger
than the others: an error along them (typically a roll about the optical axis, seen through the
corner, or an area change that the corner offset contradicts to first order) makes the law of
eq. 3 command rates of several rad/s and the very next step leaves the image or crosses
``mu_min``. The filter keeps the exact reactionless law but asks it for a feature velocity whose
weak components are attenuated like a damped least-squares solution:

    J_r diag(1/S) = U Sigma V^T,    z_dot_f = V diag(sigma0^2 / (sigma0^2 + sigma_i^2)) V^T z_dot

in scaled feature units (``S``, see :func:`reactionless.vision.feature_scale`), so the joint
rates ``J_r (z_dot_f / S)`` have components ``sigma_i sigma0^2 / (sigma0^2 + sigma_i^2) <=
sigma0 / 2`` [rad/s per scaled px/s] along every weak direction; ``sigma0`` is chosen per
step, just small enough that the joint-rate norm stays within a bound (no filtering at all when
the law's rates are already within it, so the last mile converges at the law's own rate).
The robot still realises ``z_dot_f`` exactly and without base rotation (it is a feature
velocity like any other); what changes is only which feature velocity the planner asks for.
The weak components are not dropped, only slowed, and as the motion proceeds the nonlinear
geometry moves the remaining error out of them, so a goal-directed chain still converges.

The filter moves along the strong directions first; some goals (an area change that costs
``mu``) need the weak components moved all along the way, which the ``"scale"`` mode does: the
feature velocity keeps its direction (the straight image path of the law) and only its speed
is bounded, so the linearisation stays accurate. The planner's connect chains try both.

The image fixes the configuration only up to a self-motion: with 10 features and two 7-joint
arms, ``[J1; I~_bm]`` is 13 x 14, so one joint direction changes neither the image nor the base
attitude. Which configuration a path ends in depends on the path, and a tree that reaches the
goal image through low-``mu`` configurations stalls against the ``mu_min`` wall even though the
same image is seen from configurations with a much larger ``mu``. :func:`climb_velocity` adds a
motion along that self-motion that raises ``mu`` (gradient projection in the null space, the
classic singularity-avoidance use of redundancy) whenever ``mu`` comes near ``mu_min``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from reactionless.errors import NumericalError
from reactionless.robot.collision import CollisionModel
from reactionless.servo import EyeInHandSystem, SystemState
from reactionless.servo.mu_rate import self_motion_slope
from reactionless.vision import point_interaction

__all__ = [
    "filter_weak",
    "self_motion",
    "climb_velocity",
    "smoothstep",
    "view_velocity",
    "VIEW_GAIN",
    "CLIMB_BAND",
    "CLIMB_PROFILES",
    "CLIMB_SLOPES",
    "CLIMB_FADE",
    "faded_climb",
    "null_basis",
    "clearance_velocity",
    "pair_bands",
    "CLEARANCE_GAIN",
    "CLEARANCE_RATE",
    "plus",
]


def plus(a: np.ndarray | None, b: np.ndarray | None) -> np.ndarray | None:
    """``a + b`` where ``None`` is zero (and ``None + None`` is ``None``): how the planner adds
    the self-motion velocities (climbs, view keeping) to one another."""
    if a is None or b is None:
        return b if a is None else a
    return a + b


def filter_weak(
    zdot: np.ndarray, J_r: np.ndarray, S: np.ndarray, max_rate: float, mode: str = "filter"
) -> np.ndarray:
    """Attenuate the weak directions of the reactionless map in a feature velocity, just enough
    that the joint rates stay within ``max_rate`` (``mode = "filter"``), or scale the whole
    feature velocity down to that bound, keeping its direction (``mode = "scale"``).

    ``zdot`` (m,) [scaled px/s]; ``J_r`` (n, m) joint rates [rad/s] per raw feature rate (eq. 7);
    ``S`` (m,) feature scale (scaled = S * raw); ``max_rate`` [rad/s] bound on the norm of the
    joint rates ``J_r (zdot_f / S)`` (``<= 0``: no filtering). When the unfiltered rates are
    within the bound ``zdot`` is returned unchanged; otherwise ``sigma0`` is found by bisection
    (in log scale, 32 halvings) so that the filtered rates have norm ``max_rate``.
    Returns the filtered feature velocity (m,) [scaled px/s].
    """
    if max_rate <= 0.0:
        return zdot
    _, sig, Vt = np.linalg.svd(J_r / S, full_matrices=False)
    c = Vt @ zdot
    sc2 = (sig * c) ** 2
    w2 = max_rate * max_rate
    if float(sc2.sum()) <= w2:
        return zdot
    if mode == "scale":
        return zdot * (max_rate / float(np.sqrt(sc2.sum())))
    s2 = sig * sig
    lo, hi = -30.0, float(np.log(s2[0])) + 10.0  # log(sigma0^2): rates ~0 at lo, unfiltered at hi
    for _ in range(32):
        mid = 0.5 * (lo + hi)
        x = math.exp(mid)
        f = x / (x + s2)
        if float(sc2 @ (f * f)) > w2:
            hi = mid
        else:
            lo = mid
    x = math.exp(lo)
    f = x / (x + s2)
    return Vt.T @ (f * c)


#: The climb acts below ``CLIMB_BAND * mu_min``, at full rate at ``mu_min`` and below.
CLIMB_BAND = 2.0
#: Finite-difference step of the climb's gradient along the self-motion [rad].
CLIMB_EPS = 1e-4
#: Relative slope of ``mu`` along the self-motion [1/rad] at which the ``"smooth"`` climb reaches
#: tanh(1) = 76 % of its rate (``d log mu / ds``).
CLIMB_SLOPE = 0.5
#: Shapes of the climb (planner option ``climb_profile``).
CLIMB_PROFILES = ("smooth", "sign")
#: How the climb's slope of ``mu`` along the self-motion is taken (planner option
#: ``climb_slope``): ``"analytic"`` :func:`reactionless.servo.mu_rate.self_motion_slope` (no
#: second evaluation), ``"difference"`` a one-sided difference over :data:`CLIMB_EPS` (one
#: ``system.evaluate``; plans written before the option).
CLIMB_SLOPES = ("analytic", "difference")


def smoothstep(x: float) -> float:
    """``6x^5 - 15x^4 + 10x^3`` on ``x`` clipped to [0, 1]: 0 to 1 with zero first and second
    derivatives at both ends (a C2 ramp)."""
    x = min(1.0, max(0.0, x))
    return x * x * x * (10.0 + x * (6.0 * x - 15.0))


def self_motion(state: SystemState) -> np.ndarray | None:
    """Unit joint rate (n,) that changes neither the features (to first order) nor the base
    attitude: the null space of ``[J1; I~_bm]`` (eq. 4 and the reactionless constraint). With
    10 features and two 7-joint arms it is one-dimensional. ``None`` when it is empty."""
    A = np.vstack([state.J1, state.robot.coupling_inertia])
    if A.shape[0] >= A.shape[1]:
        return None
    _, sig, Vt = np.linalg.svd(A, full_matrices=True)
    return Vt[-1]


def climb_velocity(
    system: EyeInHandSystem,
    state: SystemState,
    rate: float,
    mu_min: float,
    profile: str = "sign",
    evaluate: Callable[[np.ndarray], SystemState] | None = None,
    wall_rate: float = 0.0,
    wall_band: float = 0.0,
    wall_ramp: float = 0.0,
    slope: str = "difference",
) -> np.ndarray:
    """Velocity ``[v_b; theta_dot]`` (nv,) of the self-motion that raises the singularity index
    ``mu`` (eq. 9), to add to the reactionless velocity of an extension (option ``mu_climb``).

    Zero above ``CLIMB_BAND * mu_min``; below, the joint-rate norm ramps up to ``rate`` [rad/s]
    at ``mu_min``. ``g`` is a one-sided finite difference of ``mu`` along the self-motion. The
    base twist keeps the momentum zero (``base_map``), and the base does not rotate because the
    self-motion lies in the null space of ``I~_bm``. ``profile`` (option ``climb_profile``):

    * ``"smooth"``: rate ``rate * min(1, (band - mu) / (band - mu_min)) * tanh(g / (CLIMB_SLOPE
      mu))``, continuous in the configuration (a kink only where ``mu`` enters the band), so
      the RK4 step and the plan file's cubic Hermite follow it; at a ridge of ``mu`` along the
      self-motion (``g = 0``) the climb fades out instead of reversing. Only where the
      self-motion is one direction (features + 3 = joints - 1; 10 features on the built-in
      robot): in a larger null space the singular vector ``self_motion`` picks is arbitrary and
      may jump, so there is no climb.
    * ``"sign"`` (plans written before it): a linear ramp and the sign of ``g``. At a ridge the
      sign flips between the stages of one step (chattering): the step then nets no climb while
      its end rates carry the full climb, and the executed cubic Hermite rotates the base by
      ~1e-7 rad per step (border-both, issue 10).

    ``evaluate``: how the finite difference evaluates the system (default ``system.evaluate``;
    the planner passes one that counts law evaluations).

    ``wall_rate`` [rad/s], ``wall_band`` (option ``climb_wall_band``): below ``(1 + wall_band)
    mu_min`` the rate is at least ``wall_rate * min(1, ((1 + wall_band) mu_min - mu) / (wall_band
    mu_min))`` (``rate`` may be faded near the goal, ``wall_rate`` is not): a robot settling at
    the wall climbs off it and comes to rest near ``(1 + wall_band) mu_min``. Above that the
    floor is 0, and far from the goal it never exceeds the band's own ramp.

    ``wall_ramp`` (option ``climb_wall_ramp``, ``w > 0``): the floor is ``wall_rate tanh(((1 +
    wall_band) mu_min - mu) / (w mu_min))`` instead, at most the band's own ramp: at
    ``wall_rate`` deep in the band, falling to 0 over about ``w mu_min`` at its edge (the linear
    floor's slope there when ``w = wall_band``), so a wide band climbs fast at the wall and
    still comes to rest at its edge within a few steps.

    ``slope`` (option ``climb_slope``, :data:`CLIMB_SLOPES`): ``"difference"`` takes the
    self-motion from :func:`self_motion` and ``g`` from one more ``evaluate`` (counted as a law
    evaluation); ``"analytic"`` both from :func:`reactionless.servo.mu_rate.self_motion_slope`
    (the QR factors of the law, Pinocchio's rates of the momentum maps and one vision-only
    difference: no evaluation; ``g`` agrees with the difference to ~1e-7 relative, the
    direction may have the other sign, which the climb does not see: ``g`` and the velocity flip
    together).
    """
    nv = system.robot.nv
    mu = state.mu
    band = CLIMB_BAND * mu_min
    wall = (1.0 + wall_band) * mu_min
    walled = wall_rate > 0.0 and wall_band > 0.0 and mu < wall
    if (rate <= 0.0 and not walled) or mu_min <= 0.0 or mu >= band:
        return np.zeros(nv)
    if profile == "smooth" and state.J1.shape[0] + 4 != state.J1.shape[1]:
        return np.zeros(nv)  # the self-motion is not one direction: no smooth choice of it
    if slope == "analytic":
        sm = self_motion_slope(system, state)
        if sm is None:
            return np.zeros(nv)
        v, grad = sm.v, mu * sm.log_slope
    else:
        n = self_motion(state)
        if n is None:
            return np.zeros(nv)
        v = state.robot.velocity(n)
        try:
            ev = system.evaluate if evaluate is None else evaluate
            mu_eps = ev(system.robot.integrate(state.robot.q, v, CLIMB_EPS)).mu
        except NumericalError:
            return np.zeros(nv)
        grad = (mu_eps - mu) / CLIMB_EPS
    if not np.isfinite(grad) or grad == 0.0:
        return np.zeros(nv)
    x = (band - mu) / (band - mu_min)
    scale = rate * min(1.0, x)
    if walled:  # the floor near the wall, not faded near the goal
        if wall_ramp > 0.0:  # option climb_wall_ramp
            depth = min(x, math.tanh((wall - mu) / (wall_ramp * mu_min)))
        else:
            depth = min(1.0, (wall - mu) / (wall - mu_min))
        scale = max(scale, wall_rate * depth)
    if profile == "smooth":
        return (scale * math.tanh(grad / (CLIMB_SLOPE * max(mu, 1e-300)))) * v
    return (scale * np.sign(grad)) * v


def null_basis(state: SystemState) -> np.ndarray:
    """Orthonormal basis (rows, (k, n)) of the null space of ``[J1; I~_bm]``: the joint rates
    that change neither the features (to first order) nor the base attitude (eq. 4 and the
    reactionless constraint). ``P = N.T @ N`` projects onto it, whatever basis the SVD picks."""
    A = np.vstack([state.J1, state.robot.coupling_inertia])
    _, sig, Vt = np.linalg.svd(A, full_matrices=True)
    rank = int((sig > sig[0] * 1e-12).sum())
    return Vt[rank:]


#: Gain [1/s] of the view-keeping motion (:func:`view_velocity`): a corner's distance deficit
#: shrinks by exp(-0.2) = 0.82 per 0.1 s step, faster than the settling itself converges at
#: the paper's gain (0.96 per step), so the motion is at rest about when the features are; slow
#: enough (0.01 rad/s for a 1 px deficit on edge-of-view) for RK4 and the plan's cubic Hermite.
VIEW_GAIN = 2.0
#: A corner whose distance the self-motion changes by less than this fraction of its full
#: gradient is left alone (a feature corner, which the null space of ``J1`` cannot move, or
#: nearly one: the motion would need huge rates). Measured: 0.028 for edge-of-view's corner
#: with 6 features (0.03 rad/s for a 2 px deficit), 3e-17 for a feature corner.
VIEW_REACH = 1e-2


def view_velocity(
    system: EyeInHandSystem,
    state: SystemState,
    band: float,
    margin: float,
    gain: float = VIEW_GAIN,
) -> np.ndarray | None:
    """Velocity ``[v_b; theta_dot]`` (nv,) of the self-motion that moves target corners away
    from the image border, added to the law while settling (option ``settle_view_band``).

    With fewer features than the camera poses have degrees of freedom (6 features: centroid and
    area per camera leave each image's rotation free), the image the settling converges to is
    fixed only up to that freedom, and a corner can be carried over the border on the last
    pixels (``edge-of-view``). For every corner ``c`` and image border ``b`` whose distance
    ``d_cb`` [px] is below ``margin + band`` (``margin``: the option ``image_margin``), with
    ``D = margin + band - d_cb`` and ``g`` the gradient of ``d_cb`` in the joint rates (the
    point interaction matrix, pixel rows, times the camera's generalized Jacobian ``J_g``),

        theta_dot = gain * sum_cb D_cb P g_cb / |P g_cb|^2,

    ``P`` the projector onto the null space of ``[J1; I~_bm]``: the motion changes neither the
    features (to first order) nor the base attitude, and one corner's distance recovers as
    ``d' = gain * D`` (exponentially to the band's edge; ``gain`` [1/s], :data:`VIEW_GAIN`).
    Continuous in the configuration (each term is 0 where its corner enters the band). A corner
    with ``|P g| <= VIEW_REACH |g|`` is left alone. ``None`` when no corner is within the band,
    or the null space cannot move any that is."""
    limit = margin + band
    if band <= 0.0 or all(o.inset >= limit for o in state.observations):
        return None
    n = state.J1.shape[1]
    N = null_basis(state)
    if N.shape[0] == 0:
        return None
    theta_dot = np.zeros(n)
    for k, (o, mount) in enumerate(zip(state.observations, system.mounts, strict=True)):
        if o.inset >= limit:
            continue
        cam = mount.camera
        Pc = o.points_cam
        L = point_interaction(Pc[:, 0] / Pc[:, 2], Pc[:, 1] / Pc[:, 2], Pc[:, 2])
        G = (L @ state.robot.generalized_jacobians[k]).reshape(-1, 2, n)  # d(x, y)/d theta
        hi = (cam.width - 0.5, cam.height - 0.5)
        for c, (u, v) in enumerate(o.corners_px):
            for axis, (p, f) in enumerate(((u, cam.fx), (v, cam.fy))):
                for d, sign in ((p + 0.5, 1.0), (hi[axis] - p, -1.0)):
                    if d >= limit:
                        continue
                    g = sign * f * G[c, axis]
                    Pg = N.T @ (N @ g)  # projected gradient [px/rad]
                    g2 = float(Pg @ Pg)
                    if math.isfinite(g2) and g2 > VIEW_REACH**2 * float(g @ g):
                        theta_dot += (gain * (limit - d) / g2) * Pg
    if not theta_dot.any():
        return None
    return state.robot.velocity(theta_dot)


#: The self-motion climb fades out within this distance of the goal [scaled px].
CLIMB_FADE = 2.0


def faded_climb(
    system: EyeInHandSystem,
    st: SystemState,
    S: np.ndarray,
    z_d: np.ndarray,
    mu_climb: float,
    mu_min: float,
    profile: str = "sign",
    evaluate: Callable[[np.ndarray], SystemState] | None = None,
    wall_band: float = 0.0,
    wall_ramp: float = 0.0,
    slope: str = "difference",
) -> np.ndarray | None:
    """The self-motion velocity (nv,) added to extensions from ``st`` (option ``mu_climb``),
    faded out within :data:`CLIMB_FADE` of the goal ``z_d`` [scaled px] (so the plan still ends
    at rest); ``None`` when the option is off. ``S``: the feature scale; ``mu_climb`` [rad/s],
    ``mu_min`` and ``profile`` (``climb_profile``) the options. The ``"smooth"`` profile fades
    with :func:`smoothstep`, the ``"sign"`` one quadratically. ``wall_band`` (option
    ``climb_wall_band``): within ``wall_band mu_min`` of ``mu_min`` the climb is not faded
    (:func:`climb_velocity`'s floor at the rate ``mu_climb``; ``wall_ramp``: option
    ``climb_wall_ramp``, its shape). ``evaluate`` and ``slope`` (option ``climb_slope``):
    passed to :func:`climb_velocity`."""
    if mu_climb <= 0:
        return None
    e = float(np.linalg.norm(S * st.features - z_d))
    if profile == "smooth":
        rate = mu_climb * smoothstep(e / CLIMB_FADE)
    else:
        rate = mu_climb * min(1.0, (e / CLIMB_FADE) ** 2)
    return climb_velocity(
        system, st, rate, mu_min, profile, evaluate, mu_climb, wall_band, wall_ramp, slope
    )


#: Gain [1/s] of the clearance climb (:func:`clearance_velocity`): a pair's distance deficit
#: ``f(D)`` recovers as ``d' = gain * f(D)`` where the null space moves it freely.
CLEARANCE_GAIN = 2.0
#: Damping [m/rad] of the clearance climb: a pair whose distance gradient in the null space is
#: ``|P g| = eps`` gets half the push, one with ``|P g| << eps`` almost none.
CLEARANCE_DAMPING = 0.05
#: Joint-rate norm [rad/s] the clearance climb approaches and never reaches (a smooth cap).
#: Measured on collision-plate (seeds 0 and 5, band 0.08 m): at 0.3 rad/s the found paths'
#: executed-drift estimate needed the refinement to 4 substeps (2,784 law evaluations); at
#: 0.15 rad/s 1.8-2.0e-10 rad without it (928), the same 98 iterations.
CLEARANCE_RATE = 0.15


def pair_bands(
    collision: CollisionModel, band: float, margin: float, home_share: float
) -> np.ndarray:
    """The clearance climb's band [m] of every checked pair (``collision.pairs`` order):
    ``band``, except for a pair closer than ``margin + band`` at the robot's home
    configuration (``CollisionModel.home_distances``; never a plate) when ``home_share > 0``:
    ``home_share * (d_home - margin)`` [m], at least 0 (option ``clearance_home_share``)."""
    out = np.full(len(collision.pairs), float(band))
    if home_share > 0.0:
        home = collision.home_distances
        near = home < margin + band
        out[near] = np.maximum(0.0, home_share * (home[near] - margin))
    return out


def clearance_velocity(
    collision: CollisionModel | None,
    state: SystemState,
    S: np.ndarray,
    z_d: np.ndarray,
    band: float,
    margin: float,
    home_share: float = 0.0,
) -> np.ndarray | None:
    """Velocity ``[v_b; theta_dot]`` (nv,) of the self-motion that raises the clearance, added
    to every extension like the ``mu`` climb (option ``clearance_climb``, the band [m]).

    The image-space law cannot steer a camera sideways past an obstacle when that move changes
    none of its features (orbiting its target at a fixed distance, ``collision-plate``); the
    null space of ``[J1; I~_bm]`` can. For every checked pair (:mod:`reactionless.robot.
    collision`) closer than ``edge = margin + band`` (``margin``: ``min_clearance``), with
    deficit ``D = edge - d`` and ``g`` the gradient of its distance in the joint rates along
    the momentum-conserving motion (:meth:`CollisionModel.near`'s gradient times
    ``[base_map; I]``) [m/rad],

        u = sum_pairs gain f(D) P g / (|P g|^2 + eps^2),    f(D) = band * smoothstep(D / band),
        theta_dot = w * CLEARANCE_RATE * tanh(|u| / CLEARANCE_RATE) u / |u|,

    ``P`` the projector onto that null space (:func:`null_basis`), ``gain`` and ``eps``
    :data:`CLEARANCE_GAIN` and :data:`CLEARANCE_DAMPING`: no feature changes to first order,
    the base does not rotate, and one pair's distance grows at ``gain f(D) |P g|^2 / (|P g|^2 +
    eps^2)`` before the cap (a damped Newton step: a pair the null space can hardly move gets a
    small push, not a huge one, so the motion stays continuous where a witness point moves to
    another face and ``P g`` grows from ~0). ``f`` is C2 where a pair enters the band and the
    cap is smooth, so the RK4 step and the plan's cubic Hermite follow the motion (a linear ramp,
    an undamped step above a reach threshold and a hard cap made one interval's rates jump 0.14
    -> 0.32 rad/s: 1.6e-8 rad executed drift on collision-plate seed 2; a plain gradient step
    was too weak there: 13,560 iterations). ``w = smoothstep(e /
    CLIMB_FADE)``, ``e`` the scaled distance of ``state``'s features to the goal ``z_d`` (``S``:
    the feature scale): the climb fades out near the goal so the plan still ends at rest.
    ``None`` when ``band <= 0``, there is no collision model, ``[J1; I~_bm]`` has at least as
    many rows as joints (no self-motion; the pairs are then not even queried), no pair is
    within the band, or nothing moves.

    ``home_share`` (option ``clearance_home_share``; 0: off, plans written before it): each pair
    has its own band, :func:`pair_bands`: a robot pair closer than ``edge`` at the robot's home
    configuration (parts near each other by design) gets ``home_share`` of its home gap above
    ``margin`` instead, so it is neither queried nor pushed while it stays near its home
    distance (``panda-pair``: four link pairs 0.070-0.073 m apart, edge 0.045-0.046 m)."""
    if band <= 0.0 or collision is None:
        return None
    e = float(np.linalg.norm(S * state.features - z_d))
    w = smoothstep(e / CLIMB_FADE)
    if w <= 0.0:
        return None
    if state.J1.shape[0] + 3 >= state.J1.shape[1]:
        return None  # no self-motion (one 6-joint arm with 3 features): nothing to query
    bands = pair_bands(collision, band, margin, home_share)
    edges = margin + bands
    idx, dist, grad = collision.near(state.robot.q, edges)
    if dist.size == 0:
        return None
    N = null_basis(state)
    if N.shape[0] == 0:
        return None
    rs = state.robot
    G = grad[:, 6:] + grad[:, :6] @ rs.base_map  # d d / d theta along zero momentum [m/rad]
    P = N.T @ (N @ G.T)  # the projected gradients, columns (n, k)
    f = np.array(
        [
            b * smoothstep((e - d) / b) if b > 0 else 0.0
            for b, e, d in zip(bands[idx], edges[idx], dist, strict=True)
        ]
    )
    u = P @ (CLEARANCE_GAIN * f / ((P * P).sum(axis=0) + CLEARANCE_DAMPING**2))
    norm = float(np.linalg.norm(u))
    if norm == 0.0 or not math.isfinite(norm):
        return None
    theta_dot = (w * CLEARANCE_RATE * math.tanh(norm / CLEARANCE_RATE) / norm) * u
    return rs.velocity(theta_dot)
