"""Rows far from binding (body outline, strength) are left out of warm stages and checked
at their end."""

import numpy as np
import pytest
from helpers import paper_runner

from liftsim.ocp.strategy import far_rows
from liftsim.ocp.strategy.stages import largest_violation


@pytest.fixture(scope="module")
def warm_stage_inputs(paper_solution):
    """The paper lift's runner, its problem and the solved motion as a warm start."""
    dynamics, run = paper_runner()
    ws = paper_solution._warm_start
    return run, run.problem(dynamics, ws.structure), ws


def _recording(monkeypatch) -> list[np.ndarray]:
    seen: list[np.ndarray] = []
    choose = far_rows.far_rows

    def recorded(*args, **kwargs):
        rows = choose(*args, **kwargs)
        seen.append(rows)
        return rows

    monkeypatch.setattr(far_rows, "far_rows", recorded)
    return seen


def test_the_rows_left_out_are_body_outline_and_strength_rows_with_more_slack_than_their_margin(
        warm_stage_inputs):
    run, problem, ws = warm_stage_inputs
    lbg, ubg = problem.bounds(run.subject, ws.schedule)
    rows = far_rows.far_rows(problem, ws.w, run.params, lbg, ubg)
    candidates, margins = far_rows.candidate_rows(problem)
    groups = problem.row_table()["group"]
    assert set(groups[rows]) <= set(far_rows.FAR_GROUPS)
    assert "layout.box_head" not in far_rows.FAR_GROUPS
    g = np.asarray(problem.constraint_function(ws.w, run.params)).ravel()
    slack = np.minimum(g - lbg, ubg - g)
    margin_of = dict(zip(candidates, margins, strict=True))
    assert all(slack[r] > margin_of[r] for r in rows)
    kept = np.setdiff1d(candidates, rows)
    bounded = np.isfinite(lbg[kept]) | np.isfinite(ubg[kept])
    assert all(slack[r] <= margin_of[r] for r in kept[bounded])
    # The box stays well clear of the trunk, thighs and shins; of the strength
    # rows at least those of the direction a joint is not loaded in are left out.
    body = np.isin(groups[candidates], ["layout.box_trunk", "layout.box_thigh",
                                        "layout.box_shin"])
    assert np.isin(candidates[body], rows).mean() > 0.8
    strength = candidates[groups[candidates] == "kinetic.strength"]
    assert np.isin(strength, rows).mean() >= 0.5


def test_a_warm_stage_without_the_far_rows_reaches_the_same_optimum_meeting_all_of_them(
        warm_stage_inputs, monkeypatch):
    run, problem, ws = warm_stage_inputs
    seen = _recording(monkeypatch)
    short = run.run("warm", problem, ws.w, ws.schedule, warm=True)
    assert seen and seen[-1].size > 0
    monkeypatch.setattr(far_rows, "FAR_GROUPS", {})
    full = run.run("warm", problem, ws.w, ws.schedule, warm=True)
    assert short.success and full.success
    assert seen[-1].size == 0
    # The stage's own bounds are the whole problem's, and its answer meets them.
    lbg, ubg = problem.bounds(run.subject, ws.schedule)
    np.testing.assert_array_equal(short.lbg, lbg)
    assert largest_violation(problem, short.w, run.params, short.lbx, short.ubx, lbg,
                             ubg) <= 1e-6
    assert short.stats.objective == pytest.approx(full.stats.objective, rel=1e-5)


def test_a_left_out_row_broken_at_the_end_sends_the_stage_again_with_every_row(
        warm_stage_inputs, monkeypatch):
    run, problem, ws = warm_stage_inputs
    check = far_rows.broken
    calls = []

    def first_call_broken(g, lbg, ubg, rows):
        calls.append(rows.size)
        return rows[:3] if len(calls) == 1 else check(g, lbg, ubg, rows)

    monkeypatch.setattr(far_rows, "broken", first_call_broken)
    before = len(run.stats)
    stage = run.run("warm", problem, ws.w, ws.schedule, warm=True)
    names = [s.name for s in run.stats[before:]]
    assert names == ["warm", "warm-all-rows"]
    assert "rows left out are broken" in run.stats[before].return_status
    assert stage.stats.name == "warm-all-rows" and stage.success
    assert calls == [calls[0]]  # the second stage left nothing out


def test_a_stage_without_a_rule_leaves_nothing_out(warm_stage_inputs, monkeypatch):
    run, problem, ws = warm_stage_inputs
    seen = _recording(monkeypatch)
    run.run("without", problem, ws.w, ws.schedule, warm=True, relax=("balance.stability",))
    assert seen == []
