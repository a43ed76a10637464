"""The lift OCP end to end: the paper's scenario with and without the box-table rule.

Every check recomputes what it asserts from the reported motion (pinocchio, the
exact polynomials, an independent quadrature) rather than trusting the solver's
own bookkeeping. Solves are session fixtures in conftest.py, one per case.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from helpers import PAPER_TOML

from liftsim import InputError, Posture, Table, solve
from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import load_model
from liftsim.body.posture import end_postures
from liftsim.ocp.formulation.motion import advance
from liftsim.ocp.formulation.preflight import MOTION_CONTACT_SLACK
from liftsim.scenario import load_scenario

TOL = 1e-6  # constraint tolerance at the enforced instants
BETWEEN_TOL = 5e-3  # [m] box-table overlap and delta rule between the enforced instants
DENSE = 20  # dense samples per interval; a multiple of samples_between_nodes + 1


# -- helpers -----------------------------------------------------------------------------------
def layout_times(sol) -> np.ndarray:
    """The instants where the OCP enforces the layout rules: nodes and
    ``samples_between_nodes`` evenly spaced points inside every interval."""
    m = sol.options.samples_between_nodes
    h = sol.time[1] - sol.time[0]
    inner = sol.time[:-1, None] + h * np.arange(m + 1)[None, :] / (m + 1)
    return np.concatenate([inner.ravel(), sol.time[-1:]])


def slab_penetration(task, center: np.ndarray) -> np.ndarray:
    """How deep the level box rectangle cuts into the table's top slab [m] (<= 0: apart).

    The slab is x >= front_edge_x, z in [top_height - thickness, top_height]. Two
    axis-aligned rectangles overlap by the smallest of the per-side overlaps.
    """
    table = task.table
    hw, hh = task.box_width / 2, task.box_height / 2
    return np.minimum.reduce([
        center[:, 0] + hw - table.front_edge_x,  # box front past the edge
        table.top_height - (center[:, 1] - hh),  # box bottom below the top
        (center[:, 1] + hh) - (table.top_height - table.thickness),  # box top above the slab bottom
    ])


def table_rule(task, center: np.ndarray, contact_tolerance: float) -> np.ndarray:
    """The paper's box-table rule with clearance delta, >= 0 where it holds [m].

    Either the box front plus delta (``Task.table_tolerance``) is behind the edge, or
    the box is on or above the top (within the contact tolerance), or (open below)
    under the slab.
    """
    table = task.table
    hw, hh = task.box_width / 2, task.box_height / 2
    alternatives = [
        table.front_edge_x - task.table_tolerance - (center[:, 0] + hw),
        center[:, 1] - hh - (table.top_height - contact_tolerance),
    ]
    if table.open_below:
        alternatives.append(table.top_height - table.thickness - (center[:, 1] + hh))
    return np.maximum.reduce(alternatives)


def knee_rule(task, center: np.ndarray, knee: np.ndarray) -> np.ndarray:
    """The paper's box-knee rule, >= 0 where it holds [m]."""
    hw, hh = task.box_width / 2, task.box_height / 2
    return np.maximum.reduce([
        center[:, 0] - hw - (knee[:, 0] + task.tolerance),
        knee[:, 1] - (center[:, 1] + hh),
        (center[:, 1] - hh) - knee[:, 1],
    ])


def loaded_model(sol):
    """A pinocchio model of the subject with the box as a point mass at the grip."""
    human = load_model(sol.subject.height, sol.subject.mass)
    model = pin.Model(human.model)
    grip = model.frames[model.getFrameId("grip")]
    model.inertias[grip.parentJoint] = model.inertias[grip.parentJoint] + pin.Inertia(
        sol.task.load, np.array(grip.placement.translation), np.zeros((3, 3)))
    return model


def strength_by_sign(subject, moments: np.ndarray) -> np.ndarray:
    s_f, s_e = subject.strengths()
    return np.where(moments >= 0, s_f, s_e)


def simpson(y: np.ndarray, x: np.ndarray) -> float:
    """Composite Simpson on a uniform grid with an even number of intervals."""
    assert (len(x) - 1) % 2 == 0
    h = x[1] - x[0]
    return float(h / 3 * (y[0] + y[-1] + 4 * y[1:-1:2].sum() + 2 * y[2:-1:2].sum()))


@pytest.fixture(scope="module")
def dense_table(paper_solution):
    return paper_solution.dense(per_interval=DENSE)


