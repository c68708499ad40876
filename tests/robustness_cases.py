"""Every bad input a user can meet, with the exact one-line answer and the exit code.

This single list drives ``tests/test_robustness_cli.py`` (each case is run through the command
line and must print exactly ``message`` on one stderr line and exit with ``exit_code``) and
``tools/make_errors_doc.py`` (which renders ``docs/errors.md`` from it; a test checks the file is
up to date). Add a case here, run ``python tools/make_errors_doc.py``, and both stay in step.

Each case's ``setup(folder)`` writes its input files into ``folder`` (the working directory of
the run) and returns the command-line arguments. Scenario cases edit the shipped ``symmetric``
scenario the way a user would by hand and save it as ``bad.toml``.
"""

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

CASES: list[Case] = [
    # scenario file: reading and syntax
    Case(
        "scenario-not-found",
        S,
        "`--scenario missing.toml` (no such file)",
        E + "missing.toml: cannot read scenario: No such file or directory",
        args_only(*plan_args("missing.toml")),
    ),
    Case(
        "scenario-unknown-builtin",
        S,
        "`--scenario symetric` (typo of a built-in name)",
        E + "no scenario 'symetric': not a built-in nor a file; did you mean 'symmetric'?",
        args_only(*plan_args("symetric")),
    ),
    Case(
        "scenario-folder",
        S,
        "`--scenario folder.toml`, a folder",
        E + "folder.toml: cannot read scenario: is a folder, expected a .toml file",
        args_only(*plan_args("folder.toml"), dirs=("folder.toml",)),
    ),
    Case(
        "scenario-not-utf8",
        S,
        "a scenario file that is not text",
        E + "bad.toml: cannot read scenario: not UTF-8 text (byte 0); expected a TOML file",
        args_only(*plan_args(), files={SCENARIO: b"\xff\xfe\x00binary"}),
    ),
    Case(
        "toml-syntax",
        S,
        "`fx = 800.0` → `fx = 800,0` (not TOML)",
        E + "bad.toml: not valid TOML: Expected newline or end of document after a statement "
        "(at line 17, column 9)",
        scenario_edit(("fx = 800.0", "fx = 800,0")),
        varies_after="not valid TOML:",
    ),
    # unknown and missing keys
    Case(
        "unknown-top-key",
        S,
        "`[planner]` → `[planer]` (typo)",
        E + "bad.toml: planer: unknown key; did you mean 'planner'?",
        scenario_edit(("[planner]", "[planer]")),
    ),
    Case(
        "unknown-camera-key",
        S,
        "`fx = 800.0` → `fxx = 800.0` in the first `[[cameras]]`",
        E + "bad.toml: cameras[0].fxx: unknown key; did you mean 'fx'?",
        scenario_edit(("fx = 800.0", "fxx = 800.0")),
    ),
    Case(
        "unknown-key-no-hint",
        S,
        "`zoom = 2` added to the first `[[cameras]]` (nothing close)",
        E + "bad.toml: cameras[0].zoom: unknown key; expected one of name, frame, fx, fy, cx, "
        "cy, width, height, target, features, corner",
        scenario_edit(("fx = 800.0", "zoom = 2\nfx = 800.0")),
    ),
    Case(
        "unknown-key-line-break",
        S,
        'a quoted key holding a line break (`"a\\nb" = 1`) in the first `[[cameras]]`',
        E + 'bad.toml: cameras[0]."a\\nb": unknown key; expected one of name, frame, fx, fy, cx, '
        "cy, width, height, target, features, corner",
        scenario_edit(("fx = 800.0", '"a\\nb" = 1\nfx = 800.0')),
    ),
    Case(
        "unknown-target-key",
        S,
        "`normal = ...` → `norml = ...` in the first target",
        E + "bad.toml: cameras[0].target.norml: unknown key; did you mean 'normal'?",
        scenario_edit(("normal = [-1.0", "norml = [-1.0")),
    ),
    Case(
        "missing-table",
        S,
        "the `[initial]` table deleted",
        E + "bad.toml: initial: missing key; expected a table [initial] with joint_positions",
        scenario_edit(("re:^\\[initial\\](.*\\n){4}", "")),
    ),
    Case(
        "missing-camera-key",
        S,
        '`frame = "arm1_camera"` deleted',
        E + "bad.toml: cameras[0].frame: missing key; expected a string (the URDF link the "
        "camera is fixed to)",
        scenario_edit(('re:^frame = "arm1_camera".*\\n', "")),
    ),
    Case(
        "missing-target-key",
        S,
        "first target without `height`",
        E + "bad.toml: cameras[0].target.height: missing key; expected center, normal, width "
        "and height (or corners)",
        scenario_edit((", height = 0.4", "")),
    ),
    Case(
        "robot-both",
        S,
        '`urdf = "robot.urdf"` added beside `builtin`',
        E + "bad.toml: robot: give exactly one of 'builtin' (table1 | physical), 'urdf' (a path) "
        "or 'spec' (a robot SPEC for reactionless robot build)",
        scenario_edit(('builtin = "table1"', 'builtin = "table1"\nurdf = "robot.urdf"')),
    ),
    Case(
        "robot-unknown-builtin",
        S,
        '`builtin = "table1"` → `builtin = "tabel1"`',
        E + "bad.toml: robot.builtin: expected one of table1, physical, table1-dh, got "
        "'tabel1'; did you "
        "mean 'table1'?",
        scenario_edit(('builtin = "table1"', 'builtin = "tabel1"')),
    ),
    Case(
        "desired-both",
        S,
        "`[desired]` with both `joint_positions` and `features`",
        E + "bad.toml: desired: give exactly one of 'joint_positions' or 'features'",
        scenario_edit(("[desired]", "[desired]\nfeatures = [1.0]")),
    ),
    # wrong type or shape, non-finite numbers
    Case(
        "wrong-type-number",
        S,
        '`fx = 800.0` → `fx = "800"`',
        E + "bad.toml: cameras[0].fx: expected a number, got a string '800'",
        scenario_edit(("fx = 800.0", 'fx = "800"')),
    ),
    Case(
        "wrong-type-table",
        S,
        '`target = { ... }` → `target = "plate"`',
        E + "bad.toml: cameras[0].target: expected a table, got a string 'plate'",
        scenario_edit((CAM1_TARGET, 'target = "plate"')),
    ),
    Case(
        "wrong-type-list",
        S,
        "`base_position = [0.0, 0.0, 0.0]` → `base_position = 0.0`",
        E + "bad.toml: initial.base_position: expected a list of 3 numbers, got a number (0.0)",
        scenario_edit(("base_position = [0.0, 0.0, 0.0]", "base_position = 0.0")),
    ),
    Case(
        "wrong-type-boolean",
        S,
        "`count = 6` → `count = true`",
        E + "bad.toml: features.count: expected 6 or 10 (3 or 5 features per camera, 2 camera(s)), "
        "got a boolean (true); or give each [[cameras]] its own features = [...]",
        scenario_edit(("count = 6", "count = true")),
    ),
    Case(
        "wrong-shape-vector",
        S,
        "`center = [x, y, z]` → `center = [x, y]` in the first target",
        E + "bad.toml: cameras[0].target.center: expected 3 numbers, got 2",
        scenario_edit((", 3.982050807569, 0.0]", ", 3.982050807569]")),
    ),
    Case(
        "wrong-shape-nested",
        S,
        "`initial.joint_positions` with a list inside",
        E + "bad.toml: initial.joint_positions[1]: expected a number, got a list",
        scenario_edit(
            ("re:^joint_positions = \\[0.0, 0.523598775598", "joint_positions = [0.0, [0.5]")
        ),
    ),
    Case(
        "not-finite",
        S,
        "`fx = 800.0` → `fx = nan`",
        E + "bad.toml: cameras[0].fx: expected a finite number, got nan",
        scenario_edit(("fx = 800.0", "fx = nan")),
    ),
    Case(
        "not-finite-in-list",
        S,
        "`base_position = [0.0, inf, 0.0]`",
        E + "bad.toml: initial.base_position[1]: expected a finite number, got inf",
        scenario_edit(("base_position = [0.0, 0.0, 0.0]", "base_position = [0.0, inf, 0.0]")),
    ),
    Case(
        "zero-quaternion",
        S,
        "`base_quaternion = [0.0, 0.0, 0.0, 0.0]`",
        E + "bad.toml: initial.base_quaternion: expected a non-zero quaternion [x, y, z, w], got "
        "norm 0",
        scenario_edit(("[0.0, 0.0, 0.0, 1.0] #", "[0.0, 0.0, 0.0, 0.0] #")),
    ),
    # intrinsics and image size
    Case(
        "focal-zero",
        S,
        "`fy = 800.0` → `fy = 0.0`",
        E + "bad.toml: cameras[0].fy: expected a focal length > 0 [px], got 0.0",
        scenario_edit(("fy = 800.0", "fy = 0.0")),
    ),
    Case(
        "width-negative",
        S,
        "`width = 640` → `width = -640`",
        E + "bad.toml: cameras[0].width: expected a whole number of pixels > 0, got -640",
        scenario_edit(("width = 640", "width = -640")),
    ),
    Case(
        "height-fractional",
        S,
        "`height = 480` → `height = 480.5`",
        E + "bad.toml: cameras[0].height: expected a whole number of pixels > 0, got 480.5",
        scenario_edit(("height = 480", "height = 480.5")),
    ),
    # targets
    Case(
        "target-collinear",
        S,
        "first target with three collinear corners",
        E + "bad.toml: cameras[0].target: degenerate target: corners collinear",
        scenario_edit(target("[[6.7, 3.9, 0.0], [6.7, 4.0, 0.0], [6.7, 4.1, 0.0]]")),
    ),
    Case(
        "target-repeated-corner",
        S,
        "first target with a corner repeated",
        E + "bad.toml: cameras[0].target: degenerate target: corners 1 and 2 coincide",
        scenario_edit(
            target("[[6.7, 3.9, -0.1], [6.7, 4.1, -0.1], [6.7, 4.1, -0.1], [6.7, 4.0, 0.1]]")
        ),
    ),
    Case(
        "target-self-intersecting",
        S,
        "first target a bow tie (corners out of order)",
        E + "bad.toml: cameras[0].target: target polygon is self-intersecting: edge 0-1 meets "
        "edge 2-3",
        scenario_edit(
            target("[[6.7, 3.9, -0.1], [6.7, 4.1, 0.1], [6.7, 4.1, -0.1], [6.7, 3.9, 0.1]]")
        ),
    ),
    Case(
        "target-not-planar",
        S,
        "first target with one corner 1 cm off the plane",
        E + "bad.toml: cameras[0].target: target is not planar: a corner is 0.0025 m off the "
        "best-fit plane (tolerance 1e-06 x diameter = 2.83e-07 m); use PlanarTarget.rectangle "
        "or exact coordinates",
        scenario_edit(
            target("[[6.7, 3.9, -0.1], [6.7, 4.1, -0.1], [6.71, 4.1, 0.1], [6.7, 3.9, 0.1]]")
        ),
    ),
    Case(
        "target-too-few-corners",
        S,
        "first target with two corners",
        E + "bad.toml: cameras[0].target.corners: expected a list of at least 3 points "
        "[x, y, z], got a list of 2",
        scenario_edit(target("[[6.7, 3.9, 0.0], [6.7, 4.1, 0.0]]")),
    ),
    Case(
        "target-behind-camera",
        S,
        "first target moved behind its camera (`center = [-2.0, ...]`)",
        E + "bad.toml: initial: camera 'cam1' (cameras[0]): target behind the camera at the start",
        scenario_edit(("center = [6.732050807569, 3.98", "center = [-2.0, 3.98")),
    ),
    Case(
        "target-outside-image",
        S,
        "first target moved 1 m up, out of the image at the start",
        E + "bad.toml: initial: camera 'cam1' (cameras[0]): target corner 0 at (199.5, -80.5) "
        "px outside the 640 x 480 image at the start",
        scenario_edit(("3.982050807569, 0.0]", "3.982050807569, 1.0]")),
    ),
    # configurations and the desired image
    Case(
        "initial-joint-limits",
        S,
        "first initial joint angle 0.0 → 4.0 rad",
        E + "bad.toml: initial.joint_positions[0]: 4 rad outside the joint limits [-3.14159, "
        "3.14159] of joint 'arm1_joint1' at the start",
        scenario_edit(
            (
                INITIAL,
                "joint_positions = [4.0, 0.523598775598, 0.0, 0.523598775598, "
                "0.0, 0.523598775598, 0.0, 0.0, 0.523598775598, 0.0, 0.523598775598, 0.0,"
                " 0.523598775598, 0.0]",
            )
        ),
    ),
    Case(
        "initial-joint-count",
        S,
        "`initial.joint_positions` with 13 angles",
        E + "bad.toml: initial.joint_positions: expected 14 numbers (one per joint of "
        "the built-in robot 'table1', which has 14), got 13",
        scenario_edit((", 0.0]   #", "]   #")),
    ),
    Case(
        "singular-start",
        S,
        "`mu_min = 1e5` → `mu_min = 1e9` under `[planner]` (the start is below the singularity "
        "bound)",
        E + "bad.toml: initial: singularity index mu = 3.75e+05 below planner.mu_min = 1e+09 "
        "at the start",
        scenario_edit(("re:^mu_min = 1e5.*$", "mu_min = 1e9")),
    ),
    Case(
        "desired-joint-limits",
        S,
        "first desired joint angle 0.03 → -3.5 rad",
        E + "bad.toml: desired.joint_positions[0]: -3.5 rad outside the joint limits [-3.14159, "
        "3.14159] of joint 'arm1_joint1' at the desired configuration",
        scenario_edit(("joint_positions = [0.03,", "joint_positions = [-3.5,")),
    ),
    Case(
        "desired-out-of-view",
        S,
        "first desired joint angle 0.03 → 0.5 rad (target leaves the image)",
        E + "bad.toml: desired.joint_positions: camera 'cam1' (cameras[0]): target corner 0 at "
        "(48.3, -1619.8) px outside the 640 x 480 image at the desired configuration",
        scenario_edit(("joint_positions = [0.03,", "joint_positions = [0.5,")),
    ),
    Case(
        "desired-features-outside",
        S,
        "`[desired] features = [700.0, 151.1, 36943.0, 373.3, 151.1, 36943.0]` (centroid "
        "outside the image)",
        E + "bad.toml: desired.features[0:2]: camera 'cam1' (cameras[0]): centroid (700, 151.1) "
        "px outside the 640 x 480 image",
        scenario_edit((DESIRED, "features = [700.0, 151.1, 36943.0, 373.3, 151.1, 36943.0]")),
    ),
    Case(
        "desired-features-area",
        S,
        "`[desired] features = [...]` with a negative area",
        E + "bad.toml: desired.features[5]: camera 'cam2' (cameras[1]): expected an area > 0 "
        "px^2, got -36943",
        scenario_edit((DESIRED, "features = [265.7, 151.1, 36943.0, 373.3, 151.1, -36943.0]")),
    ),
    Case(
        "desired-features-count",
        S,
        "`[desired] features = [...]` with 6 numbers, planned with `--features 10`",
        E + "bad.toml: desired.features: expected 10 numbers for 10 features (cam1.xg, cam1.yg, "
        "cam1.a, cam1.p0.x, cam1.p0.y, cam2.xg, cam2.yg, cam2.a, cam2.p0.x, cam2.p0.y), got 6",
        lambda folder: (
            scenario_edit((DESIRED, "features = [265.7, 151.1, 36943.0, 373.3, 151.1, 36943.0]"))(
                folder
            )
            + ["--features", "10"]
        ),
    ),
    # features
    Case(
        "feature-count",
        S,
        "`count = 6` → `count = 8`",
        E + "bad.toml: features.count: expected 6 or 10 (3 or 5 features per camera, 2 camera(s)), "
        "got an integer (8); or give each [[cameras]] its own features = [...]",
        scenario_edit(("count = 6", "count = 8")),
    ),
    Case(
        "feature-corner",
        S,
        "`corner = 0` → `corner = 4`, planned with `--features 10` (a rectangle has 4 corners)",
        E + "bad.toml: features.corner: expected an index below 4 (cameras[0].target has 4 "
        "corners), got 4",
        lambda folder: scenario_edit(("corner = 0", "corner = 4"))(folder) + ["--features", "10"],
    ),
    Case(
        "feature-bound",
        S,
        'both `[[cameras]]` get `features = ["centroid", "area", "orientation", "corner"]` '
        "(6 + 6 features; the built-in robot has 14 joints)",
        E + "bad.toml: cameras: 12 features in all (6 + 6) exceed the 11 dimensions of the "
        "reactionless null space (14 joints - 3)",
        scenario_edit(
            *[
                (
                    f'frame = "arm{k}_camera"',
                    f'frame = "arm{k}_camera"\n'
                    'features = ["centroid", "area", "orientation", "corner"]',
                )
                for k in (1, 2)
            ]
        ),
    ),
    Case(
        "feature-list",
        S,
        'camera 1 gets `features = ["centroid", "orientation"]` (no area)',
        E + "bad.toml: cameras[0].features: feature list ['centroid', 'orientation'] is not one "
        'of ["centroid", "area"] | ["centroid", "area", "corner"] | ["centroid", "area", '
        '"orientation"] | ["centroid", "area", "orientation", "corner"]',
        scenario_edit(
            (
                'frame = "arm1_camera"',
                'frame = "arm1_camera"\nfeatures = ["centroid", "orientation"]',
            )
        ),
    ),
    Case(
        "feature-camera-corner",
        S,
        "camera 1 gets `corner = 2` without a features list of its own",
        E + "bad.toml: cameras[0].corner: give it with the camera's own features list, one "
        "that has 'corner'",
        scenario_edit(('frame = "arm1_camera"', 'frame = "arm1_camera"\ncorner = 2')),
    ),
    Case(
        "feature-orientation-square",
        S,
        'camera 1 gets `features = ["centroid", "area", "orientation"]` and a square target '
        "(`width = 0.6, height = 0.6`)",
        E + "bad.toml: cameras[0].features: 'orientation' needs a target with a principal axis; "
        "this target's second moments are equal in every direction (a square or a regular "
        "polygon)",
        scenario_edit(
            (
                'frame = "arm1_camera"',
                'frame = "arm1_camera"\nfeatures = ["centroid", "area", "orientation"]',
            ),
            ("width = 0.6, height = 0.4", "width = 0.6, height = 0.6"),
        ),
    ),
    Case(
        "feature-count-cli",
        C,
        "`plan --features 8`",
        E + "builtin:symmetric: --features: expected 6 or 10 (3 or 5 features per camera, 2 "
        "camera(s)), got an integer (8); or give each [[cameras]] its own features = [...]",
        args_only("plan", "--features", "8"),
    ),
    Case(
        "feature-count-one-camera",
        S,
        "a one-camera scenario (the UR5 of `ur5-single`) with `count = 6`",
        E + "ur5.toml: features.count: expected 3 or 5 (3 or 5 features per camera, 1 camera(s)), "
        "got an integer (6); or give each [[cameras]] its own features = [...]",
        lambda folder: _ur5_scenario(folder, ("count = 3", "count = 6")),
    ),
    Case(
        "mu-min-both",
        O,
        "`[planner]` with both `mu_min = 1e5` and `mu_min_relative = 0.25`",
        E + "bad.toml: planner.mu_min_relative: give either mu_min or mu_min_relative, not both",
        scenario_edit(("mu_min = 1e5", "mu_min = 1e5\nmu_min_relative = 0.25")),
    ),
    Case(
        "mu-min-relative-range",
        O,
        "`mu_min = 1e5` → `mu_min_relative = 1.5`",
        E + "bad.toml: planner.mu_min_relative: expected a fraction of mu at the start in [0, 1), "
        "got 1.5",
        scenario_edit(("re:^mu_min = 1e5.*$", "mu_min_relative = 1.5")),
    ),
    # robot SPEC (reactionless robot build)
    Case(
        "spec-missing-arm",
        R,
        "`robot build spec.toml` whose arm URDF `arm.urdf` does not exist",
        E + "spec.toml: arms[0].urdf: cannot read arm URDF: file 'arm.urdf' not found (relative "
        "to the file that names it)",
        lambda folder: _spec_case(folder, arm=False),
    ),
    Case(
        "spec-unknown-link",
        R,
        '`robot build spec.toml` with `end_effector = "hand"`, a link the arm does not have',
        E + "spec.toml: arms[0]: no link 'hand' in arm.urdf; its links are ['l0', 'l1']",
        lambda folder: _spec_case(
            folder, edits=(('end_effector = "l1"', 'end_effector = "hand"'),)
        ),
    ),
    Case(
        "spec-zero-mass",
        R,
        "`robot build spec.toml` with `mass = 0.0` for the bus",
        E + "spec.toml: base.mass: expected a number > 0, got 0.0",
        lambda folder: _spec_case(folder, edits=(("mass = 10.0", "mass = 0.0"),)),
    ),
    Case(
        "spec-bad-inertia",
        R,
        "`robot build spec.toml` with `inertia = [1.0, 1.0, 5.0]` for the bus",
        E + "spec.toml: base.inertia: not the inertia of a rigid body (positive definite, "
        "principal moments I1 + I2 >= I3), eigenvalues 1, 1, 5",
        lambda folder: _spec_case(
            folder, edits=(("mass = 10.0", "mass = 10.0\ninertia = [1.0, 1.0, 5.0]"),)
        ),
    ),
    Case(
        "scenario-spec-missing",
        R,
        '`builtin = "table1"` → `spec = "robot.toml"`, no such file',
        E + "bad.toml: robot.spec: no robot SPEC file 'robot.toml' (relative to the scenario file)",
        scenario_edit(('builtin = "table1"', 'spec = "robot.toml"')),
    ),
    # robot (URDF)
    Case(
        "urdf-missing",
        U,
        '`builtin = "table1"` → `urdf = "robot.urdf"`, no such file',
        E + "bad.toml: robot.urdf: cannot read URDF 'robot.urdf' (relative to the scenario "
        "file): No such file or directory",
        scenario_edit(ROBOT_URDF),
    ),
    Case(
        "urdf-unreadable",
        U,
        "`robot.urdf` is not XML",
        E + "bad.toml: robot.urdf: 'robot.urdf': cannot parse URDF: not XML (syntax error: "
        "line 1, column 0)",
        scenario_edit(ROBOT_URDF, files={"robot.urdf": "this is not a robot\n"}),
    ),
    Case(
        "urdf-invalid",
        U,
        "`robot.urdf` whose first joint has no `<limit>`",
        E + "bad.toml: robot.urdf: 'robot.urdf': cannot parse URDF: Joint [arm1_joint1] is of "
        "type REVOLUTE but it does not specify limits",
        scenario_edit(
            ROBOT_URDF,
            files={"robot.urdf": urdf(("re:^ *<limit lower=.*\\n", ""))},
        ),
        varies_after="cannot parse URDF:",
    ),
    Case(
        "urdf-no-camera-frame",
        U,
        "`robot.urdf` without the link `arm1_camera` (renamed `arm1_tool`)",
        E + "bad.toml: cameras[0].frame: frame 'arm1_camera' not in the model; did you mean "
        "'arm2_camera'? links: base, arm1_link1, arm1_link2, arm1_link3, arm1_link4, arm1_link5, "
        "arm1_link6, arm1_link7, arm1_tool, arm2_link1, arm2_link2, arm2_link3, arm2_link4, "
        "arm2_link5, arm2_link6, arm2_link7, arm2_camera",
        scenario_edit(
            ROBOT_URDF,
            files={
                "robot.urdf": urdf(
                    ('"arm1_camera"', '"arm1_tool"'), ('"arm1_camera"', '"arm1_tool"')
                )
            },
        ),
    ),
    Case(
        "camera-frame-typo",
        U,
        '`frame = "arm1_camera"` → `frame = "arm1_camra"` (built-in robot)',
        E + "bad.toml: cameras[0].frame: frame 'arm1_camra' not in the model; did you mean "
        "'arm1_camera'? links: base, arm1_link1, arm1_link2, arm1_link3, arm1_link4, "
        "arm1_link5, arm1_link6, arm1_link7, arm1_camera, arm2_link1, arm2_link2, arm2_link3, "
        "arm2_link4, arm2_link5, arm2_link6, arm2_link7, arm2_camera",
        scenario_edit(('frame = "arm1_camera"', 'frame = "arm1_camra"')),
    ),
    Case(
        "urdf-joint-count",
        U,
        "`robot.urdf` with `arm2_joint7` fixed (13 joints, the scenario gives 14 angles)",
        E + "bad.toml: initial.joint_positions: expected 13 numbers (one per joint of "
        "the URDF 'robot.urdf', which has 13), got 14",
        scenario_edit(
            ROBOT_URDF,
            files={
                "robot.urdf": urdf(
                    ('name="arm2_joint7" type="revolute"', 'name="arm2_joint7" type="fixed"')
                )
            },
        ),
    ),
    # planner options
    Case(
        "option-unknown",
        O,
        "`radus = 0.5` under `[planner]`",
        E + "bad.toml: planner.radus: unknown key; did you mean 'radius'?",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\nradus = 0.5")),
    ),
    Case(
        "option-dt-negative",
        O,
        "`dt = -0.1` under `[planner]`",
        E + "bad.toml: planner.dt: expected a finite number > 0 [s], got a number (-0.1)",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\ndt = -0.1")),
    ),
    Case(
        "option-integrator",
        O,
        '`integrator = "rk45"` under `[planner]`',
        E + 'bad.toml: planner.integrator: expected "rk4" or "euler", got a string \'rk45\'',
        scenario_edit(("re:^\\[planner\\].*$", '[planner]\nintegrator = "rk45"')),
    ),
    Case(
        "option-rate-limit",
        O,
        "`joint_velocity_limit = -1.0` under `[planner]`",
        E + "bad.toml: planner.joint_velocity_limit: expected a number > 0 [rad/s], a list of "
        "them (one per joint), or none, got a number (-1.0)",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\njoint_velocity_limit = -1.0")),
    ),
    Case(
        "option-min-clearance-negative",
        O,
        "`min_clearance = -0.01` under `[planner]` (a negative collision margin)",
        E + "bad.toml: planner.min_clearance: expected a finite number >= 0 [m], got a number "
        "(-0.01)",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\nmin_clearance = -0.01")),
    ),
    Case(
        "start-collision",
        O,
        "`min_clearance = 0.5` under `[planner]` (the start's two first links are 0.42 m apart)",
        E + "bad.toml: initial: collision constraint violated (arm1_link1_0 and arm2_link1_0 "
        "0.42 m apart, below min_clearance = 0.5 m) at the start",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\nmin_clearance = 0.5")),
    ),
    Case(
        "option-collision-check",
        O,
        '`collision_check = "yes"` under `[planner]` (not true/false)',
        E + "bad.toml: planner.collision_check: expected true/false, got a string 'yes'",
        scenario_edit(("re:^\\[planner\\].*$", '[planner]\ncollision_check = "yes"')),
    ),
    Case(
        "option-rate-limit-length",
        O,
        "`joint_velocity_limit = [1.0, 2.0]` under `[planner]` (not one per joint)",
        E + "bad.toml: planner.joint_velocity_limit: expected one number or 14 (one per joint), "
        "got a list of 2",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\njoint_velocity_limit = [1.0, 2.0]")),
    ),
    Case(
        "option-alpha-zero",
        O,
        "`alpha_deg = 0` under `[planner]` (alpha outside (0, 180] deg)",
        E + "bad.toml: planner.alpha_deg: expected 0 < alpha <= 180, got an integer (0)",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\nalpha_deg = 0")),
    ),
    Case(
        "option-alpha-large",
        O,
        "`alpha_deg = 200` under `[planner]`",
        E + "bad.toml: planner.alpha_deg: expected 0 < alpha <= 180, got an integer (200)",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\nalpha_deg = 200")),
    ),
    Case(
        "option-k-zero",
        O,
        "`goal_bias_period = 0` under `[planner]` (k < 1)",
        E + "bad.toml: planner.goal_bias_period: expected an integer k >= 1, got an integer (0)",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\ngoal_bias_period = 0")),
    ),
    Case(
        "option-radius-zero",
        O,
        "`radius = 0.0` under `[planner]` (r <= 0)",
        E + "bad.toml: planner.radius: expected a finite number > 0, got a number (0.0)",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\nradius = 0.0")),
    ),
    Case(
        "option-wrong-type",
        O,
        "`max_iterations = 1.5e4` under `[planner]`",
        E + "bad.toml: planner.max_iterations: expected an integer >= 1, got a number (15000.0)",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\nmax_iterations = 1.5e4")),
    ),
    Case(
        "option-nan",
        O,
        "`gain = nan` under `[planner]`",
        E + "bad.toml: planner.gain: expected a finite number, got nan",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\ngain = nan")),
    ),
    Case(
        "cli-max-iterations",
        C,
        "`plan --max-iterations 0`",
        E + "--max-iterations: expected an integer >= 1, got 0",
        args_only("plan", "--max-iterations", "0"),
    ),
    Case(
        "cli-time-limit",
        C,
        "`plan --time-limit -1`",
        E + "--time-limit: expected a number > 0 [s], got -1.0",
        args_only("plan", "--time-limit", "-1"),
    ),
    Case(
        "cli-seed",
        C,
        "`plan --seed one`",
        "reactionless plan: error: argument --seed: invalid int value: 'one'",
        args_only("plan", "--seed", "one"),
        varies_after="argument --seed:",
    ),
    Case(
        "cli-seed-negative",
        C,
        "`plan --seed -1`",
        E + "--seed: expected an integer >= 0, got -1",
        args_only("plan", "--seed", "-1"),
    ),
    Case(
        "cli-duration-zero",
        C,
        "`servo --duration 0`",
        E + "--duration: expected a finite number > 0 [s], got 0.0",
        args_only("servo", "--duration", "0"),
    ),
    Case(
        "cli-duration-negative",
        C,
        "`servo --duration -3`",
        E + "--duration: expected a finite number > 0 [s], got -3.0",
        args_only("servo", "--duration", "-3"),
    ),
    Case(
        "cli-duration-nan",
        C,
        "`servo --duration nan`",
        E + "--duration: expected a finite number > 0 [s], got nan",
        args_only("servo", "--duration", "nan"),
    ),
    Case(
        "cli-duration-inf",
        C,
        "`servo --duration inf`",
        E + "--duration: expected a finite number > 0 [s], got inf",
        args_only("servo", "--duration", "inf"),
    ),
    Case(
        "cli-rows-unknown",
        C,
        "`reproduce --rows symmetric:x`",
        E + "--rows 'symmetric:x': expected SCENARIO[:FEATURES]",
        args_only("reproduce", "--rows", "symmetric:x", "--out", "r"),
    ),
    Case(
        "cli-seeds-huge",
        C,
        "`reproduce --seeds 100000000000000000000`",
        E + "--seeds: expected at most 100000 seeds per row, got 100000000000000000000",
        args_only("reproduce", "--seeds", "100000000000000000000", "--out", "r"),
    ),
    Case(
        "cli-rows-empty",
        C,
        "`reproduce --rows ''`",
        E + "--rows '': expected SCENARIO[:FEATURES]",
        args_only("reproduce", "--rows", "", "--out", "r"),
    ),
    Case(
        "cli-unknown-command",
        C,
        "`reactionless plna`",
        "reactionless: error: argument COMMAND: invalid choice: 'plna' (choose from 'robot', "
        "'scenarios', ...)",
        args_only("plna"),
        varies_after="argument COMMAND:",
    ),
    # outputs
    Case(
        "out-no-folder",
        C,
        "`plan --out missing/p.npz`",
        E + "--out 'missing/p.npz': folder 'missing' does not exist",
        args_only("plan", "--out", "missing/p.npz"),
    ),
    Case(
        "out-is-folder",
        C,
        "`plan --out results` where `results` is a folder",
        E + "--out 'results' is a folder; give a file name such as 'results/plan.npz'",
        args_only("plan", "--out", "results", dirs=("results",)),
    ),
    Case(
        "out-not-writable",
        C,
        "`plan --out ro/p.npz` where `ro` is read-only",
        E + "--out 'ro/p.npz': folder 'ro' is not writable",
        readonly_folder,
        unless_root=True,
    ),
    Case(
        "figures-is-file",
        C,
        "`plan --figures notes.txt` where `notes.txt` is a file",
        E + "--figures 'notes.txt' is a file, expected a folder",
        args_only("plan", "--figures", "notes.txt", files={"notes.txt": "x"}),
    ),
    Case(
        "out-empty",
        C,
        "`plan --out ''`",
        E + "--out: expected a file name, got ''",
        args_only("plan", "--out", ""),
    ),
    Case(
        "out-not-regular",
        C,
        "`plan --out pipe` where `pipe` is a named pipe (or a device such as `/dev/null`)",
        E + "--out 'pipe' is not a regular file (a device or a pipe); give a file name",
        _fifo("plan", "--out", "pipe"),
    ),
    Case(
        "figures-empty",
        C,
        "`plan --figures ''`",
        E + "--figures: expected a folder name, got ''",
        args_only("plan", "--figures", ""),
    ),
    Case(
        "figures-out-empty",
        C,
        "`figures plan.npz --out ''`",
        E + "--out: expected a folder name, got ''",
        args_only("figures", PLAN, "--out", ""),
    ),
    Case(
        "robot-figure-empty",
        C,
        "`robot --figure ''`",
        E + "--figure: expected a file name, got ''",
        args_only("robot", "--figure", ""),
    ),
    Case(
        "robot-figure-folder",
        C,
        "`robot --figure figs` where `figs` is a folder",
        E + "--figure 'figs' is a folder; give a file name such as 'figs/robot.png'",
        args_only("robot", "--figure", "figs", dirs=("figs",)),
    ),
    Case(
        "robot-figure-no-folder",
        C,
        "`robot --figure missing/robot.png`",
        E + "--figure 'missing/robot.png': folder 'missing' does not exist",
        args_only("robot", "--figure", "missing/robot.png"),
    ),
    Case(
        "robot-figure-not-regular",
        C,
        "`robot --figure pipe` where `pipe` is a named pipe",
        E + "--figure 'pipe' is not a regular file (a device or a pipe); give a file name",
        _fifo("robot", "--figure", "pipe"),
    ),
    # plan files
    Case(
        "plan-missing",
        P,
        "`verify missing.npz`",
        E + "missing.npz: no such plan file",
        args_only("verify", "missing.npz"),
    ),
    Case(
        "plan-folder",
        P,
        "`verify results`, a folder",
        E + "results: is a folder, expected a plan file (.npz)",
        args_only("verify", "results", dirs=("results",)),
    ),
    Case(
        "plan-empty",
        P,
        "an empty plan file",
        E + "plan.npz: empty file, not a plan file (truncated?)",
        args_only("verify", PLAN, files={PLAN: b""}),
    ),
    Case(
        "plan-not-npz",
        P,
        "a text file as plan file",
        E + "plan.npz: not a plan file (not an .npz archive)",
        args_only("verify", PLAN, files={PLAN: "time,q\n0,0\n"}),
    ),
    Case(
        "plan-npy",
        P,
        "a single NumPy array (`np.save`) as plan file",
        E + "plan.npy: a single NumPy array (.npy), not a plan file (.npz archive)",
        _npy,
        needs_plan=True,
    ),
    Case(
        "plan-truncated",
        P,
        "a plan file cut in half",
        E + "plan.npz: truncated or corrupted plan file (not a complete zip archive)",
        plan_bytes(lambda b: b[: len(b) // 2]),
        needs_plan=True,
    ),
    Case(
        "plan-corrupted",
        P,
        "16 bytes flipped inside a plan file",
        E + "plan.npz: corrupted plan file (member 'joint_positions': compressed data damaged)",
        plan_bytes(_corrupt_member),
        needs_plan=True,
    ),
    Case(
        "plan-pickled",
        P,
        "a plan file with a pickled object array added",
        E + "plan.npz: contains pickled objects, refused",
        _pickled,
        needs_plan=True,
    ),
    Case(
        "plan-foreign",
        P,
        "an `.npz` archive without `meta` (not written by reactionless)",
        E + "plan.npz: missing key 'meta' (not a reactionless plan)",
        plan_variant(lambda a: _delete(a, "meta")),
        needs_plan=True,
    ),
    Case(
        "plan-version",
        P,
        "`meta.version` = 3",
        E + "plan.npz: unsupported plan format version 3 (written by a newer reactionless); "
        "this reads 1, 2",
        meta_variant(lambda m: _set(m, "version", 3)),
        needs_plan=True,
    ),
    Case(
        "plan-v2-no-end-rates",
        P,
        "`joint_velocities_end` deleted from a version-2 file",
        E + "plan.npz: missing array 'joint_velocities_end'",
        plan_variant(lambda a: _delete(a, "joint_velocities_end")),
        needs_plan=True,
    ),
    Case(
        "plan-missing-meta-key",
        P,
        "`meta.dt` deleted",
        E + "plan.npz: missing meta key 'dt'",
        meta_variant(lambda m: _delete(m, "dt")),
        needs_plan=True,
    ),
    Case(
        "plan-wrong-meta",
        P,
        "`meta.dt` = -0.1",
        E + "plan.npz: meta.dt: expected a finite number > 0 [s], got -0.1",
        meta_variant(lambda m: _set(m, "dt", -0.1)),
        needs_plan=True,
    ),
    Case(
        "plan-missing-array",
        P,
        "array `joint_velocities` deleted",
        E + "plan.npz: missing array 'joint_velocities'",
        plan_variant(lambda a: _delete(a, "joint_velocities")),
        needs_plan=True,
    ),
    Case(
        "plan-wrong-shape",
        P,
        "array `desired_features` with a value dropped",
        E + "plan.npz: array 'desired_features' has shape (5,), expected (6,)",
        plan_variant(lambda a: _set(a, "desired_features", a["desired_features"][:-1])),
        needs_plan=True,
    ),
    Case(
        "plan-bad-violation",
        P,
        '`meta.violation.time` = "later"',
        E + "plan.npz: meta.violation.time: expected a finite number [s]",
        meta_variant(
            lambda m: _set(m, "violation", {"constraint": "field_of_view", "time": "later"})
        ),
        needs_plan=True,
    ),
    Case(
        "plan-not-finite",
        P,
        "a NaN in array `joint_velocities`",
        E + "plan.npz: array 'joint_velocities' has non-finite entries",
        plan_variant(lambda a: a["joint_velocities"].__setitem__((1, 0), np.nan)),
        needs_plan=True,
    ),
    Case(
        "execute-not-physical",
        P,
        "`execute` on a plan of the Table I robot (massless link 7, impossible inertias)",
        E + "the robot's inertias are not physical (link arm1_link1: inertia not positive "
        "definite, and 11 more); a dynamic execution needs a physical robot: plan on the "
        "built-in 'physical' variant (e.g. --scenario symmetric-physical, or [robot] builtin "
        '= "physical")',
        execute_plan_file(),
        needs_plan=True,
    ),
    Case(
        "execute-camera-rate",
        C,
        "`execute plan.npz --camera-rate 0`",
        E + "--camera-rate must be a positive number [Hz]",
        execute_plan_file("--camera-rate", "0"),
        needs_plan=True,
    ),
    Case(
        "animate-video-suffix",
        A,
        "`animate plan.npz --video plan.avi` (neither .mp4 nor .gif)",
        E + "--video 'plan.avi': choose a .mp4 or .gif file",
        animate_setup("--video", "plan.avi"),
        needs_plan=True,
    ),
    Case(
        "animate-plan-not-found",
        A,
        "`animate missing.npz` (no such file)",
        E + "missing.npz: no such plan file",
        args_only("animate", "missing.npz"),
    ),
    Case(
        "animate-execution-missing-key",
        A,
        "`animate exec.npz`, an execution file without its `joint_positions` array",
        E + "exec.npz: execution file lacks joint_positions",
        animate_execution({"plan_file": PLAN}, "time", "base_position", "base_quaternion"),
        needs_plan=True,
    ),
    Case(
        "animate-execution-plan-not-found",
        A,
        "`animate exec.npz` whose `meta.plan_file` names a plan that is not there",
        E + "exec.npz: its plan file 'gone.npz' is not found; give it with --plan",
        animate_execution(
            {"plan_file": "gone.npz"}, "time", "base_position", "base_quaternion", "joint_positions"
        ),
        needs_plan=True,
    ),
    Case(
        "animate-mesh-not-found",
        A,
        '`animate plan.npz` whose URDF has a `<mesh filename="package://robot/meshes/base.stl">`'
        " that no `--mesh-dir` holds",
        E + "URDF mesh 'package://robot/meshes/base.stl' not found (looked in .); give its "
        "folder with --mesh-dir",
        animate_setup(plan_change=_mesh_visual),
        needs_plan=True,
    ),
    Case(
        "figures-nothing",
        C,
        "`figures` with neither a plan file nor `--campaign`",
        E + "figures: give a plan file or --campaign RUNS.csv (one of them)",
        args_only("figures"),
    ),
    Case(
        "figures-campaign-no-pair",
        C,
        "`figures --campaign runs.csv` on rows without an ablation pair with stored profiles",
        E + "runs.csv: no ablation pair with stored profiles (runs of one scenario and seed with "
        "and without direction_criterion, or with mu_min > 0 and mu_min = 0, in experiments "
        "with profiles = true)",
        args_only("figures", "--campaign", "runs.csv", files={"runs.csv": "run_key,experiment\n"}),
    ),
]
