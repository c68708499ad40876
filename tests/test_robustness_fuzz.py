"""Hypothesis fuzzing of the two loaders users feed by hand: scenario files and plan files.

Whatever the input, a loader either returns or raises the project's own error
(:class:`ScenarioError`, :class:`PlanFileError`) with a one-line message; never a ``TypeError``,
``IndexError``, ``KeyError``, ... Derandomised (the same examples on every run) and sized to run
in a few seconds.
"""

from __future__ import annotations

import copy
import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reactionless.errors import PlanFileError, ReactionlessError, ScenarioError
from reactionless.planfile import read_plan
from reactionless.scenario import load_scenario, scenario_from_dict
from robustness_cases import make_valid_plan, symmetric_text

FUZZ = settings(
    max_examples=250,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

TEXT = symmetric_text()
BASE = tomllib.loads(TEXT)


def one_line(exc: BaseException) -> None:
    msg = str(exc)
    assert msg and "\n" not in msg, repr(msg)


# -- values a TOML file can hold ---------------------------------------------------------------
scalars = st.one_of(
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.integers(min_value=-3, max_value=20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-10, max_value=10),
    st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["table1", "physical", "arm1_camera", "arm2_camera", "cam1", "measured"]),
    st.datetimes(),
    st.dates(),
    st.times(),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=6),
        st.dictionaries(st.text(max_size=8), inner, max_size=4),
    ),
    max_leaves=12,
)
KEYS = sorted(
    {
        "name",
        "robot",
        "builtin",
        "urdf",
        "features",
        "count",
        "corner",
        "cameras",
        "frame",
        "fx",
        "width",
        "target",
        "corners",
        "center",
        "normal",
        "up",
        "initial",
        "joint_positions",
        "base_quaternion",
        "desired",
        "planner",
        "radius",
        "dt",
        "law",
        "rtol",
    }
)