@pytest.fixture(scope="module")
def dense_no_table(paper_no_table_solution):
    return paper_no_table_solution.dense(per_interval=DENSE)


SOLVED = ["paper_solution", "paper_no_table_solution"]


# -- both scenarios solve from the defaults -------------------------------------------------------
@pytest.mark.parametrize("name", SOLVED)
def test_paper_scenarios_solve_from_defaults(name, request):
    sol = request.getfixturevalue(name)
    assert sol.success, sol.summary()
    assert sol.options.intervals == 50
    assert sol.q.shape == (51, 5) and sol.jerk.shape == (50, 5)
    # No guess of the user's: from the nearest lift of the atlas
    assert sol.stages[0].name == "warm"
    origin = sol.extra["warm_start"]
    assert origin["from"] == "atlas" and origin["used"] and origin["name"] in origin["tried"]
    assert all(s.iterations > 0 for s in sol.stages)
    assert np.isfinite(sol.effort) and sol.effort > 0


@pytest.mark.parametrize("jerk_weight", [pytest.param(30.0, marks=pytest.mark.xfail(
    strict=False, reason="issue 19: with the jerk-change weight 30 (session 12) the coarse "
    "first pass at jerk weight 30 lands 0.24 % above one grid (0.9361 against 0.9338)")),
    100.0])
def test_the_coarse_first_pass_lands_no_worse_than_one_grid(paper_solution, jerk_weight):
    from liftsim.ocp.strategy.solve import solve

    sc = load_scenario(PAPER_TOML)
    cold = replace(sc.options, atlas_starts=0, jerk_weight=jerk_weight)
    first = solve(sc.subject, sc.task, cold)
    assert [s.name for s in first.stages][:2] == ["coarse-smooth", "coarse-full"]
    assert first.stages[2].name == "warm" and first.stages[2].variables > first.stages[0].variables
    origin = first.extra["warm_start"]
    assert {k: origin[k] for k in ("from", "intervals")} == {"from": "coarse grid",
                                                            "intervals": 15}
    # the coarse grid's start is used, or the task is solved again from the answer
    # without a rule that start led to
    assert origin["used"] or origin["after"]["from"].startswith("the lift without")
    one = solve(sc.subject, sc.task, replace(cold, coarse_intervals=0))
    # At 100 the full stage fails on one grid, and the task is solved again from the
    # answer without the balance rule (which breaks balance by 0.003 only).
    assert one.success and [s.name for s in one.stages][:2] == ["smooth", "full"]
    coarse, single = (s.extra["criterion"]["objective"] for s in (first, one))
    print(f"criterion coarse first {coarse:.6f} ({first.iterations} iterations), "
          f"one grid {single:.6f} ({one.iterations})")
    assert coarse <= single * (1 + 1e-3)
    # the paper's rules hold on the fine grid whichever way it started
    assert paper_solution.max_violation <= 1e-6


def test_stage_statistics_are_reported(paper_solution):
    stages = paper_solution.stages
    assert stages[-1].status == "success"
    assert paper_solution.iterations == sum(s.iterations for s in stages)
    assert paper_solution.solve_time_s == pytest.approx(sum(s.solve_time_s for s in stages))
    # The criterion is the effort plus the smoothing terms; the effort is reported alone.
    criterion = paper_solution.extra["criterion"]
    assert stages[-1].objective == pytest.approx(criterion["objective"], rel=1e-12)
    assert criterion["effort"] == pytest.approx(paper_solution.effort, rel=1e-12)
    assert criterion["objective"] >= paper_solution.effort
    assert stages[-1].variables > 0 and stages[-1].constraints > 0


# -- the box and the table ------------------------------------------------------------------------
def test_box_never_overlaps_table_at_enforced_instants(paper_solution):
    sol = paper_solution
    at = sol.sample(layout_times(sol))
    # While it moves the box may touch a surface within MOTION_CONTACT_SLACK only.
    rule = table_rule(sol.task, at["box_center"], MOTION_CONTACT_SLACK)
    assert rule.min() >= -TOL, f"box-table rule violated by {-rule.min():.2e} m"
    depth = slab_penetration(sol.task, at["box_center"])
    assert depth.max() <= MOTION_CONTACT_SLACK + TOL


