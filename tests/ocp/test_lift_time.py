"""The lift-time ladder: slower lifts, each from the last, until one fails."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import pytest

from liftsim.ocp.strategy import lift_time
from liftsim.task import Task


def _fake_solver(shortest: float):
    """A solve_at that succeeds from ``shortest`` x the lift time upwards, and records calls."""
    calls = []

    def solve_at(task, previous, left):
        calls.append((task.duration, previous))
        ok = task.duration >= shortest - 1e-9
        return SimpleNamespace(success=ok, task=task, stages=())
    return solve_at, calls


@pytest.fixture
def task(paper_scenario) -> Task:
    return replace(paper_scenario.task, duration=2.0)


def test_the_ladder_stops_at_the_first_rung_that_fails_and_keeps_the_one_before(task):
    solve_at, calls = _fake_solver(2.0 * 1.1)
    result = lift_time.climb(task, solve_at, deadline=None)
    assert result.factor == 1.1 and result.lift_time == pytest.approx(2.2)
    assert result.tried == ((1.5, True), (1.3, True), (1.15, True), (1.1, True), (1.05, False))
    # Each rung starts from the one before; the first from defaults.
    assert calls[0][1] is None
    assert [c[1].task.duration for c in calls[1:]] == pytest.approx([3.0, 2.6, 2.3, 2.2])
    assert "2.20 s" in lift_time.note(result, task)


def test_a_ladder_that_reaches_the_task_returns_the_task_itself(task):
    solve_at, calls = _fake_solver(0.0)
    result = lift_time.climb(task, solve_at, deadline=None)
    assert result.factor == 1.0 and result.solution.task is task
    assert len(calls) == len(lift_time.LADDER)


def test_no_rung_solved_says_so_and_no_time_runs_none(task):
    solve_at, _ = _fake_solver(10.0)
    result = lift_time.climb(task, solve_at, deadline=None)
    assert result.factor is None and result.solution is None and result.tried == ((1.5, False),)
    assert "nor did it solve in 3.00 s" in lift_time.note(result, task)
    solve_at, calls = _fake_solver(0.0)
    none = lift_time.climb(task, solve_at, deadline=0.0)  # long past
    assert none.tried == () and calls == [] and lift_time.note(none, task) == ""


def test_each_rung_gets_the_time_that_is_left(task, monkeypatch):
    clock = iter(range(100, 200, 1))
    monkeypatch.setattr(lift_time._time, "perf_counter", lambda: float(next(clock)))
    lefts = []

    def solve_at(t, previous, left):
        lefts.append(left)
        return SimpleNamespace(success=True, task=t, stages=())
    result = lift_time.climb(replace(task), solve_at, deadline=104.0)
    # 4 s left, then 3, 2, 1: a first rung needs MIN_TIME_LEFT, later ones 0.5 s.
    assert lefts == [4.0, 3.0, 2.0, 1.0] and result.factor == 1.1


def test_the_paper_lift_in_1_5_s_is_told_the_lift_time_that_keeps_its_balance(paper_scenario):
    """Issue 19's example: infeasible by balance, and solved when slower (about 15 s)."""
    from liftsim.ocp.strategy.solve import solve

    sc = paper_scenario
    fast = replace(sc.task, duration=1.5)
    sol = solve(sc.subject, fast, replace(sc.options, time_limit=None))
    assert sol.status == "infeasible" and sol.blocking == "balance.stability", sol.message
    ladder = sol.extra["lift_time_ladder"]
    assert ladder["factor"] in lift_time.LADDER and 1.0 < ladder["factor"] < 1.5
    assert ladder["lift_time_s"] == pytest.approx(1.5 * ladder["factor"], abs=1e-3)
    assert f"{ladder['lift_time_s']:.2f} s" in sol.message
    # The ladder's stages are counted with the rest.
    assert any(s.name.startswith("1.5x-") for s in sol.stages)
    # The claim holds on its own: the lift at that time solves from defaults.
    slower = solve(sc.subject, replace(fast, duration=ladder["lift_time_s"]),
                   replace(sc.options, lift_time_ladder=False))
    assert slower.success, slower.summary()
    assert slower.max_violation <= 1e-6


def test_rungs_beyond_the_longest_lift_time_are_skipped(paper_scenario):
    from liftsim.task import MAX_DURATION

    long = replace(paper_scenario.task, duration=0.8 * MAX_DURATION)  # 1.5 and 1.3 x too long
    solve_at, calls = _fake_solver(0.0)
    result = lift_time.climb(long, solve_at, deadline=None)
    assert [f for f, _ in result.tried] == [1.15, 1.1, 1.05, 1.0]
    assert max(d for d, _ in calls) <= MAX_DURATION
