"""The inputs and helpers of the bad-input cases (``tests/robustness_cases.py``): the ``Case``
record, the files a case writes, the section names of docs/errors.md."""

from __future__ import annotations

import json
import re
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

SCENARIO = "bad.toml"
PLAN = "plan.npz"


@dataclass(frozen=True)
class Case:
    """One bad input.

    Attributes:
        id: short name (test id).
        group: section of docs/errors.md.
        input: what the user did (Markdown).
        message: the whole stderr output, one line.
        setup: writes the input files into a folder, returns the command-line arguments.
        exit_code: expected exit status.
        needs_plan: ``setup`` takes a valid plan file as second argument (plan-file cases).
        unless_root: cannot be provoked as root (file permissions); skipped then.
        varies_after: see :attr:`stable`.
    """

    id: str
    group: str
    input: str
    message: str
    setup: Callable[..., list[str]]
    exit_code: int = 2
    needs_plan: bool = False
    unless_root: bool = False
    varies_after: str = ""

    @property
    def stable(self) -> str:
        """The part of ``message`` the test holds exactly: all of it, or (for wording that
        comes from Python's ``argparse`` and differs between Python versions) up to and
        including ``varies_after``."""
        if not self.varies_after:
            return self.message
        return self.message[: self.message.index(self.varies_after) + len(self.varies_after)]


# -- inputs -------------------------------------------------------------------------------------
def symmetric_text() -> str:
    from reactionless.scenario import scenario_text

    return scenario_text("symmetric")[0]


def edited(text: str, *edits: tuple[str, str]) -> str:
    """Apply ``(old, new)`` replacements; ``old`` may be ``re:PATTERN`` (first match only)."""
    for old, new in edits:
        if old.startswith("re:"):
            text, n = re.subn(old[3:], new, text, count=1, flags=re.MULTILINE)
        else:
            n = text.count(old)
            text = text.replace(old, new, 1)
        assert n, f"edit {old!r} does not apply"
    return text


def plan_args(scenario: str = SCENARIO, *extra: str) -> list[str]:
    return ["plan", "--scenario", scenario, "--out", PLAN, "--quiet", *extra]


def scenario_edit(*edits: tuple[str, str], files: dict[str, str] | None = None):
    """A setup writing ``bad.toml`` = symmetric with ``edits`` (and other ``files``)."""

    def setup(folder: Path) -> list[str]:
        (folder / SCENARIO).write_text(edited(symmetric_text(), *edits))
        for name, text in (files or {}).items():
            (folder / name).write_text(text)
        return plan_args()

    return setup


def args_only(*args: str, files: dict[str, str | bytes] | None = None, dirs: tuple = ()):
    def setup(folder: Path) -> list[str]:
        for d in dirs:
            (folder / d).mkdir(parents=True, exist_ok=True)
        for name, content in (files or {}).items():
            path = folder / name
            if isinstance(content, bytes):
                path.write_bytes(content)
            else:
                path.write_text(content)
        return list(args)

    return setup


def readonly_folder(folder: Path) -> list[str]:
    (folder / "ro").mkdir()
    (folder / "ro").chmod(0o555)
    return ["plan", "--out", "ro/p.npz", "--quiet"]


def _fifo(*args: str):
    """A setup making a named pipe ``pipe`` (not a regular file) before running ``args``."""

    def setup(folder: Path) -> list[str]:
        import os

        os.mkfifo(folder / "pipe")
        return list(args)

    return setup


def urdf(*edits: tuple[str, str]) -> str:
    from reactionless.robot import builtin_urdf

    return edited(builtin_urdf("table1"), *edits)


ROBOT_URDF = ('builtin = "table1"', 'urdf = "robot.urdf"')

#: A one-joint arm and a robot SPEC mounting it on a 10 kg bus (the robot SPEC cases).
ARM_URDF = """<robot name="arm"><link name="l0"/><link name="l1"><inertial><mass value="1"/>
<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>
"""
SPEC = """[base]
mass = 10.0
size = [0.5, 0.5, 0.5]
[[arms]]
urdf = "arm.urdf"
end_effector = "l1"
camera = { name = "cam" }
"""


def _spec_case(folder: Path, arm: bool = True, edits: tuple = ()) -> list[str]:
    """``robot build spec.toml`` with the SPEC edited; ``arm``: write the arm URDF."""
    (folder / "spec.toml").write_text(edited(SPEC, *edits))
    if arm:
        (folder / "arm.urdf").write_text(ARM_URDF)
    return ["robot", "build", "spec.toml", "--out", "robot.urdf"]


def _ur5_scenario(folder: Path, *edits: tuple[str, str]) -> list[str]:
    """The shipped ur5-single scenario with ``edits``, as ``ur5.toml`` beside its SPEC."""
    from importlib import resources

    root = resources.files("reactionless") / "scenarios"
    (folder / "robots").mkdir()
    (folder / "robots" / "ur5-single.toml").write_text(
        (root / "robots" / "ur5-single.toml").read_text()
    )
    (folder / "ur5.toml").write_text(edited((root / "ur5-single.toml").read_text(), *edits))
    return plan_args("ur5.toml")


CAM1_TARGET = "re:^target = \\{ center = \\[6.732050807569, 3.982050807569, 0.0\\].*$"
DESIRED = "re:^joint_positions = \\[0.03, .*$"
INITIAL = "re:^joint_positions = \\[0.0, 0.523598775598, .*$"