def test_box_never_overlaps_table_between_enforced_instants(paper_solution, dense_table):
    sol = paper_solution
    center = dense_table["box_center"]
    # Between the enforced instants the rules are not imposed: the box may cut a
    # little into the slab or into the clearance delta, by less than BETWEEN_TOL.
    depth = slab_penetration(sol.task, center)
    rule = table_rule(sol.task, center, sol.options.contact_tolerance)
    print(f"between enforced instants: overlap {depth.max():.2e} m (contact tolerance "
          f"{sol.options.contact_tolerance:.0e}), delta rule short by {-rule.min():.2e} m")
    assert depth.max() <= sol.options.contact_tolerance + BETWEEN_TOL
    assert rule.min() >= -BETWEEN_TOL, f"delta rule violated by {-rule.min():.2e} m"
    # Issue 19's dense check: the rule without any contact tolerance holds within 1 mm.
    assert table_rule(sol.task, center, 0.0).min() >= -1e-3
    assert depth.max() <= 1e-3


def test_box_is_raised_above_the_top_before_the_edge_and_lowered_onto_it(
        paper_solution, dense_table):
    sol = paper_solution
    table, hw, hh = sol.task.table, sol.task.box_width / 2, sol.task.box_height / 2
    center = dense_table["box_center"]
    front, bottom = center[:, 0] + hw, center[:, 1] - hh
    # The box starts on the floor (under the open table: its front is past the edge).
    assert bottom[0] < table.top_height - table.thickness - sol.task.box_height
    # The last instant the box is clearly below the table top ...
    below = np.flatnonzero(bottom < table.top_height - sol.options.contact_tolerance - 1e-3)
    last_below = below[-1]
    assert last_below < len(bottom) - 1
    # ... it is still in front of the edge, with the clearance delta (it overlaps the
    # slab's height band there): it is raised above the top before passing the edge;
    assert front[last_below] <= table.front_edge_x - sol.task.table_tolerance + BETWEEN_TOL
    # then it passes the edge, above the top from then on (no later dip below it),
    assert front[-1] > table.front_edge_x
    passes = last_below + 1 + int(np.argmax(front[last_below + 1:] > table.front_edge_x))
    assert front[passes] > table.front_edge_x
    assert bottom[passes:].min() >= table.top_height - sol.options.contact_tolerance - BETWEEN_TOL
    # higher than where it rests, and is lowered onto it.
    peak = int(np.argmax(bottom))
    assert peak > last_below and bottom[peak] > table.top_height + 0.01
    assert bottom[-1] == pytest.approx(table.top_height, abs=1e-6)
    # Lowered, not bounced (it may slide along the top at contact: sub-mm wiggles).
    assert np.all(np.diff(bottom[peak:]) <= 1e-3)
    print(f"box bottom peak {bottom[peak] - table.top_height:.4f} m above the top "
          f"at t = {dense_table['time'][peak]:.3f} s; passes the edge at "
          f"t = {dense_table['time'][passes]:.3f} s")


def test_without_the_rule_the_box_path_crosses_the_slab(paper_no_table_solution, dense_no_table):
    sol = paper_no_table_solution
    assert sol.task.table is not None  # the table is there, only the rule is off
    assert not sol.options.constraints.box_table
    depth = slab_penetration(sol.task, dense_no_table["box_center"])
    print(f"without the rule the box cuts {depth.max():.3f} m into the table top "
          f"at t = {dense_no_table['time'][np.argmax(depth)]:.3f} s")
    assert depth.max() > 0.05, f"deepest overlap only {depth.max():.3f} m"


# -- every constraint at the solution -------------------------------------------------------------
@pytest.mark.parametrize("name", SOLVED)
def test_all_constraint_groups_hold(name, request):
    sol = request.getfixturevalue(name)
    assert "transcription.gap" in sol.violations and "bounds" in sol.violations
    for group in ("kinematic.range_of_motion", "kinetic.strength", "layout.box_knee",
                  "other.cg_behind", "other.cg_above", "balance.stability",
                  "layout.box_head", "layout.box_trunk", "layout.box_thigh", "layout.box_shin"):
        assert group in sol.violations
    bad = {k: v for k, v in sol.violations.items() if not v <= TOL}
    assert not bad, bad
    assert sol.max_violation <= TOL


