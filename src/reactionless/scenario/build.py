"""The scenario, built section by section from its TOML tables.

Each section has its own function and its own validation, called in this order: robot (and the
cameras' frames), cameras and targets, features (per camera), law, planner, initial, desired.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from reactionless.errors import ReactionlessError, ScenarioError, one_line
from reactionless.planner.options import DEFAULT_PRESET, PlannerOptions
from reactionless.robot import FreeFloatingRobot
from reactionless.scenario.cameras import camera_features, camera_tables, cameras_section
from reactionless.scenario.fields import LAW_KEYS, TOP_KEYS, Fields, show
from reactionless.scenario.robot_section import robot_section
from reactionless.scenario.states import desired_section, initial_section
from reactionless.servo import CameraMount, EyeInHandSystem, PinvPolicy, ReactionlessLaw
from reactionless.vision import FeatureSpec

#: The ``[planner]`` key of the relative singularity bound (a scenario key, resolved at load).
RELATIVE = "mu_min_relative"
#: ``mu_min`` as a fraction of ``mu`` at the start, for a robot other than a built-in one when
#: the file gives no bound (docs/robots.md): Table II's ``1e5`` is 0.27 of the built-in robot's
#: ``mu`` at the symmetric start (3.75e5), so a quarter keeps a comparable margin on any robot.
DEFAULT_MU_MIN_RELATIVE = 0.25


@dataclass(frozen=True, eq=False)
class Scenario:
    """A loaded, validated scenario.

    Attributes:
        name, description, nature: from the file.
        source: where it came from (file path or ``builtin:<name>``).
        robot: the free-floating robot, camera frames in camera order.
        mounts: the cameras with their targets.
        specs: each camera's features (``[[cameras]] features``, or its share of
            ``[features] count``).
        q_init: initial configuration (Pinocchio form), at rest.
        desired_theta: desired joint angles [rad] when the desired image is given that way.
        desired_features: the desired feature vector ``s_d`` [px, px^2].
        options: planner options (file's ``[planner]`` table over the defaults).
        data: the scenario as loaded (plain TOML data, for plan files).
    """

    name: str
    description: str
    nature: str
    source: str
    robot: FreeFloatingRobot
    mounts: tuple[CameraMount, ...]
    specs: tuple[FeatureSpec, ...]
    q_init: np.ndarray
    desired_theta: np.ndarray | None
    desired_features: np.ndarray
    options: PlannerOptions
    law: ReactionlessLaw
    data: dict[str, Any] = field(repr=False)

    @property
    def spec(self) -> FeatureSpec:
        """The first camera's features (every camera's in a file with one ``count``)."""
        return self.specs[0]

    @property
    def n_features(self) -> int:
        return sum(sp.size for sp in self.specs)

    def system(self) -> EyeInHandSystem:
        return EyeInHandSystem(self.robot, self.mounts, self.specs, self.law)

    def options_with_preset(self, preset: str) -> PlannerOptions:
        """The planner options of preset ``preset`` under the file's other ``[planner]`` keys,
        with the singularity bound this scenario resolved (``mu_min`` or its relative form)."""
        table = {
            k: v for k, v in self.data.get("planner", {}).items() if k not in ("preset", RELATIVE)
        }
        return replace(PlannerOptions.from_dict(table, preset=preset), mu_min=self.options.mu_min)


def build(data: dict, where: str, folder: Path | None, features: int | None) -> Scenario:
    """The scenario of ``data`` (parsed TOML); ``where`` names it in messages, ``folder``
    resolves a relative URDF path, ``features`` overrides ``[features].count``."""
    c = Fields(where)
    c.table(data, "", TOP_KEYS, ("robot", "cameras", "initial", "desired"))
    name = c.string(data.get("name", Path(where).stem or "scenario"), "name")
    description = c.string(data.get("description", ""), "description", empty=True)
    nature = c.string(data.get("nature", ""), "nature", empty=True)

    cams, frames = camera_tables(c, data["cameras"])
    robot, robot_label = robot_section(c, data["robot"], frames, folder)
    mounts = cameras_section(c, cams, frames)
    capacity = EyeInHandSystem.feature_capacity(robot)
    specs = camera_features(c, data.get("features", {}), cams, mounts, features, capacity)
    law = law_section(c, data.get("law", {}))
    options, relative = planner_section(c, data.get("planner", {}), "builtin" in data["robot"])
    system = EyeInHandSystem(robot, mounts, specs, law)
    q_init, options = initial_section(
        c, data["initial"], robot, robot_label, system, options, relative
    )
    desired_theta, s_d = desired_section(c, data["desired"], robot, robot_label, system, q_init)
    return Scenario(
        name=name,
        description=description,
        nature=nature,
        source=where,
        robot=robot,
        mounts=mounts,
        specs=specs,
        q_init=q_init,
        desired_theta=desired_theta,
        desired_features=s_d,
        options=options,
        law=law,
        data=data,
    )


def law_section(c: Fields, table: Any) -> ReactionlessLaw:
    """``[law]``: the pseudo-inverse policy (``rtol``, ``damping``) of the reactionless law."""
    lt = c.table(table, "law", LAW_KEYS)
    try:
        return ReactionlessLaw(PinvPolicy(**{k: c.number(v, f"law.{k}") for k, v in lt.items()}))
    except ScenarioError:
        raise
    except ReactionlessError as exc:
        raise c.fail("law", one_line(exc)) from exc


def planner_section(
    c: Fields, table: Any, builtin: bool = True
) -> tuple[PlannerOptions, float | None]:
    """``[planner]`` over the defaults, and the relative singularity bound: ``(options,
    mu_min_relative)``; each bad option is reported under its own key.

    ``mu_min_relative`` (a scenario key, not a planner option) sets ``mu_min`` to that fraction
    of ``mu`` at the start (:func:`~reactionless.scenario.states.initial_section` resolves it).
    A file that gives neither ``mu_min`` nor ``mu_min_relative`` keeps ``mu_min = 1e5`` (kg m^2)^3
    on a ``builtin`` robot (Table II) and gets :data:`DEFAULT_MU_MIN_RELATIVE` on any other
    robot, whose ``mu`` has its own scale (docs/robots.md, "The singularity bound").
    """
    pt = dict(c.table(table, "planner", (*(f.name for f in fields(PlannerOptions)), RELATIVE)))
    relative = None
    if RELATIVE in pt:
        if "mu_min" in pt:
            raise c.fail(f"planner.{RELATIVE}", "give either mu_min or mu_min_relative, not both")
        relative = c.number(pt.pop(RELATIVE), f"planner.{RELATIVE}")
        if not 0.0 <= relative < 1.0:
            raise c.fail(
                f"planner.{RELATIVE}",
                f"expected a fraction of mu at the start in [0, 1), got {relative:g}",
            )
    elif "mu_min" not in pt and not builtin:
        relative = DEFAULT_MU_MIN_RELATIVE
    for k, v in pt.items():
        key = f"planner.{k}"
        if isinstance(v, float) and not math.isfinite(v) and not (k == "time_limit" and v > 0):
            raise c.fail(key, f"expected a finite number, got {v}")
        try:
            PlannerOptions.from_dict({k: v})
        except ReactionlessError as exc:
            msg = one_line(exc)
            prefix = f"planner option {k} = {v!r}: "  # PlannerOptions' "name = value: what"
            if msg.startswith(prefix):
                msg = msg[len(prefix) :]  # "what" may hold ": " itself, e.g. "(0: off)"
            elif msg.startswith(f"planner option {k}"):
                msg = msg.rsplit(": ", 1)[-1]
            raise c.fail(key, f"{msg}, got {show(v)}") from exc
        except (TypeError, ValueError, OverflowError) as exc:
            raise c.fail(key, f"invalid value {show(v)}") from exc
    try:
        # a table naming no preset starts from the default preset (docs/planner.md, Presets)
        return PlannerOptions.from_dict({"preset": DEFAULT_PRESET, **pt}), relative
    except ReactionlessError as exc:
        raise c.fail("planner", one_line(exc)) from exc