def target(corners: str) -> tuple[str, str]:
    return (CAM1_TARGET, f"target = {{ corners = {corners} }}")


# -- plan files ---------------------------------------------------------------------------------
def make_valid_plan(path: Path) -> Path:
    """A small valid plan file (symmetric, seed 0, a 30-iteration budget: a partial plan)."""
    from dataclasses import replace

    from reactionless.planfile import write_plan
    from reactionless.planner import ImageSpaceRRT
    from reactionless.scenario import load_scenario

    sc = load_scenario("symmetric")
    opts = replace(sc.options, max_iterations=30)
    res = ImageSpaceRRT(sc.system(), opts).plan(sc.q_init, sc.desired_features, seed=0)
    return write_plan(path, res, sc.robot, sc.mounts, opts, sc.data)


def _load(plan: Path) -> dict[str, np.ndarray]:
    with np.load(plan, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def plan_variant(change: Callable[[dict[str, np.ndarray]], None], compressed: bool = True):
    """A setup writing ``plan.npz`` = the valid plan with ``change`` applied to its arrays."""

    def setup(folder: Path, plan: Path) -> list[str]:
        arrays = _load(plan)
        change(arrays)
        (np.savez_compressed if compressed else np.savez)(folder / PLAN, **arrays)
        return ["verify", PLAN]

    return setup


def meta_variant(change: Callable[[dict], None]):
    def arrays_change(arrays: dict[str, np.ndarray]) -> None:
        meta = json.loads(str(arrays["meta"]))
        change(meta)
        arrays["meta"] = np.array(json.dumps(meta))

    return plan_variant(arrays_change)


def plan_bytes(change: Callable[[bytes], bytes]):
    def setup(folder: Path, plan: Path) -> list[str]:
        (folder / PLAN).write_bytes(change(plan.read_bytes()))
        return ["verify", PLAN]

    return setup


def _corrupt_member(data: bytes) -> bytes:
    """Flip bytes inside the compressed data of the ``joint_positions`` member."""
    import io

    with zipfile.ZipFile(io.BytesIO(data)) as z:
        info = z.getinfo("joint_positions.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra) + 40
    b = bytearray(data)
    for i in range(start, start + 16):
        b[i] ^= 0xFF
    return bytes(b)


def _pickled(folder: Path, plan: Path) -> list[str]:
    arrays = _load(plan)
    arrays["stats_object"] = np.array([{"evil": 1}], dtype=object)
    np.savez(folder / PLAN, **arrays, allow_pickle=True)
    return ["verify", PLAN]


def _npy(folder: Path, plan: Path) -> list[str]:
    np.save(folder / "plan.npy", np.zeros(3))
    return ["verify", "plan.npy"]


def _set(d: dict, key: str, value) -> None:
    d[key] = value


def _delete(d: dict, key: str) -> None:
    del d[key]


# -- the cases ----------------------------------------------------------------------------------
def execute_plan_file(*extra: str):
    """A setup running ``execute`` on the valid plan (Table I robot) with ``extra`` options."""

    def setup(folder: Path, plan: Path) -> list[str]:
        (folder / PLAN).write_bytes(plan.read_bytes())
        return ["execute", PLAN, "--out", "exec.npz", *extra]

    return setup


def animate_setup(*extra: str, plan_change: Callable[[dict], None] | None = None):
    """A setup running ``animate`` on the valid plan (``plan_change`` edits its meta first)
    with ``extra`` options."""

    def setup(folder: Path, plan: Path) -> list[str]:
        if plan_change is None:
            (folder / PLAN).write_bytes(plan.read_bytes())
        else:
            arrays = _load(plan)
            meta = json.loads(str(arrays["meta"]))
            plan_change(meta)
            arrays["meta"] = np.array(json.dumps(meta))
            np.savez_compressed(folder / PLAN, **arrays)
        return ["animate", PLAN, "--out", "page.html", *extra]

    return setup


def animate_execution(meta: dict, *keys: str):
    """A setup running ``animate exec.npz``: an execution file with ``meta`` and only the
    arrays ``keys`` (from the valid plan's first samples)."""

    def setup(folder: Path, plan: Path) -> list[str]:
        (folder / PLAN).write_bytes(plan.read_bytes())
        a = _load(plan)
        have = {"time": a["time"], "base_position": a["base_position"]}
        have.update(base_quaternion=a["base_quaternion"], joint_positions=a["joint_positions"])
        meta_all = {"format": "reactionless-execution", **meta}
        arrays = {k: have[k] for k in keys}
        np.savez_compressed(folder / "exec.npz", meta=np.array(json.dumps(meta_all)), **arrays)
        return ["animate", "exec.npz", "--out", "page.html"]

    return setup


def _mesh_visual(meta: dict) -> None:
    meta["urdf"] = meta["urdf"].replace(
        '<box size="0.5 0.5 0.5"/>', '<mesh filename="package://robot/meshes/base.stl"/>', 1
    )


S, U, O, C, P = "Scenario file", "Robot (URDF)", "Planner options", "Command line", "Plan files"
R = "Robot SPEC (`reactionless robot build`, `[robot] spec`)"
E = "reactionless: error: "
A = "Animation (`reactionless animate`)"