@pytest.mark.parametrize("name", SOLVED)
def test_kinematic_bounds_independently(name, request):
    sol = request.getfixturevalue(name)
    subj = sol.subject
    lo, hi = subj.rom_rad()
    vel = subj.velocity_limit.as_array()
    acc = subj.acceleration_limit.as_array()
    jerk = subj.jerk_limit.as_array()
    assert np.all(sol.q >= lo - TOL) and np.all(sol.q <= hi + TOL)
    assert np.all(np.abs(sol.qd) <= vel + TOL)
    assert np.all(np.abs(sol.qdd) <= acc + TOL)
    assert np.all(np.abs(sol.jerk) <= jerk + TOL)
    # The OCP also bounds angle and speed at the interval midpoints.
    h = sol.time[1] - sol.time[0]
    mid = sol.sample(sol.time[:-1] + h / 2)
    assert np.all(mid["q"] >= lo - TOL) and np.all(mid["q"] <= hi + TOL)
    assert np.all(np.abs(mid["qd"]) <= vel + TOL)


@pytest.mark.parametrize("name", SOLVED)
def test_box_knee_and_floor_rules_at_enforced_instants(name, request):
    sol = request.getfixturevalue(name)
    at = sol.sample(layout_times(sol))
    assert knee_rule(sol.task, at["box_center"], at["knee"]).min() >= -TOL
    assert (at["box_center"][:, 1] - sol.task.box_height / 2).min() >= -TOL


@pytest.mark.parametrize("name", SOLVED)
def test_start_and_end_postures_are_met_at_rest(name, request):
    sol = request.getfixturevalue(name)
    dyn = dynamics_for(load_model(sol.subject.height, sol.subject.mass))
    q0, q1 = end_postures(sol.subject, sol.task, dyn)
    np.testing.assert_allclose(sol.q[0], q0, atol=1e-8)
    np.testing.assert_allclose(sol.q[-1], q1, atol=1e-8)
    for arr in (sol.qd, sol.qdd):
        np.testing.assert_allclose(arr[[0, -1]], 0.0, atol=1e-8)
    np.testing.assert_allclose(sol.box_center[0], sol.task.start.box_center, atol=1e-6)
    np.testing.assert_allclose(sol.box_center[-1], sol.task.end.box_center, atol=1e-6)


@pytest.mark.parametrize("name", SOLVED)
def test_moments_equal_pinocchio_rnea_with_payload(name, request):
    sol = request.getfixturevalue(name)
    model = loaded_model(sol)
    data = model.createData()
    tau = np.array([pin.rnea(model, data, q, v, a).copy()
                    for q, v, a in zip(sol.q, sol.qd, sol.qdd, strict=True)])
    np.testing.assert_allclose(sol.moments, tau, atol=1e-6, rtol=0)
    # Between nodes too, on the exact motion.
    dense = sol.dense(per_interval=4)
    tau = np.array([pin.rnea(model, data, q, v, a).copy()
                    for q, v, a in zip(dense["q"], dense["qd"], dense["qdd"], strict=True)])
    np.testing.assert_allclose(dense["moments"], tau, atol=1e-6, rtol=0)


@pytest.mark.parametrize("name", SOLVED)
def test_box_cg_and_knee_equal_pinocchio(name, request):
    sol = request.getfixturevalue(name)
    model = loaded_model(sol)
    data = model.createData()
    grip, knee = model.getFrameId("grip"), model.getFrameId("knee")
    for k, q in enumerate(sol.q):
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(sol.box_center[k], data.oMf[grip].translation[[0, 2]],
                                   atol=1e-9)
        np.testing.assert_allclose(sol.knee[k], data.oMf[knee].translation[[0, 2]], atol=1e-9)
        # The loaded model's centre of mass is the system (body + box) CG; Pinocchio's
        # centerOfMass leaves out the fixed base (the feet), so add it back.
        moving = pin.centerOfMass(model, data, q)
        base = model.inertias[0]
        cg = (data.mass[0] * moving + base.mass * base.lever) / (data.mass[0] + base.mass)
        np.testing.assert_allclose(sol.cg[k], cg[[0, 2]], atol=1e-9)


@pytest.mark.parametrize("name", SOLVED)
def test_transition_is_exact(name, request):
    sol = request.getfixturevalue(name)
    h = sol.task.duration / sol.options.intervals
    np.testing.assert_allclose(np.diff(sol.time), h, atol=1e-12)
    q, qd, qdd = advance(sol.q[:-1], sol.qd[:-1], sol.qdd[:-1], sol.jerk, h)
    np.testing.assert_allclose(q, sol.q[1:], atol=1e-9)
    np.testing.assert_allclose(qd, sol.qd[1:], atol=1e-9)
    np.testing.assert_allclose(qdd, sol.qdd[1:], atol=1e-9)