def paths(node, prefix=()):
    """Every (container path, key) of a nested TOML document."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix, k
            yield from paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield prefix, i
            yield from paths(v, (*prefix, i))


def at(doc, path):
    for k in path:
        doc = doc[k]
    return doc


@st.composite
def mutated_scenarios(draw):
    doc = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 3))):
        where, key = draw(st.sampled_from(list(paths(doc))))
        parent = at(doc, where)
        old = parent[key]
        action = draw(st.sampled_from(["replace", "perturb", "delete", "add", "resize"]))
        if action == "replace":
            parent[key] = draw(values)
        elif action == "perturb" and isinstance(old, int | float) and not isinstance(old, bool):
            parent[key] = draw(
                st.one_of(
                    st.floats(allow_nan=True, allow_infinity=True),
                    st.just(-old),
                    st.just(0),
                    st.floats(min_value=0.5, max_value=2.0).map(lambda f, o=old: o * f),
                    st.floats(-1e-3, 1e-3).map(lambda f, o=old: o + f),
                )
            )
        elif action == "delete":
            del parent[key]
        elif action == "add" and isinstance(parent, dict):
            parent[draw(st.one_of(st.sampled_from(KEYS), st.text(max_size=6)))] = draw(values)
        elif action == "resize" and isinstance(old, list):
            if old and draw(st.booleans()):
                parent[key] = old[: draw(st.integers(0, len(old) - 1))]
            else:
                parent[key] = [*old, *draw(st.lists(values, min_size=1, max_size=3))]
    return doc


@FUZZ
@given(doc=mutated_scenarios(), features=st.sampled_from([None, None, 6, 10]))
def test_scenario_loader_raises_only_scenario_errors(doc, features):
    try:
        sc = scenario_from_dict(doc, "fuzz.toml", None, features)
    except ScenarioError as exc:
        one_line(exc)
        assert str(exc).startswith("fuzz.toml: ")
    else:
        assert np.all(np.isfinite(sc.q_init)) and np.all(np.isfinite(sc.desired_features))


ALPHABET = st.sampled_from(list("[]{}=,.\"'#\n -+_0123456789eEinfatrus") + ["nan", "inf", "\\"])


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@FUZZ
@given(
    start=st.integers(0, len(TEXT)),
    cut=st.integers(0, 12),
    insert=st.lists(ALPHABET, max_size=8).map("".join),
)
def test_edited_scenario_text_raises_only_scenario_errors(folder, start, cut, insert):
    path = folder / "edited.toml"
    path.write_text(TEXT[:start] + insert + TEXT[start + cut :])
    try:
        load_scenario(str(path))
    except ScenarioError as exc:
        one_line(exc)
        assert str(exc).startswith(f"{path}: ")


# -- plan files ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def plan_bytes(tmp_path_factory) -> bytes:
    return make_valid_plan(tmp_path_factory.mktemp("plan") / "valid.npz").read_bytes()


@pytest.fixture(scope="module")
def plan_content(plan_bytes, tmp_path_factory):
    path = tmp_path_factory.mktemp("content") / "valid.npz"
    path.write_bytes(plan_bytes)
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    return arrays, json.loads(str(arrays.pop("meta")))


def use(plan) -> None:
    """What the commands do with a loaded plan: rebuild the robot and cameras, re-check it."""
    from reactionless.verify import verify_plan

    plan.robot()
    plan.mounts()
    plan.configurations()
    plan.velocities_local()
    verify_plan(plan)


@FUZZ
@given(
    data=st.data(),
    kind=st.sampled_from(["truncate", "flip", "splice"]),
)
def test_damaged_plan_bytes_raise_only_plan_file_errors(folder, plan_bytes, data, kind):
    b = bytearray(plan_bytes)
    n = len(b)
    if kind == "truncate":
        b = b[: data.draw(st.integers(0, n - 1))]
    elif kind == "flip":
        for i in data.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=4)):
            b[i] ^= data.draw(st.integers(1, 255))
    else:
        i = data.draw(st.integers(0, n))
        b[i : i + data.draw(st.integers(0, 64))] = data.draw(st.binary(max_size=64))
    path = folder / "damaged.npz"
    path.write_bytes(bytes(b))
    try:
        plan = read_plan(path)
        use(plan)
    except PlanFileError as exc:
        one_line(exc)
    except ReactionlessError as exc:  # e.g. a configuration the robot refuses, still one line
        one_line(exc)


json_values = st.recursive(
    st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-5, 40),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(max_size=10),
    ),
    lambda inner: st.one_of(
        st.lists(inner, max_size=5), st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=10,
)


def _array(shape: tuple[int, ...], dtype: str, fill: float) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        return np.full(shape, fill).astype(dtype)


arrays_any = st.builds(
    _array,
    st.lists(st.integers(0, 16), max_size=3).map(tuple),
    st.sampled_from(["f8", "f4", "i8", "b", "c16", "U3"]),
    st.sampled_from([0, 1, -1, np.nan, np.inf, 0.5]),
)


@FUZZ
@given(data=st.data())
def test_tampered_plan_content_raises_only_plan_file_errors(folder, plan_content, data):
    arrays0, meta0 = plan_content
    arrays = dict(arrays0)
    meta = copy.deepcopy(meta0)
    for _ in range(data.draw(st.integers(1, 3))):
        target = data.draw(st.sampled_from(["meta", "meta", "array"]))
        if target == "meta":
            where, key = data.draw(st.sampled_from(list(paths(meta))))
            parent = at(meta, where)
            if data.draw(st.booleans()) and isinstance(parent, dict):
                del parent[key]
            else:
                parent[key] = data.draw(json_values)
        else:
            key = data.draw(st.sampled_from(sorted(arrays)))
            how = data.draw(st.sampled_from(["replace", "delete", "reshape", "poke"]))
            if how == "replace":
                arrays[key] = data.draw(arrays_any)
            elif how == "delete":
                del arrays[key]
            elif how == "reshape" and arrays[key].size:
                arrays[key] = arrays[key].reshape(-1)[: data.draw(st.integers(0, 30))]
            elif how == "poke" and arrays[key].size and arrays[key].dtype.kind == "f":
                a = arrays[key].copy()
                a.flat[data.draw(st.integers(0, a.size - 1))] = data.draw(
                    st.floats(allow_nan=True, allow_infinity=True)
                )
                arrays[key] = a
    path = folder / "tampered.npz"
    np.savez(path, meta=np.array(json.dumps(meta)), **arrays)
    try:
        plan = read_plan(path)
        use(plan)
    except PlanFileError as exc:
        one_line(exc)
    except ReactionlessError as exc:
        one_line(exc)
