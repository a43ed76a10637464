"""The built-in library of solved lifts and warm starts from it."""

from __future__ import annotations

import numpy as np
import pytest

from liftsim.errors import InputError
from liftsim.ocp import library


def _lift(name: str, table: bool, **feats: float) -> library.LibraryLift:
    base = {"height": 1.8, "mass": 90.0, "load": 10.0, "duration": 2.6, "start_x": 0.45,
            "start_z": 0.15, "end_x": 0.55, "end_z": 1.2}
    if table:
        base.update(table_top=1.05, table_edge=0.35)
    base.update(feats)
    z = np.zeros((3, 5))
    return library.LibraryLift(name, base, table, np.arange(3.0), z, z, z, z[:2])


def test_nearest_takes_the_closest_task_of_the_same_kind():
    lib = (_lift("light", True, load=5.0), _lift("heavy", True, load=15.0),
           _lift("bare", False, load=10.0))
    query = dict(lib[0].features, load=12.0)
    lift, d = library.nearest(query, lib)
    assert lift.name == "heavy" and d == pytest.approx(3.0 / library.SCALES["load"])
    no_table = {k: v for k, v in query.items() if not k.startswith("table")}
    assert library.nearest(no_table, lib)[0].name == "bare"
    assert library.nearest(no_table, lib[:2]) is None


def test_the_distance_scales_each_feature():
    a = _lift("a", True).features
    for key, scale in library.SCALES.items():
        b = dict(a, **{key: a[key] + scale})
        assert library.distance(a, b) == pytest.approx(1.0)
    assert library.distance(a, _lift("b", False).features) == float("inf")


def test_the_packaged_library_holds_lifts_at_rest_at_both_ends():
    lifts = library.lifts()
    assert {lift.table for lift in lifts} == {True, False}
    for lift in lifts:
        n = lift.time.size - 1
        assert lift.q.shape == lift.qd.shape == lift.qdd.shape == (n + 1, 5)
        assert lift.jerk.shape == (n, 5)
        # A lift starts and ends at rest (the OCP's boundary conditions).
        np.testing.assert_allclose(lift.qd[[0, -1]], 0.0, atol=1e-6)
        np.testing.assert_allclose(lift.qdd[[0, -1]], 0.0, atol=1e-5)
        # The stored jerk integrates to the stored accelerations.
        np.testing.assert_allclose(lift.qdd[0] + np.cumsum(lift.jerk * np.diff(lift.time)[:, None],
                                                           axis=0), lift.qdd[1:], atol=1e-5)


def test_a_library_start_reaches_the_cold_optimum(paper_solution):
    """The paper lift is not in the library; started from its nearest lift it solves as well."""
    from liftsim.ocp.solve import solve
    from liftsim.scenario import load_scenario

    sc = load_scenario("paper_lift")
    warm = solve(sc.subject, sc.task, sc.options, initial_guess="library")
    assert warm.success, warm.summary()
    origin = warm.extra["warm_start"]
    assert origin["from"] == "library" and origin["used"] and origin["distance"] > 0
    assert warm.stages[0].name == "warm"
    cold = paper_solution.extra["criterion"]["objective"]
    objective = warm.extra["criterion"]["objective"]
    print(f"library start from {origin['name']} (distance {origin['distance']:.2f}): "
          f"objective {objective:.5f} in {warm.iterations} iterations; cold {cold:.5f} in "
          f"{paper_solution.iterations}")
    assert objective <= cold * 1.01
    assert warm.iterations < paper_solution.iterations
    # The boundary postures are those of the task.
    np.testing.assert_allclose(warm.q[[0, -1]], paper_solution.q[[0, -1]], atol=1e-9)
    assert max(warm.violations.values()) <= 1e-6


def test_an_unknown_guess_name_is_refused():
    from liftsim.ocp.solve import solve
    from liftsim.scenario import load_scenario

    sc = load_scenario("paper_lift")
    with pytest.raises(InputError, match="initial_guess"):
        solve(sc.subject, sc.task, sc.options, initial_guess="nearest")