@pytest.mark.parametrize("name", SOLVED)
def test_ratio_is_moment_over_strength_and_within_one(name, request):
    sol = request.getfixturevalue(name)
    strength = strength_by_sign(sol.subject, sol.moments)
    np.testing.assert_allclose(sol.strength, strength, rtol=1e-12)
    np.testing.assert_allclose(sol.ratio, sol.moments / strength, rtol=1e-12)
    assert np.abs(sol.ratio).max() <= 1 + TOL
    # Strength is enforced at the Simpson midpoints as well.
    h = sol.time[1] - sol.time[0]
    mid = sol.sample(sol.time[:-1] + h / 2)["moments"]
    assert np.abs(mid / strength_by_sign(sol.subject, mid)).max() <= 1 + TOL
    # Between those instants it is not enforced; the excess stays small.
    dense = sol.dense(per_interval=DENSE)["moments"]
    worst = np.abs(dense / strength_by_sign(sol.subject, dense)).max()
    print(f"{name}: largest |M/S| on the dense grid {worst:.6f}")
    assert worst <= 1.005


@pytest.mark.parametrize("name", SOLVED)
def test_effort_equals_an_independent_quadrature(name, request):
    sol = request.getfixturevalue(name)
    dense = sol.dense(per_interval=DENSE)
    ratio = dense["moments"] / strength_by_sign(sol.subject, dense["moments"])
    integrand = (ratio**2).sum(axis=1)
    t = dense["time"]
    trapezoid = float(np.sum((integrand[1:] + integrand[:-1]) / 2 * np.diff(t)))
    print(f"{name}: effort {sol.effort:.6f}, dense Simpson {simpson(integrand, t):.6f}, "
          f"trapezoid {trapezoid:.6f}")
    assert simpson(integrand, t) == pytest.approx(sol.effort, rel=0.01)
    assert trapezoid == pytest.approx(sol.effort, rel=0.01)


# -- efforts across cases -------------------------------------------------------------------------
def test_table_rule_costs_effort(paper_solution, paper_no_table_solution):
    print(f"effort with the table rule {paper_solution.effort:.4f}, "
          f"without {paper_no_table_solution.effort:.4f}")
    with_rule, without = (s.extra["criterion"]["objective"] for s in
                          (paper_solution, paper_no_table_solution))
    assert with_rule >= without * (1 - 1e-6)


def test_n50_and_n100_agree(paper_solution, paper_solution_n100):
    fine = paper_solution_n100
    for stage in fine.stages:
        print(f"N = 100 stage {stage.name}: {stage.return_status}, {stage.iterations} iterations, "
              f"{stage.solve_time_s:.1f} s")
    assert fine.success, fine.summary()
    assert fine.options.intervals == 100 and fine.q.shape == (101, 5)
    assert fine.max_violation <= TOL
    coarse_c, fine_c = (s.extra["criterion"]["objective"] for s in (paper_solution, fine))
    print(f"effort N = 50 {paper_solution.effort:.4f}, N = 100 {fine.effort:.4f}; criterion "
          f"{coarse_c:.4f}, {fine_c:.4f}, {abs(fine_c / coarse_c - 1):.2%} apart")
    # The finer grid resolves the motion better and may settle in a nearby local
    # optimum: a few per cent, not more.
    assert fine_c == pytest.approx(coarse_c, rel=0.05)


def test_n100_keeps_the_box_off_the_table(paper_solution_n100):
    sol = paper_solution_n100
    at = sol.sample(layout_times(sol))
    assert table_rule(sol.task, at["box_center"], sol.options.contact_tolerance).min() >= -TOL
    depth = slab_penetration(sol.task, sol.dense(per_interval=DENSE)["box_center"])
    assert depth.max() <= sol.options.contact_tolerance + BETWEEN_TOL


# -- CG rules ------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", SOLVED)
def test_cg_moves_behind_its_start_and_above_its_end(name, request):
    sol = request.getfixturevalue(name)
    margin = sol.options.cg_margin
    assert margin > 0
    assert sol.cg[:, 0].min() <= sol.cg[0, 0] - margin + TOL
    assert sol.cg[:, 1].max() >= sol.cg[-1, 1] + margin - TOL


