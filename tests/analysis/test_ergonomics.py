"""Strength models, criteria, stability, sensitivity and what-if studies (issue 5)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from liftsim import Constraints, InfeasibleError, load_scenario, solve
from liftsim.analysis.ergonomics import niosh_for_task
from liftsim.body.model import JOINT_NAMES
from liftsim.body.strength import ANDERSON_2007, StrengthModel, strength_at
from liftsim.options import CRITERIA
from liftsim.subject import Subject

N = 20  # small grids keep these solves to seconds; the OCP tests use the default N


@pytest.fixture(scope="module")
def paper():
    """The paper's lift as the paper states it: its constraint set and its pure criterion."""
    scenario = load_scenario("scenarios/paper_lift.toml")
    return replace(scenario, options=replace(scenario.options, intervals=N,
                                             constraints=Constraints.paper(), jerk_weight=0.0,
                                             box_path_weight=0.0))


@pytest.fixture(scope="module")
def base_solution(paper):
    solution = solve(paper.subject, paper.task, paper.options)
    assert solution.success, solution.summary()
    return solution


# -- strength models ---------------------------------------------------------------
def test_anderson_peak_angle_and_velocity_factors():
    subject = Subject(height=1.75, mass=75.0)
    peak_f, peak_e = subject.strengths()
    # literature.md: hip extension about 207 N m per side for 75 kg, 1.75 m
    assert peak_e[JOINT_NAMES.index("hip")] / 2 == pytest.approx(207, abs=1.0)
    model = StrengthModel(kind="anderson2007", floor=1e-3)
    for (joint, direction), (_, c3, c4, c5, _) in ANDERSON_2007.items():
        j = JOINT_NAMES.index(joint)
        sign = 1.0 if direction == "flexion" else -1.0
        q = np.zeros(5)
        q[j] = c3
        peak = (peak_f if direction == "flexion" else peak_e)[j]
        for omega, factor in ((0.0, 1.0), (c4, 0.75), (c5, 0.5)):
            qd = np.zeros(5)
            qd[j] = sign * omega  # shortening of the exerting muscles
            s_f, s_e = strength_at(model, peak_f, peak_e, q, qd)
            value = (s_f if direction == "flexion" else s_e)[0, j]
            # the concentric/eccentric blend is 0.05 rad/s wide: exact away from 0
            tol = 0.02 if omega == 0.0 else 1e-3
            assert value == pytest.approx(peak * factor, rel=tol), (joint, direction, omega)


def test_anderson_eccentric_is_stronger_and_constant_model_is_flat():
    subject = Subject()
    peak_f, peak_e = subject.strengths()
    q = np.radians([10, 40, 60, 30, 20])
    qd = np.array([0, 2.0, 0, 0, 0])  # knee flexing: knee extensors lengthen
    _, s_e = strength_at(StrengthModel("anderson2007"), peak_f, peak_e, q, qd)
    _, s_e0 = strength_at(StrengthModel("anderson2007"), peak_f, peak_e, q, np.zeros(5))
    assert s_e[0, 1] > s_e0[0, 1]
    flat_f, flat_e = strength_at(StrengthModel(), peak_f, peak_e, q, qd)
    np.testing.assert_allclose(flat_f[0], peak_f)
    np.testing.assert_allclose(flat_e[0], peak_e)


def test_anderson_makes_the_deep_start_infeasible_and_says_why(paper):
    subject = replace(paper.subject, strength_model="anderson2007")
    with pytest.raises(InfeasibleError) as info:
        solve(subject, paper.task, paper.options)
    assert info.value.constraint == "kinetic.strength"
    assert "hip" in str(info.value)


def test_anderson_strength_used_in_the_ocp(paper):
    # A standing-height lift where the hip is not at its extreme: feasible.
    from liftsim.task import Posture

    task = replace(paper.task, start=Posture(box_center=(0.45, 0.75)), table=None,
                   end=Posture(box_center=(0.5, 1.2)))
    subject = replace(paper.subject, strength_model="anderson2007")
    solution = solve(subject, task, paper.options)
    assert solution.success, solution.summary()
    s_f, s_e = strength_at(subject.strength_model, *subject.strengths(), solution.q, solution.qd)
    expected = np.where(solution.moments >= 0, s_f, s_e)
    np.testing.assert_allclose(solution.strength, expected, rtol=1e-9)
    assert np.all(np.abs(solution.ratio) <= 1 + 1e-6)


# -- knee what-if, constraints and sensitivity ---------------------------------------
def _shares(solution):
    ratio_sq = solution.ratio**2
    return ratio_sq.sum(axis=0) / ratio_sq.sum()


def test_weaker_knee_unloads_the_knee(paper, base_solution):
    weak = replace(paper.subject, strength_multiplier={"knee": 0.5})
    solution = solve(weak, paper.task, paper.options, initial_guess=base_solution)
    assert solution.success
    knee, hip = JOINT_NAMES.index("knee"), JOINT_NAMES.index("hip")

    def knee_load(s):  # the peak is set by the fixed start posture; the integral is not
        return np.trapezoid(s.moments[:, knee] ** 2, s.time)

    assert knee_load(solution) < knee_load(base_solution)
    # With both postures fixed, the hip keeps its load (it does not drop) while the
    # knee's ratio, and so its share of the effort, rises.
    hip_load = np.trapezoid(solution.moments[:, hip] ** 2, solution.time)
    assert hip_load > 0.95 * np.trapezoid(base_solution.moments[:, hip] ** 2, base_solution.time)
    assert _shares(solution)[knee] > _shares(base_solution)[knee]
    assert solution.effort > base_solution.effort


