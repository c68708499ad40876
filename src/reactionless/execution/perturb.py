"""The simulated robot and cameras differ from the planner's model (Monte Carlo, issue 11 item 4).

:class:`ModelErrors` draws, from its seed, a "true" world that the flight meets while the plan,
the feed-forward and the closed-loop law keep the nominal model:

- each body's mass scaled by ``1 + U(-mass, mass)``, its rotational inertia about the centre of
  mass by ``1 + U(-inertia, inertia)`` (one factor per body: a physical inertia stays
  physical), and each coordinate of its centre of mass (body frame) by ``1 + U(-com, com)``;
- each camera's ``fx``, ``fy``, ``cx``, ``cy`` scaled by ``1 + U(-intrinsics, intrinsics)``
  (MuJoCo renders through the true intrinsics; the features are compared with the plan's);
- an initial base angular velocity of magnitude ``base_rate`` [rad/s] (base frame, uniform
  direction) with the joints at rest: a small non-zero initial momentum, as a real detumbled
  spacecraft has.

All relative errors are half-ranges of uniform distributions (``0.1``: +-10 %).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from reactionless.errors import ConfigurationError
from reactionless.robot import FreeFloatingRobot

__all__ = ["ModelErrors", "TrueWorld"]


@dataclass(frozen=True)
class TrueWorld:
    """What the flight meets: ``robot`` (true inertias), ``cameras`` (true intrinsics, dicts
    like ``meta.cameras``) and the initial base twist ``base_twist`` (6,) [m/s, rad/s]."""

    robot: FreeFloatingRobot
    cameras: list[dict]
    base_twist: np.ndarray


@dataclass(frozen=True)
class ModelErrors:
    """Half-ranges of the model errors (module docstring) and the seed of their draw."""

    mass: float = 0.0
    inertia: float = 0.0
    com: float = 0.0
    intrinsics: float = 0.0
    base_rate: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for k in ("mass", "inertia", "com", "intrinsics"):
            v = getattr(self, k)
            if not (np.isfinite(v) and 0.0 <= v < 1.0):
                raise ConfigurationError(f"{k} error must be in [0, 1), got {v!r}")
        if not (np.isfinite(self.base_rate) and self.base_rate >= 0.0):
            raise ConfigurationError(f"base_rate must be >= 0 [rad/s], got {self.base_rate!r}")

    def draw(self, robot: FreeFloatingRobot, cameras: list[dict]) -> TrueWorld:
        """The true world of this seed for the nominal ``robot`` and ``cameras``."""
        rng = np.random.default_rng(self.seed)
        true = FreeFloatingRobot(robot.urdf, robot.camera_frames)
        model = true.model
        for i in range(1, model.njoints):
            nominal = model.inertias[i]
            mass = float(nominal.mass) * (1.0 + rng.uniform(-self.mass, self.mass))
            lever = np.asarray(nominal.lever) * (1.0 + rng.uniform(-self.com, self.com, 3))
            rot = np.asarray(nominal.inertia) * (1.0 + rng.uniform(-self.inertia, self.inertia))
            model.inertias[i] = pin.Inertia(mass, lever, rot)
        cams = []
        for c in cameras:
            scale = 1.0 + rng.uniform(-self.intrinsics, self.intrinsics, 4)
            cams.append(
                dict(c)
                | {k: float(c[k]) * s for k, s in zip(("fx", "fy", "cx", "cy"), scale, strict=True)}
            )
        u = rng.normal(size=3)
        twist = np.zeros(6)
        twist[3:] = self.base_rate * u / np.linalg.norm(u)
        return TrueWorld(true, cams, twist)
