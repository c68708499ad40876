"""The benchmark's stage table charges each second to the innermost running stage, once."""

from __future__ import annotations

import sys
from pathlib import Path

# the benchmarks are a folder of the repository, not of the installed package
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.stages import GLUE, StageProfiler  # noqa: E402


class Clock:
    """A clock the test advances by hand: the attribution is checked without timing."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


CLOCK = Clock()


def inner() -> None:
    CLOCK.t += 5.0


def outer() -> None:
    CLOCK.t += 1.0
    inner()  # nested: its 5 s are the inner stage's, not the outer's too
    CLOCK.t += 2.0


def raises() -> None:
    CLOCK.t += 4.0
    raise ValueError


def test_nested_stages_are_charged_exclusively_and_the_rest_is_glue():
    here = "test_benchmark_stages.py"
    stages = {"outer": [(here, "outer")], "inner": [(here, "inner")], "raises": [(here, "raises")]}
    with StageProfiler(stages, clock=CLOCK) as prof:
        CLOCK.t += 0.5  # under no stage function
        outer()
        inner()
        try:
            raises()
        except ValueError:
            CLOCK.t += 0.25  # back in the caller after the exception: glue again
    assert prof.times == {"outer": 3.0, "inner": 10.0, "raises": 4.0, GLUE: 0.75}
    assert sum(prof.times.values()) == CLOCK.t