def test_stability_keeps_the_centre_of_pressure_inside_the_feet(paper, base_solution):
    from liftsim.analysis.balance import support
    from liftsim.body.dynamics import dynamics_for
    from liftsim.body.model import load_model

    heel, toe = support(dynamics_for(load_model(paper.subject.height, paper.subject.mass)))
    inner = slice(1, -1)
    # A margin the unconstrained lift does not keep (it comes within 2 cm of the toe
    # where the postures leave it room, or closer), so the rule has work to do.
    free = base_solution.cop_x[inner]
    margin = min(0.1, max(0.02, toe - free.max() + 0.01))
    options = replace(paper.options, constraints=replace(Constraints.paper(), stability=True),
                      stability_margin=margin)
    assert free.max() > toe - options.stability_margin
    stable = solve(paper.subject, paper.task, options)
    assert stable.success, stable.summary()
    assert np.all(stable.cop_x[inner] <= toe - margin + 1e-6)
    assert np.all(stable.cop_x[inner] >= heel + margin - 1e-6)
    dense = stable.dense(per_interval=1)  # nodes and midpoints are constrained
    del dense
    # No effort ordering is asserted: adding a constraint cannot lower the *global*
    # optimum, but the problem is not convex and these are local optima. With the
    # balanced end postures, N = 20: 0.855 s with the rule, 0.865 s without, and
    # 0.865 s again without it when started from the stable lift.
    assert stable.effort < 2.0 * base_solution.effort


def test_sensitivity_reported_for_the_paper_lift(base_solution):
    groups = base_solution.sensitivity
    active = {k for k, v in groups.items() if v["active"] and k != "boundary"}
    assert active, groups
    for value in groups.values():
        assert value["multiplier_sum"] >= 0 and value["largest"] <= value["multiplier_sum"] + 1e-12


def test_sensitivity_predicts_the_effect_of_relaxing_a_bound(paper):
    # A smooth problem (no disjunctions) with binding acceleration limits: the
    # multipliers must predict what relaxing every limit a little saves of the
    # criterion the solver minimised (the effort plus the smoothing terms).
    subject = replace(paper.subject, acceleration_limit={j: 4.0 for j in JOINT_NAMES})
    options = replace(paper.options,
                      constraints=Constraints().without("layout", "body", "balance", "other"))
    tight = solve(subject, paper.task, options)
    assert tight.success, tight.summary()
    group = tight.sensitivity["kinematic.acceleration"]
    assert group["active"] > 0
    step = 0.02  # [rad/s^2]
    looser = replace(subject, acceleration_limit={j: 4.0 + step for j in JOINT_NAMES})
    relaxed = solve(looser, paper.task, options, initial_guess=tight)
    assert relaxed.success
    predicted = -group["multiplier_sum"] * step
    saved = relaxed.extra["criterion"]["objective"] - tight.extra["criterion"]["objective"]
    assert saved == pytest.approx(predicted, rel=0.2)


def test_report_names_the_active_groups(base_solution):
    text = base_solution.report()
    assert "peak L5/S1 compression" in text and "active constraint groups" in text


# -- criteria -------------------------------------------------------------------------
@pytest.mark.parametrize("criterion", [c for c in CRITERIA if c != "effort"])
def test_alternative_criteria_solve_the_no_table_lift(criterion):
    scenario = load_scenario("scenarios/paper_lift_no_table.toml")
    options = replace(scenario.options, intervals=N, criterion=criterion)
    solution = solve(scenario.subject, scenario.task, options)
    assert solution.success, solution.summary()
    assert solution.max_violation < 1e-6
    reference = solve(scenario.subject, scenario.task, replace(options, criterion="effort"))
    # the paper's effort is what the default minimises: others cannot beat it by much
    # (a local optimum may differ slightly)
    assert solution.effort >= reference.effort * 0.97


def test_minimax_lowers_the_peak_ratio():
    scenario = load_scenario("scenarios/paper_lift_no_table.toml")
    options = replace(scenario.options, intervals=N)
    effort = solve(scenario.subject, scenario.task, options)
    minimax = solve(scenario.subject, scenario.task, replace(options, criterion="minimax"))
    assert np.abs(minimax.ratio).max() <= np.abs(effort.ratio).max() + 1e-6


# -- NIOSH for the task -------------------------------------------------------------------
def test_niosh_for_the_paper_task_uses_its_geometry(paper):
    result = niosh_for_task(paper.subject, paper.task)
    # box centre 0.45 m in front of the ankle at 0.15 m; 0.55 m at 1.52 m
    assert result.task.horizontal_origin == pytest.approx(0.45, abs=1e-6)
    assert result.task.vertical_destination == pytest.approx(1.52, abs=1e-6)
    assert result.origin.hm == pytest.approx(25 / 45, rel=1e-6)
    assert result.lifting_index == pytest.approx(8.86 / result.origin.rwl, rel=1e-9)


def test_sensitivity_and_low_back_plots(base_solution):
    import matplotlib

    matplotlib.use("Agg")
    from liftsim.plots.analysis import plot_low_back, plot_sensitivity

    ax = plot_sensitivity(base_solution)
    active = [k for k, v in base_solution.sensitivity.items() if v["active"] and k != "boundary"]
    assert len(ax.patches) == len(active)
    ax = plot_low_back(base_solution)
    np.testing.assert_allclose(ax.lines[0].get_ydata(), base_solution.l5s1_compression)
