"""Validation of scenario values: one-line errors that name the file, the key and what was expected.

Every section of :mod:`reactionless.scenario.build` reads its table through a :class:`Fields`, so
all messages have one form: ``<file>: <key>: <what was expected>, got <what was there>``.
"""

from __future__ import annotations

import difflib
import json
import math
import re
from typing import Any

import numpy as np

from reactionless.errors import ScenarioError

TOP_KEYS = (
    "name",
    "description",
    "nature",
    "robot",
    "features",
    "cameras",
    "initial",
    "desired",
    "planner",
    "law",
)
ROBOT_KEYS = ("builtin", "urdf", "spec")
FEATURE_KEYS = ("count", "corner")
CAMERA_KEYS = (
    "name",
    "frame",
    "fx",
    "fy",
    "cx",
    "cy",
    "width",
    "height",
    "target",
    "features",
    "corner",
)
TARGET_KEYS = ("corners", "center", "normal", "width", "height", "up")
INITIAL_KEYS = ("joint_positions", "base_position", "base_quaternion")
DESIRED_KEYS = ("joint_positions", "features")
LAW_KEYS = ("rtol", "damping")

REQUIRED = {
    "robot": "a table [robot] with 'builtin', 'urdf' or 'spec'",
    "cameras": "one [[cameras]] table per camera",
    "initial": "a table [initial] with joint_positions",
    "desired": "a table [desired] with 'joint_positions' or 'features'",
    "name": "a string (the camera's name, prefix of its feature names)",
    "frame": "a string (the URDF link the camera is fixed to)",
    "target": "a table {center, normal, width, height} or {corners}",
    "joint_positions": "a list of joint angles [rad]",
}


class Fields:
    """Reads typed values out of the scenario's tables; ``where`` names the source in messages."""

    def __init__(self, where: str):
        self.where = where

    def fail(self, key: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{self.where}: {key}: {msg}" if key else f"{self.where}: {msg}")

    def table(
        self, d: Any, key: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()
    ) -> dict:
        if not isinstance(d, dict):
            raise self.fail(key, f"expected a table, got {show(d)}")
        for k in d:
            if k not in allowed:
                close = difflib.get_close_matches(str(k), allowed, n=1)
                hint = (
                    f"; did you mean {close[0]!r}?"
                    if close
                    else f"; expected one of {', '.join(allowed)}"
                )
                raise self.fail(join(key, k), f"unknown key{hint}")
        for k in required:
            if k not in d:
                what = REQUIRED.get(k)
                raise self.fail(
                    join(key, k), f"missing key; expected {what}" if what else "missing key"
                )
        return d

    def number(self, v: Any, key: str, positive: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(key, f"expected a number, got {show(v)}")
        if not math.isfinite(v):
            raise self.fail(key, f"expected a finite number, got {v}")
        if positive and v <= 0:
            raise self.fail(key, f"expected a number > 0, got {v}")
        try:
            return float(v)
        except OverflowError:  # an integer beyond the float range
            raise self.fail(key, f"expected a finite number, got {v:.3e}") from None

    def integer(self, v: Any, key: str, minimum: int = 0) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(key, f"expected an integer >= {minimum}, got {show(v)}")
        if v < minimum:
            raise self.fail(key, f"expected an integer >= {minimum}, got {v}")
        return v

    def vector(self, v: Any, key: str, n: int | None = None, what: str = "") -> np.ndarray:
        if not isinstance(v, list):
            raise self.fail(
                key, f"expected a list of {n or ''}{' ' if n else ''}numbers, got {show(v)}"
            )
        if n is not None and len(v) != n:
            raise self.fail(key, f"expected {n} numbers{what}, got {len(v)}")
        return np.array([self.number(x, f"{key}[{i}]") for i, x in enumerate(v)], dtype=float)

    def string(self, v: Any, key: str, empty: bool = False) -> str:
        if not isinstance(v, str) or (not v and not empty):
            raise self.fail(key, f"expected a{'' if empty else ' non-empty'} string, got {show(v)}")
        return v


def show(v: Any) -> str:
    """A value as a message shows it: its TOML kind and, when short, the value."""
    kind = {dict: "a table", list: "a list", str: "a string", bool: "a boolean"}.get(type(v))
    if kind is None:
        kind = {int: "an integer", float: "a number"}.get(type(v), type(v).__name__)
    if isinstance(v, bool):
        return f"{kind} ({str(v).lower()})"
    if isinstance(v, str):
        shown = v if len(v) <= 40 else v[:37] + "..."
        return f"{kind} {shown!r}" if v else "an empty string"
    if isinstance(v, int | float):
        return f"{kind} ({v})" if len(str(v)) <= 40 else kind
    return kind


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def join(a: str, b: Any) -> str:
    """``a.b``, or ``b`` at the top level; a key that is not a bare TOML key (empty, spaces,
    line breaks, ...) is quoted as TOML would quote it, so an error stays one line."""
    b = str(b)
    if not _BARE_KEY.fullmatch(b):
        b = json.dumps(b)
    return f"{a}.{b}" if a else b
