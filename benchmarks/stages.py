"""Where an iteration goes: exclusive time per stage of one plan (``python -m benchmarks``).

cProfile's cumulative times nest (the climb's finite difference is a whole evaluation, the drift
refinement's replay is a whole search step, the law's SVD fallback sits inside ``map_system``),
so summing them double-counts and the remainder is not the glue. :class:`StageProfiler` instead
keeps a stack of the stage functions active on the call stack (``sys.setprofile``) and charges
every interval of wall time to the innermost one: each second is counted once, in the stage
that was running it; what runs under no stage function is "loop and glue".
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import replace

from reactionless.planner import ImageSpaceRRT
from reactionless.scenario import load_scenario

#: stage -> the functions (file suffix, function name) whose calls it is, with everything they
#: call that belongs to no other stage
STAGES = {
    "sampling": [("planner/sampling.py", "sample")],
    "parent selection": [("planner/criteria.py", "select")],
    "local planner": [("planner/local_planner.py", "local_plan")],
    "robot (Pinocchio, momentum maps)": [("robot/model.py", "evaluate")],
    "vision (projection, moments, L)": [("vision/views.py", "observe_placements")],
    "law (J1, QR or SVD pseudo-inverses, J_r, mu)": [
        ("servo/reactionless.py", "map_system"),
        ("servo/reactionless.py", "map"),
    ],
    "integration (configuration update)": [("robot/model.py", "integrate")],
    "constraints (joint limits and rates, view, mu)": [
        ("planner/constraints.py", "check_evaluated"),
        ("planner/constraints.py", "joints_ok"),
        ("planner/constraints.py", "rates_ok"),
    ],
    "collision clearance (coal)": [("robot/collision.py", "clear"), ("robot/collision.py", "near")],
    "edge-rotation check (cubic Hermite)": [
        ("robot/hermite.py", "interval_base_rotation"),
        ("robot/hermite.py", "interval_base_rotations"),
    ],
    "self-motion climb (null space, weak-direction filter)": [
        ("planner/steering.py", "climb_velocity"),
        ("planner/steering.py", "self_motion"),
        ("planner/steering.py", "filter_weak"),
    ],
    "tree insertion": [("planner/tree.py", "add")],
}
GLUE = "loop and glue"


class StageProfiler:
    """Exclusive wall time [s] per stage while enabled (module docstring). ``stages`` maps a
    stage name to ``(file suffix, function name)`` pairs; a function's calls are matched by its
    code object, so a method is named by its bare name. ``clock``: seconds (wall time)."""

    def __init__(
        self,
        stages: dict[str, list[tuple[str, str]]],
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.stages, self.clock = stages, clock
        self.times: dict[str, float] = {s: 0.0 for s in stages} | {GLUE: 0.0}
        self._codes: dict[object, str | None] = {}
        self._stack: list[tuple[object, str]] = []
        self._t = 0.0

    def _stage(self, code) -> str | None:
        try:
            return self._codes[code]
        except KeyError:
            fname = code.co_filename.replace("\\", "/")
            hit = next(
                (
                    s
                    for s, funcs in self.stages.items()
                    if any(fname.endswith(f) and code.co_name == g for f, g in funcs)
                ),
                None,
            )
            self._codes[code] = hit
            return hit

    def _charge(self) -> None:
        t = self.clock()
        self.times[self._stack[-1][1] if self._stack else GLUE] += t - self._t
        self._t = t

    def _hook(self, frame, event, _arg) -> None:
        if event == "call":
            stage = self._stage(frame.f_code)
            if stage is not None:
                self._charge()
                self._stack.append((frame, stage))
        elif event == "return" and self._stack and self._stack[-1][0] is frame:
            self._charge()
            self._stack.pop()

    def __enter__(self) -> StageProfiler:
        self._t = self.clock()
        sys.setprofile(self._hook)
        return self

    def __exit__(self, *exc) -> None:
        sys.setprofile(None)
        self._charge()
        self._stack.clear()


def stage_breakdown() -> dict:
    """One plan of ``symmetric`` (its own preset, seed 0) under :class:`StageProfiler`: each
    stage's share of the profiled plan and its time per iteration (inflated by the profiler's
    hook, so only the shares are meaningful)."""
    sc = load_scenario("symmetric")
    planner = ImageSpaceRRT(sc.system(), replace(sc.options, time_limit=math.inf))
    with StageProfiler(STAGES) as prof:
        res = planner.plan(sc.q_init, sc.desired_features, seed=0)
    total = sum(prof.times.values())
    it = res.stats.iterations
    return {
        "iterations": it,
        "law_evaluations": res.stats.law_evaluations,
        "profiled_total_s": total,
        "stages": {
            k: {"share": v / total, "us_per_iteration_profiled": v / it * 1e6}
            for k, v in sorted(prof.times.items(), key=lambda kv: -kv[1])
        },
    }