def test_a_failed_cold_start_is_retried_from_the_library(monkeypatch):
    from dataclasses import replace

    from liftsim.ocp import solve as solve_module
    from liftsim.scenario import load_scenario

    real = solve_module._cold_stages

    def starved(run, dynamics, fallback=True):
        # Three iterations per stage: the cold stages cannot converge.
        options, run.options = run.options, replace(run.options, max_iterations=3)
        try:
            return real(run, dynamics, fallback)
        finally:
            run.options = options

    monkeypatch.setattr(solve_module, "_cold_stages", starved)
    sc = load_scenario("paper_lift")
    # one grid: with the coarse first pass, the coarse solve itself is retried from the library
    sol = solve_module.solve(sc.subject, sc.task, replace(sc.options, coarse_intervals=0))
    origin = sol.extra["warm_start"]
    assert origin["from"] == "library" and origin["after"] == "cold start failed"
    assert sol.success and origin["used"], sol.summary()
    names = [s.name for s in sol.stages]
    assert names[0] == "smooth" and "warm" in names
    assert [s.status for s in sol.stages][0] != "success"
    # The failed full stage goes to the library before IPOPT, which then is not needed.
    assert "full" in names and "full-ipopt" not in names


def test_ipopt_retries_the_full_stage_when_the_library_start_fails_too(monkeypatch):
    from dataclasses import replace

    from liftsim.ocp import solve as solve_module
    from liftsim.scenario import load_scenario

    real_cold, real_warm = solve_module._cold_stages, solve_module._warm_stages

    def starved_fatrop(run, dynamics, fallback=True):
        # fatrop gets three iterations and fails; IPOPT, later, gets the usual limit.
        options = run.options
        run.options = replace(options, max_iterations=3)
        try:
            stage = real_cold(run, dynamics, fallback)
        finally:
            run.options = options
        return stage

    def failing_library(run, dynamics, guess):
        stage = real_warm(run, dynamics, guess)
        stage.stats = replace(stage.stats, status="solver_error")
        return stage

    monkeypatch.setattr(solve_module, "_cold_stages", starved_fatrop)
    monkeypatch.setattr(solve_module, "_warm_stages", failing_library)
    sc = load_scenario("paper_lift")
    sol = solve_module.solve(sc.subject, sc.task, replace(sc.options, intervals=12))
    names = [s.name for s in sol.stages]
    assert names[-1] == "full-ipopt" and "warm" in names, names
    assert sol.success and not sol.extra["warm_start"]["used"]


def test_a_failed_library_entry_is_retried_from_the_nearest_table_of_its_subject():
    from liftsim.ocp.library_build import _nearest_solved

    solved = {("a", None, 5.0): "a-bare", ("a", 0.75, 5.0): "a-low", ("a", 1.37, 15.0): "a-high",
              ("b", 1.05, 5.0): "b-mid"}
    assert _nearest_solved(solved, "a", 1.05, 5.0) == "a-low"
    assert _nearest_solved(solved, "a", 1.3, 5.0) == "a-high"
    assert _nearest_solved(solved, "a", None, 5.0) is None  # no table: nothing to lean on
    assert _nearest_solved(solved, "c", 1.05, 5.0) is None


def test_a_cold_full_stage_gets_a_budget_before_the_library_start(monkeypatch):
    from dataclasses import replace

    from liftsim.ocp import solve as solve_module
    from liftsim.scenario import load_scenario

    assert solve_module.cold_iteration_budget(16) == 300  # what converging stages need
    assert solve_module.cold_iteration_budget(200) == 800
    monkeypatch.setattr(solve_module, "cold_iteration_budget", lambda intervals: 3)
    sc = load_scenario("paper_lift")
    sol = solve_module.solve(sc.subject, sc.task, replace(sc.options, intervals=12))
    stages = {s.name: s for s in sol.stages}
    assert stages["smooth"].status == "success" and stages["smooth"].iterations > 3
    assert stages["full"].status == "iteration_limit" and stages["full"].iterations <= 4
    assert sol.success and "warm" in stages and "full-ipopt" not in stages
    assert sol.extra["warm_start"]["after"] == "cold start failed"
