"""Bad-input cases: planner options.

Part of ``tests/robustness_cases.py``, which lists every case."""

from __future__ import annotations

from robustness_inputs import (
    C,
    Case,
    E,
    O,
    args_only,
    scenario_edit,
)

CASES: list[Case] = [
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
        "option-drift-tolerance",
        O,
        "`drift_tolerance = -1.0` under `[planner]`",
        E + "bad.toml: planner.drift_tolerance: expected a finite number >= 0 [rad] (0: off), "
        "got a number (-1.0)",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\ndrift_tolerance = -1.0")),
    ),
    Case(
        "option-settle-gain",
        O,
        "`settle_gain = -1.0` under `[planner]`",
        E + "bad.toml: planner.settle_gain: expected a finite number >= 0 [1/s] (0: the gain), "
        "got a number (-1.0)",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\nsettle_gain = -1.0")),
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
        "option-clearance-climb-negative",
        O,
        "`clearance_climb = -0.05` under `[planner]` (a negative clearance band)",
        E + "bad.toml: planner.clearance_climb: expected a finite number >= 0 [m] (0: off), got "
        "a number (-0.05)",
        scenario_edit(("re:^\\[planner\\].*$", "[planner]\nclearance_climb = -0.05")),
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
]
