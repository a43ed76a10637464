"""The smoother: a solved lift that chatters is solved again with larger jerk weights."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import pytest

from liftsim.ocp.strategy import smoother


@pytest.fixture
def chattering(paper_solution, monkeypatch):
    """The paper lift, made to fail the smoothness check below a jerk weight of ``smooth_at``."""
    state = {"smooth_at": 150.0, "calls": []}

    def fake_smoothness(solution):
        return SimpleNamespace(passed=solution.options.jerk_weight >= state["smooth_at"])

    def solve_again(options, previous):
        state["calls"].append((options.jerk_weight, options.jerk_change_weight, previous))
        return previous.replaced(options=options, extra={})

    monkeypatch.setattr(smoother, "smoothness", fake_smoothness)
    solution = paper_solution.replaced(extra=dict(paper_solution.extra))
    return solution, solve_again, state


@pytest.fixture
def first_answer_chatters(monkeypatch):
    """Real solves whose first answer fails the smoothness check and every later one
    passes; the returned function starts that over for the next solve."""
    state = {"done": False}

    def fake_smoothness(solution):
        passed, state["done"] = state["done"], True
        return SimpleNamespace(passed=passed)

    monkeypatch.setattr(smoother, "smoothness", fake_smoothness)

    def start_over() -> None:
        state["done"] = False
    return start_over


def test_a_smooth_lift_is_returned_as_it_is(chattering):
    solution, solve_again, state = chattering
    state["smooth_at"] = 0.0
    assert smoother.smoothed(solution, solve_again, None) is solution
    assert state["calls"] == []


def test_a_chattering_lift_gets_both_weights_raised_until_it_is_smooth(chattering):
    solution, solve_again, state = chattering
    w, c = solution.options.jerk_weight, solution.options.jerk_change_weight
    state["smooth_at"] = 2.0 * w  # 1.5x still chatters, 2x does not
    out = smoother.smoothed(solution, solve_again, None)
    assert [(a, b) for a, b, _ in state["calls"]] == [(1.5 * w, 1.5 * c), (2.0 * w, 2.0 * c)]
    assert out.options.jerk_weight == 2.0 * w
    assert out.extra["smoothing_raised"] == {"factor": 2.0, "tried": [1.5, 2.0],
                                             "effort_before": solution.effort}
    # Every re-solve's stages are counted after the first solve's.
    assert len(out.stages) == 3 * len(solution.stages)
    assert out.stages[-1].name.startswith("smooth2x-")


def test_a_lift_no_raise_smooths_keeps_its_answer_and_says_what_was_tried(chattering):
    solution, solve_again, state = chattering
    state["smooth_at"] = float("inf")
    out = smoother.smoothed(solution, solve_again, None)
    assert out.options == solution.options and out.effort == solution.effort
    assert out.extra["smoothing_raised"] == {"factor": None, "tried": list(smoother.RAISES)}


def test_the_papers_own_criterion_is_never_smoothed(chattering):
    solution, solve_again, state = chattering
    bare = solution.replaced(options=replace(solution.options, jerk_weight=0.0,
                                             jerk_change_weight=0.0))
    assert smoother.smoothed(bare, solve_again, None) is bare and state["calls"] == []


def test_raises_stop_at_the_largest_weights_options_accept(chattering):
    from liftsim.options import MAX_JERK_CHANGE_WEIGHT

    solution, solve_again, state = chattering
    state["smooth_at"] = float("inf")
    heavy = solution.replaced(options=replace(solution.options,
                                              jerk_change_weight=0.6 * MAX_JERK_CHANGE_WEIGHT))
    out = smoother.smoothed(heavy, solve_again, None)
    assert out.extra["smoothing_raised"]["tried"] == [1.5]  # 2 x would pass the limit


def test_the_re_solve_from_its_own_motion_may_stop_at_the_acceptable_tolerance(
        monkeypatch, first_answer_chatters):
    """The smoother's re-solve, run for real: only its stages get fatrop's acceptable
    tolerance, and stopping there keeps the strict optimum and every rule.

    d100-light of the population benchmark: its re-solve with 1.5 x the weights
    took 362 iterations to fatrop's strict tolerance (session 16).
    """
    from liftsim.ocp.strategy import settings, stages
    from liftsim.ocp.strategy.solve import solve
    from liftsim.options import Options
    from liftsim.sweep.population import population

    draw = next(d for d in population(19, 101) if d.id == "d100-light")
    subject, task, options = draw.subject(), draw.task(), Options()
    seen: list[bool] = []
    real_options = stages.solver_options

    def spy(*args, **kwargs):
        seen.append(kwargs.get("acceptable", False))
        return real_options(*args, **kwargs)

    monkeypatch.setattr(stages, "solver_options", spy)

    def run() -> tuple[object, list]:
        seen.clear()
        first_answer_chatters()
        sol = solve(subject, task, options)
        assert sol.success, sol.summary()
        assert sol.extra["smoothing_raised"]["factor"] == 1.5
        re_solve = [s for s in sol.stages if s.name.startswith("smooth")]
        # the re-solve's stages only: the search's own starts stay strict (a start
        # run beside the first and killed unread is prepared but not recorded)
        k = len(re_solve)
        assert k and seen[-k:] == [True] * k and not any(seen[:-k])
        return sol, re_solve

    loose, re_solve = run()
    assert any("acceptable" in s.return_status for s in re_solve), \
        f"the re-solve no longer needs the acceptable tolerance: {loose.summary()}"
    monkeypatch.setattr(settings, "FATROP_ACCEPTABLE_TOLERANCE",
                        settings.FATROP_TOLERANCE_FACTOR * options.tolerance)
    strict, strict_re_solve = run()
    print(f"re-solve: {sum(s.iterations for s in re_solve)} iterations against "
          f"{sum(s.iterations for s in strict_re_solve)} strict")
    assert loose.max_violation <= 1e-5
    assert sum(s.iterations for s in re_solve) < sum(s.iterations for s in strict_re_solve)
    assert loose.extra["criterion"]["objective"] == pytest.approx(
        strict.extra["criterion"]["objective"], rel=1e-4)


def test_a_smoothed_answer_carries_the_users_time_limit(paper_scenario, first_answer_chatters):
    """The re-solve runs in the time left, but the answer's options are the user's."""
    from liftsim.ocp.strategy.solve import solve

    sc = paper_scenario
    sol = solve(sc.subject, sc.task, replace(sc.options, intervals=25, time_limit=30.0))
    assert sol.success and sol.extra["smoothing_raised"]["factor"] == 1.5
    assert sol.options.time_limit == 30.0
    assert sol.options.jerk_weight == 1.5 * sc.options.jerk_weight


def test_a_lift_no_raise_smooths_is_solved_without_the_box_path_term(chattering, monkeypatch):
    """With the box-path term on, the last try is the term off at the user's weights."""
    solution, solve_again, state = chattering
    boxed = solution.replaced(options=replace(solution.options, box_path_weight=25.0))
    monkeypatch.setattr(smoother, "smoothness",
                        lambda s: SimpleNamespace(passed=s.options.box_path_weight == 0))
    out = smoother.smoothed(boxed, solve_again, None)
    w, c = boxed.options.jerk_weight, boxed.options.jerk_change_weight
    assert [(a, b) for a, b, _ in state["calls"]] == [
        (f * w, f * c) for f in smoother.RAISES] + [(w, c)]
    assert out.options == replace(boxed.options, box_path_weight=0.0)
    assert out.extra["smoothing_raised"] == {"factor": None, "tried": list(smoother.RAISES),
                                             "effort_before": boxed.effort,
                                             "box_path_weight": 0.0}
    assert out.stages[-1].name.startswith("smooth-no-box-path-")


def test_without_the_box_path_term_nothing_more_is_tried(chattering):
    solution, solve_again, state = chattering
    state["smooth_at"] = float("inf")
    plain = solution.replaced(options=replace(solution.options, box_path_weight=0.0))
    smoother.smoothed(plain, solve_again, None)
    assert len(state["calls"]) == len(smoother.RAISES)