# -- constraint switches ---------------------------------------------------------------------------
def test_without_layout_and_other_constraints(paper_relaxed_solution, paper_solution):
    sol = paper_relaxed_solution
    assert sol.success, sol.summary()
    cons = sol.options.constraints
    assert not (cons.box_table or cons.box_knee or cons.box_shin or cons.box_floor
                or cons.box_head or cons.box_trunk or cons.box_thigh)
    assert not (cons.cg_behind or cons.cg_above)
    assert cons.strength and cons.range_of_motion
    # from the nearest atlas lift: its motion meets the relaxed rules at once
    assert sol.stages[0].name == "warm" and sol.extra["warm_start"]["used"]
    assert not any(k.startswith(("layout.", "other.")) for k in sol.violations)
    assert sol.max_violation <= TOL
    # A relaxation of the full problem: its criterion (effort and smoothing) is lower.
    relaxed, full = (s.extra["criterion"]["objective"] for s in (sol, paper_solution))
    print(f"criterion without layout, body and CG rules {relaxed:.4f}, full {full:.4f}")
    assert relaxed <= full * (1 + 1e-6)


def test_a_neighbours_start_alone_when_the_atlas_is_not_compared(paper_solution):
    from liftsim.ocp.strategy.solve import solve

    sc = load_scenario(PAPER_TOML)
    heavier = replace(sc.task, load=sc.task.load * 1.1)
    alone = solve(sc.subject, heavier, sc.options, initial_guess=paper_solution,
                  compare_atlas=False)
    both = solve(sc.subject, heavier, sc.options, initial_guess=paper_solution)
    assert alone.success and both.success
    assert alone.extra["warm_start"]["from"] == "solution"
    # the comparison runs the nearest atlas lift's stages on top, and keeps the better
    assert "after" not in alone.extra["warm_start"]
    assert len(both.stages) > len(alone.stages)
    crit = [s.extra["criterion"]["objective"] for s in (alone, both)]
    assert crit[1] <= crit[0] * (1 + 1e-9)


# -- a clearance before the table's edge ----------------------------------------------------------
@pytest.fixture(scope="module")
def edge_lifts():
    """A box lifted from the floor in front of a closed table onto it, with the paper's
    2 cm before the edge and with 9 cm (``Task.edge_clearance``)."""
    sc = load_scenario("paper_lift")
    task = replace(sc.task, table=Table(front_edge_x=0.68, top_height=0.9, open_below=False),
                   start=Posture(box_center=(0.40, 0.15)), end=Posture(box_center=(0.78, 1.05)))
    options = replace(sc.options, time_limit=60.0)
    return {c: solve(sc.subject, replace(task, edge_clearance=c), options) for c in (None, 0.09)}


def test_the_box_keeps_the_edge_clearance_until_it_is_above_the_top(edge_lifts):
    for clearance, sol in edge_lifts.items():
        assert sol.success, sol.summary()
        assert sol.task.table_tolerance == (0.02 if clearance is None else clearance)
        dense = sol.dense(per_interval=DENSE)
        rule = table_rule(sol.task, dense["box_center"], sol.options.contact_tolerance)
        assert rule.min() >= -BETWEEN_TOL, f"rule short by {-rule.min():.4f} m at {clearance}"
    # The paper's lift passes within 9 cm of the edge below the top; with the clearance
    # the box rises before it comes that near. A tighter rule cannot lower the optimum
    # (here it costs 0.05 %; 0.1 % allows for the two local optima's tolerance).
    near = edge_lifts[None]
    wide = replace(near.task, edge_clearance=0.09)
    assert table_rule(wide, near.dense(per_interval=DENSE)["box_center"],
                      near.options.contact_tolerance).min() < -0.01
    assert edge_lifts[0.09].stages[-1].objective >= near.stages[-1].objective * (1 - 1e-3)


# -- a person on a platform -----------------------------------------------------------------------
def test_on_a_platform_the_box_may_start_below_the_soles():
    sc = load_scenario("paper_lift")
    low = replace(sc.task, start=Posture(box_center=(0.45, 0.15 - 0.08)))
    with pytest.raises(InputError) as info:
        solve(sc.subject, low, sc.options)
    assert info.value.field == "task.start"
    sol = solve(sc.subject, replace(low, platform_height=0.08),
                replace(sc.options, time_limit=60.0))
    assert sol.success, sol.summary()
    bottom = sol.dense(per_interval=DENSE)["box_center"][:, 1] - sol.task.box_height / 2
    assert bottom[0] == pytest.approx(-0.08, abs=2e-3)
    assert bottom.min() >= -0.08 - sol.options.contact_tolerance - BETWEEN_TOL
