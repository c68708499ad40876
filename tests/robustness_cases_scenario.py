"""Bad-input cases of scenario files: reading, keys, types, intrinsics, targets, features.

Part of ``tests/robustness_cases.py``, which lists every case."""

from __future__ import annotations

from robustness_inputs import (
    CAM1_TARGET,
    DESIRED,
    INITIAL,
    SCENARIO,
    C,
    Case,
    E,
    O,
    S,
    _ur5_scenario,
    args_only,
    plan_args,
    scenario_edit,
    target,
)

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
]
