"""The mutation table of tools/mutate.py: each entry removes or breaks one rule the code enforces,
by replacing an exact text (present once in its file), and names the focused tests that must
fail. When the code moves, update the old text here (``tools/mutate.py --check`` says which
entry went stale) and regenerate tests/README.md (``tools/mutate.py --readme``)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["MUTATIONS", "Mutation"]


@dataclass(frozen=True)
class Mutation:
    name: str
    file: str  # relative to the repository root
    old: str  # exact text, present exactly once in the file
    new: str
    tests: tuple[str, ...]  # pytest node ids, relative to the repository root
    what: str  # the rule it breaks, for the README table


PL = "src/reactionless/planner/"
RRT, CRIT, TREE, LOCAL = PL + "rrt.py", PL + "criteria.py", PL + "tree.py", PL + "local_planner.py"
SAMP, CONS, EXT = PL + "sampling.py", PL + "constraints.py", PL + "extension.py"
LAW = "src/reactionless/servo/reactionless.py"
SYSTEM = "src/reactionless/servo/system.py"
MODEL = "src/reactionless/robot/model.py"
FEAT = "src/reactionless/vision/features.py"

RULES = "tests/test_planner_rules.py::"
PLAN = "tests/test_planner.py::"
SAMPLING = "tests/test_sampling.py::"
CONSTRAINTS = "tests/test_constraints.py::"
EXTENSION = "tests/test_extension.py::"
SERVO = "tests/test_servo.py::"
ROBOT = "tests/test_robot.py::"


def M(name: str, file: str, old: str, new: str, what: str, *tests: str) -> Mutation:
    return Mutation(name, file, old, new, tests, what)


MUTATIONS: tuple[Mutation, ...] = (
    # -- the planner loop (rrt.py) ---------------------------------------------------------------
    M(
        "eq1-planner",
        RRT,
        "cos_alpha = math.cos(o.alpha) if o.direction_criterion else None",
        "cos_alpha = None",
        "eq. 1 switched off inside the planner",
        RULES + "test_every_parent_satisfies_the_direction_criterion_in_a_plan",
    ),
    M(
        "goal-bias",
        RRT,
        "goal = it % o.goal_bias_period == 0",
        "goal = False",
        "every k-th goal is s_d",
        RULES + "test_a_node_parents_one_goal_extension_and_then_no_parent",
    ),
    M(
        "goal-remedy-exclude",
        RRT,
        "exclude = tree.goal_ext >= limit_goal if (goal and limit_goal > 0) else None",
        "exclude = None",
        "goal-extension remedy removed (nodes at the limit not excluded)",
        RULES + "test_a_node_parents_one_goal_extension_and_then_no_parent",
        RULES + "test_goal_extension_limit_counts_accepted_extensions",
    ),
    M(
        "goal-remedy-count",
        RRT,
        "tree.goal_ext[p] += 1",
        "pass",
        "goal-extension remedy: extensions not counted",
        RULES + "test_a_node_parents_one_goal_extension_and_then_no_parent",
        RULES + "test_goal_extension_limit_counts_accepted_extensions",
    ),
    M(
        "no-parent",
        RRT,
        "            if choice.node < 0:\n"
        '                rej["no_parent"] += 1\n'
        "                continue\n",
        "",
        "no admissible parent: the iteration is skipped and counted",
        RULES + "test_a_node_parents_one_goal_extension_and_then_no_parent",
    ),
    M(
        "eq3-bound-planner",
        RRT,
        "z_r, o.gain, o.beta, o.a_bound)",
        "z_r, o.gain, o.beta, math.inf)",
        "eq. 3 bound a_bound not passed by the planner",
        RULES + "test_feature_velocity_change_is_bounded_in_a_plan",
    ),
    M(
        "features-always-measured",
        RRT,
        'z_store = z_meas if o.feature_update == "measured" else z_int',
        "z_store = z_meas",
        'feature_update = "integrated" ignored',
        RULES + "test_integrated_features_are_the_papers_update",
    ),
    M(
        "features-always-integrated",
        RRT,
        'z_store = z_meas if o.feature_update == "measured" else z_int',
        "z_store = z_int",
        "measured features not stored",
        RULES + "test_measured_features_are_stored_by_default",
    ),
    M(
        "radius",
        RRT,
        "if d < o.radius:",
        "if d < 0.0:",
        "stop within the radius r of s_d",
        RULES + "test_settling_brings_the_plan_to_rest",
    ),
    M(
        "settle-off",
        RRT,
        "            if o.settle:\n",
        "            if False:\n",
        "settling after the radius skipped",
        RULES + "test_settling_brings_the_plan_to_rest",
    ),
    M(
        "settle-rates",
        RRT,
        "return rates_ok and float(",
        "return float(",
        "settling: joint rates not required at rest",
        RULES + "test_settling_waits_for_the_joint_rates",
    ),
    M(
        "settle-error",
        RRT,
        "return rates_ok and float(np.linalg.norm(tree.z[node] - z_d)) < self.options.settle_error",
        "return rates_ok",
        "settling: feature error not required below settle_error",
        RULES + "test_settling_brings_the_plan_to_rest",
    ),
    M(
        "settle-cap",
        RRT,
        "for _ in range(o.settle_max_steps):",
        "for _ in range(o.settle_max_steps + 100):",
        "settling capped at settle_max_steps",
        RULES + "test_settling_can_be_switched_off_and_is_capped",
    ),
    M(
        "substeps-planner",
        RRT,
        "sdot, o.dt, o.substeps)",
        "sdot, o.dt, 1)",
        "substeps option ignored by the planner",
        RULES + "test_substeps_give_samples_at_each_part",
    ),
    M(
        "trajectory-parent-map",
        RRT,
        "reactionless_velocity(tree.J_r[p], tree.B_r[p], sdot)",
        "reactionless_velocity(tree.J_r[i], tree.B_r[i], sdot)",
        "trajectory velocities from the parent's map (the one integrated)",
        RULES + "test_trajectory_velocities_integrate_to_the_next_sample",
    ),
    M(
        "iteration-budget",
        RRT,
        "if it >= o.max_iterations:",
        "if it > o.max_iterations:",
        "the iteration budget is exact",
        PLAN + "test_small_budget_gives_failure_with_best_partial",
    ),
    M(
        "stop-request",
        RRT,
        "should_stop():\n                outcome = Outcome(",
        "False:\n                outcome = Outcome(",
        "a stop request interrupts the run",
        PLAN + "test_should_stop_interrupts",
    ),
    M(
        "seed",
        RRT,
        "else np.random.default_rng(seed)",
        "else np.random.default_rng()",
        "same seed, same plan",
        PLAN + "test_same_seed_same_plan_bit_for_bit",
    ),
    M(
        "invalid-start",
        RRT,
        'constraint violated" if bad else ""',
        'constraint violated" if False else ""',
        "a start violating a constraint is a failure",
        PLAN + "test_invalid_start_is_a_failure_outcome",
    ),
    M(
        "best-partial",
        RRT,
        "            if d < best_d:\n                best, best_d = node, d\n",
        "",
        "a failure returns the path to the best node reached",
        PLAN + "test_small_budget_gives_failure_with_best_partial",
    ),
    M(
        "drift",
        RRT,
        "drift = float(np.linalg.norm(z_int - z_meas))",
        "drift = 0.0",
        "integrated-vs-measured feature drift reported",
        RULES + "test_integrated_features_are_the_papers_update",
    ),
    # -- parent selection (criteria.py, tree.py) -------------------------------------------------
    M(
        "eq1-cone",
        CRIT,
        "ok = (dot >= cos_alpha * np.sqrt(dist2)) | tree.free[idx]",
        "ok = np.ones(len(dist2), dtype=bool)",
        "eq. 1 cone test in ParentSelector",
        PLAN + "test_direction_cone_inside_outside_and_root",
        PLAN + "test_parent_selector_matches_the_brute_force_criteria",
    ),
    M(
        "eq1-root-candidate",
        CRIT,
        "ok = (dot >= cos_alpha * np.sqrt(dist2)) | tree.free[idx]",
        "ok = dot >= cos_alpha * np.sqrt(dist2)",
        "the root (no heading) is always a candidate",
        PLAN + "test_direction_cone_inside_outside_and_root",
    ),
    M(
        "exclusion",
        CRIT,
        "ok &= ~exclude[idx]",
        "pass",
        "excluded nodes are not candidates",
        PLAN + "test_parent_selection_respects_exclusion",
    ),
    M(
        "eq2-nearest",
        CRIT,
        "j = int(np.argmin(np.where(ok, dist2, np.inf)))",
        "j = int(np.argmax(ok))",
        "eq. 2: the nearest admissible node (not the first)",
        PLAN + "test_direction_cone_inside_outside_and_root",
        RULES + "test_each_parent_is_the_nearest_admissible_node_in_a_plan",
    ),
    M(
        "kd-indexed",
        CRIT,
        "if dj2 < best_d2 or (dj2 == best_d2 and idx[j] < best):",
        "if False:",
        "k-d tree part of the selection ignored",
        PLAN + "test_parent_selector_matches_the_brute_force_criteria",
    ),
    M(
        "kd-growth",
        CRIT,
        "if kk == m or dist[-1] ** 2 > best_d2:",
        "if True:",
        "k-d tree: k grows until an admissible node is found",
        PLAN + "test_parent_selector_matches_the_brute_force_criteria",
    ),
    M(
        "heading-sign",
        TREE,
        "self.u[i] = d_p / nd",
        "self.u[i] = -d_p / nd",
        "node heading d_p = s_i - s_parent",
        PLAN + "test_direction_cone_inside_outside_and_root",
    ),
    M(
        "heading-offset",
        TREE,
        "self.uc[i] = float(self.u[i] @ self.z[i])",
        "self.uc[i] = 0.0",
        "cone test offset u_i . s_i",
        PLAN + "test_direction_cone_inside_outside_and_root",
    ),
    # -- local planner (eq. 3) ------------------------------------------------------------------
    M(
        "eq3-bound",
        LOCAL,
        "(beta * min(nu, a_bound) / nu) * u",
        "(beta * nu / nu) * u",
        "eq. 3: velocity change bounded by beta a_bound",
        PLAN + "test_local_planner_bounds_the_velocity_change",
        RULES + "test_feature_velocity_change_is_bounded_in_a_plan",
    ),
    M(
        "eq3-damping",
        LOCAL,
        "u = -gain * (z_p - z_r) - zdot_p",
        "u = -gain * (z_p - z_r)",
        "eq. 3: correction towards -lambda e - s_dot_p",
        PLAN + "test_local_planner_bounds_the_velocity_change",
    ),
    # -- the sampler (Section III-B) ------------------------------------------------------------
    M(
        "sampler-margin",
        SAMP,
        "m = ext + image_margin",
        "m = ext",
        "centroid bounds include the image margin",
        SAMPLING + "test_bounds_of_centroid_area_and_polar_corner",
    ),
    M(
        "sampler-extent",
        SAMP,
        " * max(1.0, np.sqrt(a_d / a_i))",
        "",
        "centroid bounds use the larger of the initial and desired extents",
        SAMPLING + "test_bounds_of_centroid_area_and_polar_corner",
    ),
    M(
        "sampler-area",
        SAMP,
        "block_lo = [xlo, ylo, min(a_i, a_d)]",
        "block_lo = [xlo, ylo, a_i]",
        "area sampled between the initial and desired areas",
        SAMPLING + "test_smaller_goal_keeps_the_initial_extent_and_orders_the_area",
    ),
    M(
        "sampler-centre",
        SAMP,
        "xlo = xhi = 0.5 * (cam.width - 1)",
        "xlo, xhi = xhi, xlo",
        "a margin wider than the image pins the centroid to the centre",
        SAMPLING + "test_margin_larger_than_the_image_pins_the_centroid_to_the_centre",
    ),
    M(
        "sampler-corner-origin",
        SAMP,
        "b[:, 3] = b[:, 0] + r * np.cos(phi)",
        "b[:, 3] = r * np.cos(phi)",
        "polar corner placed about the sampled centroid",
        SAMPLING + "test_samples_fill_the_box_and_corners_are_polar_about_the_sampled_centroid",
    ),
    M(
        "sampler-corner-scale",
        SAMP,
        "r = b[:, 3].copy(), b[:, 4] * np.sqrt(b[:, 2])",
        "r = b[:, 3].copy(), b[:, 4] * np.sqrt(b[:, 2].mean())",
        "polar corner distance rho sqrt(a) with the sampled area",
        SAMPLING + "test_samples_fill_the_box_and_corners_are_polar_about_the_sampled_centroid",
    ),
    M(
        "sampler-angle-wrap",
        SAMP,
        "dphi = float(np.angle(np.exp(1j * (np.arctan2(off_d[1], off_d[0]) - phi_i))))",
        "dphi = float(np.arctan2(off_d[1], off_d[0]) - phi_i)",
        "corner direction range the short way round",
        SAMPLING + "test_corner_direction_takes_the_short_way_round",
    ),
    M(
        "sampler-angle-pad",
        SAMP,
        "min(0.0, dphi) - ANGLE_PAD",
        "min(0.0, dphi)",
        "corner direction range padded by ANGLE_PAD",
        SAMPLING + "test_bounds_of_centroid_area_and_polar_corner",
    ),
    # -- constraints ------------------------------------------------------------------------------
    M(
        "mu-min",
        CONS,
        "if law.mu < self.options.mu_min or not law.regular:",
        "if not law.regular:",
        "mu >= mu_min not enforced",
        CONSTRAINTS + "test_mu_min_just_inside_and_just_outside",
        RULES + "test_every_node_respects_mu_min",
    ),
    M(
        "law-regular",
        CONS,
        "if law.mu < self.options.mu_min or not law.regular:",
        "if law.mu < self.options.mu_min:",
        "an irregular law (a task lost) is a singularity",
        CONSTRAINTS + "test_irregular_law_is_a_singularity_even_without_a_bound",
    ),
    M(
        "joint-upper",
        CONS,
        "return not ((theta < self.lower) | (theta > self.upper)).any()",
        "return not (theta < self.lower).any()",
        "upper joint limits",
        CONSTRAINTS + "test_joint_limits_and_margin_on_both_sides",
    ),
    M(
        "joint-lower",
        CONS,
        "return not ((theta < self.lower) | (theta > self.upper)).any()",
        "return not (theta > self.upper).any()",
        "lower joint limits",
        CONSTRAINTS + "test_joint_limits_and_margin_on_both_sides",
    ),
    M(
        "joint-margin",
        CONS,
        "self.upper = system.robot.upper - options.joint_margin",
        "self.upper = system.robot.upper",
        "joint margin shrinks the limits",
        CONSTRAINTS + "test_joint_limits_and_margin_on_both_sides",
    ),
    M(
        "fov-in-front",
        CONS,
        "o.in_front and o.moments_norm.m00 > 0.0 and",
        "o.moments_norm.m00 > 0.0 and",
        "field of view: target in front of the camera",
        CONSTRAINTS + "test_target_behind_the_camera_is_out_of_view",
    ),
    M(
        "fov-area",
        CONS,
        "o.in_front and o.moments_norm.m00 > 0.0 and",
        "o.in_front and",
        "field of view: positive image area",
        CONSTRAINTS + "test_collapsed_target_is_out_of_view",
    ),
    M(
        "fov-low-border",
        CONS,
        "(c >= lo).all() and (c <= hi).all()",
        "(c <= hi).all()",
        "field of view: left and top borders",
        CONSTRAINTS + "test_each_image_border_with_its_margin",
    ),
    M(
        "fov-high-border",
        CONS,
        "(c >= lo).all() and (c <= hi).all()",
        "(c >= lo).all()",
        "field of view: right and bottom borders",
        CONSTRAINTS + "test_each_image_border_with_its_margin",
    ),
    M(
        "fov-margin",
        CONS,
        "mg = options.image_margin",
        "mg = 0.0",
        "field of view: the image margin",
        CONSTRAINTS + "test_each_image_border_with_its_margin",
    ),
    M(
        "finite-features",
        CONS,
        "np.isfinite(st.features).all() and ",
        "",
        "finite features",
        CONSTRAINTS + "test_non_finite_numbers_are_numerical",
    ),
    M(
        "finite-J1",
        CONS,
        "np.isfinite(st.J1).all() and ",
        "",
        "finite J1",
        CONSTRAINTS + "test_non_finite_numbers_are_numerical",
    ),
    M(
        "finite-mu",
        CONS,
        " and np.isfinite(law.mu)",
        "",
        "finite mu",
        CONSTRAINTS + "test_non_finite_mu_is_numerical",
    ),
    # -- the extension step -----------------------------------------------------------------------
    M(
        "substeps-map",
        EXT,
        "J_r, B_r = st_k.law.J_r, st_k.B_r",
        "J_r, B_r = J_r, B_r",
        "substeps re-evaluate the reactionless map",
        EXTENSION + "test_substeps_re_evaluate_the_map_at_each_part",
        RULES + "test_substeps_give_samples_at_each_part",
    ),
    M(
        "substeps-length",
        EXT,
        "h = dt / substeps",
        "h = dt",
        "a substep lasts dt / substeps",
        EXTENSION + "test_substeps_re_evaluate_the_map_at_each_part",
    ),
    M(
        "substeps-checked",
        EXT,
        "        cause = constraints.check(st)\n",
        "        cause = constraints.check(st) if k == substeps - 1 else None\n",
        "every substep validated, not only the last",
        EXTENSION + "test_every_substep_is_validated",
    ),
    M(
        "step-constraints",
        EXT,
        "        if cause:\n            return Step(cause=cause)\n",
        "",
        "a violated constraint rejects the step",
        EXTENSION + "test_a_violated_constraint_ends_the_step_with_its_cause",
        RULES + "test_every_node_respects_mu_min",
    ),
    M(
        "eq8-base-twist",
        SYSTEM,
        "return np.concatenate([B_r @ s_dot, J_r @ s_dot])",
        "return np.concatenate([0.0 * (B_r @ s_dot), J_r @ s_dot])",
        "eq. 8: the base moves to keep the momentum zero",
        EXTENSION + "test_the_step_velocity_keeps_momentum_zero_and_the_base_still",
    ),
    M(
        "base-map-state",
        SYSTEM,
        "return SystemState(rs, obs, features, J1, law, rs.base_map @ law.J_r)",
        "return SystemState(rs, obs, features, J1, law, 0.0 * law.J_r[:6])",
        "B_r = base map times J_r",
        EXTENSION + "test_the_step_velocity_keeps_momentum_zero_and_the_base_still",
    ),
    # -- the law (eqs. 6, 9) and the robot ---------------------------------------------------------
    M(
        "task-priority-sign",
        LAW,
        "J_r = J1_pinv - Js_pinv @ (Ibm @ J1_pinv)",
        "J_r = J1_pinv + Js_pinv @ (Ibm @ J1_pinv)",
        "eq. 6 sign (eq. 7 as printed)",
        SERVO + "test_both_tasks_hold_at_random_states",
    ),
    M(
        "secondary-task",
        LAW,
        "J_r = J1_pinv - Js_pinv @ (Ibm @ J1_pinv)",
        "J_r = J1_pinv",
        "secondary task: zero base rotation",
        SERVO + "test_both_tasks_hold_at_random_states",
        EXTENSION + "test_the_step_velocity_keeps_momentum_zero_and_the_base_still",
        RULES + "test_zero_base_rotation_along_a_plan",
    ),
    M(
        "null-space",
        LAW,
        "Js = Ibm - (Ibm @ Vr.T) @ Vr",
        "Js = Ibm",
        "secondary task in the primary's null space (both tasks hold)",
        SERVO + "test_both_tasks_hold_at_random_states",
    ),
    M(
        "mu-product",
        LAW,
        "mu = float(np.prod(sig)) if",
        "mu = float(sig[0]) if",
        "eq. 9: mu = product of the singular values of J_s",
        SERVO + "test_mu_is_sqrt_det_and_goes_to_zero_near_a_singularity",
    ),
    M(
        "regular-ranks",
        LAW,
        "return self.primary_rank == self.J_r.shape[1] and self.secondary_rank == 3",
        "return True",
        "a law is regular when both tasks have full rank",
        CONSTRAINTS + "test_irregular_law_is_a_singularity_even_without_a_bound",
    ),
    M(
        "base-map-sign",
        MODEL,
        "return Hb_inv, -(Hb_inv @ M[:6, 6:])",
        "return Hb_inv, (Hb_inv @ M[:6, 6:])",
        "zero momentum: v_b = -H_b^-1 H_bm theta_dot",
        ROBOT + "test_base_twist_gives_zero_total_momentum",
    ),
    M(
        "generalized-jacobian",
        MODEL,
        "G = J[:, 6:] + J[:, :6] @ base_map",
        "G = J[:, 6:]",
        "generalized Jacobian includes the base reaction",
        ROBOT + "test_generalized_jacobian_gives_pinocchio_camera_twist",
    ),
    M(
        "feature-scale",
        FEAT,
        "S[c * k + 2] = 1.0 / (2.0 * np.sqrt(",
        "S[c * k + 2] = 1.0 / (1.0 * np.sqrt(",
        "scaled units: area / (2 sqrt(a_d))",
        PLAN + "test_feature_scale_makes_one_unit_one_pixel_of_the_side",
    ),
)
