"""The campaign specs shipped in the package load and cover what they say they cover."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from reactionless.campaign import load_spec
from reactionless.scenario import builtin_scenarios


def test_the_shipped_montecarlo_and_drift_specs_load():
    folder = resources.files("reactionless") / "campaigns"
    mc = load_spec(Path(str(folder / "montecarlo.toml")))
    assert {r.kind for r in mc.runs} == {"execute"} and len(mc.runs) == 40
    assert {dict(r.flight)["closed_loop"] for r in mc.runs} == {False, True}
    drift = load_spec(Path(str(folder / "executed_drift.toml")))
    assert drift.verify and len(drift.runs) == 15 * 20
    # every shipped top-level scenario (the hard suite's drift is in docs/hard.md)
    assert {r.scenario for r in drift.runs} == set(builtin_scenarios())
