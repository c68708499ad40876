"""Scenarios: the files users edit (TOML), turned into a servoing problem.

A scenario names the robot (built-in or a URDF path, relative to the file), the cameras (frame,
intrinsics, image size and world-fixed target polygon of each), the initial configuration (at
rest), the desired image (features, or a desired joint configuration from which they follow) and
planner options. ``docs/scenarios.md`` documents the format and the shipped scenarios.

Modules: ``fields`` (typed reads and one-line errors), ``robot_section``, ``cameras`` (cameras,
targets, per-camera features), ``states`` (initial and desired), ``build`` (the sections in order).
"""

from __future__ import annotations

import difflib
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from reactionless.errors import ReactionlessError, ScenarioError, one_line
from reactionless.scenario.build import Scenario, build
from reactionless.scenario.states import desired_configuration

__all__ = [
    "Scenario",
    "builtin_scenarios",
    "load_scenario",
    "scenario_from_dict",
    "scenario_text",
    "desired_configuration",
]


#: Shipped scenario suites beside the top-level scenarios (``scenarios/<suite>/*.toml``).
SUITES = ("hard",)


def builtin_scenarios(suite: str | None = None) -> list[str]:
    """Names of the scenarios shipped with the package; with ``suite`` (one of
    :data:`SUITES`) those of that suite, named ``"<suite>/<name>"``."""
    root = resources.files("reactionless") / "scenarios"
    prefix = ""
    if suite is not None:
        if suite not in SUITES:
            raise ScenarioError(f"no scenario suite {suite!r}; expected one of {', '.join(SUITES)}")
        root, prefix = root / suite, f"{suite}/"
    return sorted(prefix + p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def scenario_text(name_or_path: str) -> tuple[str, str, Path | None]:
    """``(text, source, directory)`` of a built-in scenario name or a scenario file path."""
    if not isinstance(name_or_path, str | Path) or not str(name_or_path):
        raise ScenarioError(f"expected a scenario name or a file path, got {name_or_path!r}")
    name_or_path = str(name_or_path)
    if name_or_path in builtin_scenarios() or any(
        name_or_path in builtin_scenarios(s) for s in SUITES
    ):
        path = resources.files("reactionless") / "scenarios" / f"{name_or_path}.toml"
        # the package folder resolves a shipped scenario's robot SPEC (scenarios/robots/)
        folder = Path(str(path)).parent
        return path.read_text(), f"builtin:{name_or_path}", folder if folder.is_dir() else None
    p = Path(name_or_path)
    if not p.suffix and not p.exists():
        close = difflib.get_close_matches(name_or_path, builtin_scenarios(), n=1)
        if close:
            raise ScenarioError(
                f"no scenario {name_or_path!r}: not a built-in nor a file; "
                f"did you mean {close[0]!r}?"
            )
        raise ScenarioError(
            f"no scenario {name_or_path!r}: not a built-in ({', '.join(builtin_scenarios())}) "
            "nor a file"
        )
    if p.is_dir():
        raise ScenarioError(f"{p}: cannot read scenario: is a folder, expected a .toml file")
    try:
        return p.read_bytes().decode("utf-8"), str(p), p.resolve().parent
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{p}: cannot read scenario: not UTF-8 text (byte {exc.start}); expected a TOML file"
        ) from exc
    except OSError as exc:
        raise ScenarioError(
            f"{p}: cannot read scenario: {getattr(exc, 'strerror', None) or exc}"
        ) from exc


def load_scenario(name_or_path: str, features: int | None = None) -> Scenario:
    """Load and validate a scenario; ``features`` (3 or 5 per camera: 6 or 10 for two cameras)
    overrides the file's count.

    Raises:
        ScenarioError: one line naming the file, the key and what was expected.
    """
    text, source, folder = scenario_text(name_or_path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {one_line(exc)}") from exc
    return scenario_from_dict(data, source, folder, features)


def scenario_from_dict(
    data: dict[str, Any],
    source: str = "<scenario>",
    folder: str | Path | None = None,
    features: int | None = None,
) -> Scenario:
    """Validate already-parsed scenario data (the TOML tables as a dict) and build the scenario.

    ``source`` names the data in messages, ``folder`` resolves a relative ``robot.urdf``.

    Raises:
        ScenarioError: one line naming the source, the key and what was expected.
    """
    if features is not None and (
        isinstance(features, bool) or not isinstance(features, int) or features < 1
    ):
        raise ScenarioError(
            f"{source}: features: expected 3 or 5 per camera (6 or 10 for two), got {features!r}"
        )
    folder = Path(folder) if folder is not None else None
    try:
        # overflow in user numbers becomes inf/nan, which the checks below report
        with np.errstate(all="ignore"):
            return build(data, source, folder, features)
    except ScenarioError:
        raise
    except ReactionlessError as exc:
        raise ScenarioError(f"{source}: {one_line(exc)}") from exc
