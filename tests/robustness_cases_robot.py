"""Bad-input cases: robot SPECs and URDFs.

Part of ``tests/robustness_cases.py``, which lists every case."""

from __future__ import annotations

from robustness_inputs import (
    ROBOT_URDF,
    Case,
    E,
    R,
    U,
    _spec_case,
    scenario_edit,
    urdf,
)

CASES: list[Case] = [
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
]
