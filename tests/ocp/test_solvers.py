"""fatrop and IPOPT on the same stage-ordered NLP; warm starts against cold solves.

Short lifts (N = 25, the paper's constraint set) keep these quick; the point is
the agreement, not the discretisation.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import PAPER_TOML

from liftsim.ocp.strategy.solve import solve
from liftsim.options import Constraints
from liftsim.scenario import load_scenario

N = 25


def _options(solver: str, **changes):
    sc = load_scenario(PAPER_TOML)
    # The cold stages (no atlas start): the solvers are compared on them, without
    # the smoother's re-solves.
    return sc, replace(sc.options, intervals=N, constraints=Constraints.paper(), solver=solver,
                       atlas_starts=0, raise_smoothing=False, **changes)


@pytest.fixture(scope="module")
def cold():
    sc, options = _options("fatrop")
    return solve(sc.subject, sc.task, options)


@pytest.fixture(scope="module")
def cold_ipopt():
    sc, options = _options("ipopt")
    return solve(sc.subject, sc.task, options)


def _criterion(sol) -> float:
    return sol.extra["criterion"]["objective"]


def test_fatrop_is_the_default_and_needs_no_fallback(cold):
    assert cold.options.solver == "fatrop"
    assert cold.success, cold.summary()
    assert [s.name for s in cold.stages] == ["smooth", "full"]
    assert cold.max_violation <= 1e-6


@pytest.mark.parametrize("change_weight", [None, pytest.param(0.0, marks=pytest.mark.xfail(
    strict=False, reason="issue 19: the cold paths can end in two local optima 1-2 % apart at "
    "N = 25. Sessions 12-14 at the default jerk-change weight 30 (fatrop 3.527, IPOPT 3.490); "
    "since the box may sink 0.5 mm instead of 1 mm into a surface while it moves (session 15) "
    "the default agrees (3.5476 both) and the weight 0 does not (fatrop 3.506, IPOPT "
    "3.448)"))])
def test_fatrop_and_ipopt_reach_the_same_optimum(cold, cold_ipopt, change_weight):
    if change_weight is not None:
        sc, fatrop = _options("fatrop", jerk_change_weight=change_weight)
        cold = solve(sc.subject, sc.task, fatrop)
        cold_ipopt = solve(sc.subject, sc.task, _options("ipopt",
                                                         jerk_change_weight=change_weight)[1])
    assert cold_ipopt.success and not any(s.name.endswith("-ipopt") for s in cold.stages)
    a, b = _criterion(cold), _criterion(cold_ipopt)
    print(f"criterion fatrop {a:.6f} ({cold.iterations} iterations), ipopt {b:.6f} "
          f"({cold_ipopt.iterations} iterations)")
    assert a == pytest.approx(b, rel=5e-3)
    assert cold.effort == pytest.approx(cold_ipopt.effort, rel=5e-3)


def test_a_warm_start_from_the_solution_stays_there(cold):
    sc, options = _options("fatrop")
    warm = solve(sc.subject, sc.task, options, initial_guess=cold)
    assert [s.name for s in warm.stages] == ["warm"]
    assert warm.success, warm.summary()
    print(f"warm: {warm.iterations} iterations, criterion {_criterion(warm):.6f} "
          f"against cold {_criterion(cold):.6f}")
    assert _criterion(warm) == pytest.approx(_criterion(cold), rel=1e-4)
    assert warm.iterations < cold.iterations / 4
    np.testing.assert_allclose(warm.q, cold.q, atol=0.02)


def test_a_warm_start_from_a_neighbouring_task_agrees_with_its_cold_solve(cold):
    sc, options = _options("fatrop")
    heavier = replace(sc.task, load=sc.task.load * 1.1)
    warm = solve(sc.subject, heavier, options, initial_guess=cold)
    fresh = solve(sc.subject, heavier, options)
    assert warm.success and fresh.success
    gap = _criterion(warm) / _criterion(fresh) - 1
    print(f"load +10 %: warm {warm.iterations} iterations, cold {fresh.iterations}; "
          f"criterion warm {_criterion(warm):.6f}, cold {_criterion(fresh):.6f} ({gap:+.3%})")
    # Not worse than the cold solve: with the default jerk weight the cold start of
    # this task lands 2 % above the warm one (another local optimum), which is the
    # cold start's weakness, not the warm start's (reported in the note).
    assert gap <= 0.01
    assert warm.iterations < fresh.iterations


def test_a_motion_without_multipliers_warm_starts_through_the_mode_schedule(cold):
    """A guess of another grid carries no usable multipliers: the mode form takes over."""
    sc, options = _options("fatrop")
    coarse = replace(options, intervals=20)
    guess = solve(sc.subject, sc.task, coarse)
    warm = solve(sc.subject, sc.task, options, initial_guess=guess)
    assert warm.success, warm.summary()
    assert warm.stages[0].name == "warm"
    print(f"from N = 20: {[(s.name, s.iterations) for s in warm.stages]}, criterion "
          f"{_criterion(warm):.6f} against cold {_criterion(cold):.6f}")
    assert _criterion(warm) == pytest.approx(_criterion(cold), rel=0.01)


def test_iteration_limit_and_time_limit_are_obeyed():
    sc, options = _options("ipopt", max_iterations=5, continuation=False)
    sol = solve(sc.subject, sc.task, options)
    assert not sol.success and sol.status == "iteration_limit"
    assert all(s.iterations <= 5 for s in sol.stages)
    sc, options = _options("ipopt", time_limit=0.05)
    lines: list[str] = []
    sol = solve(sc.subject, sc.task, options, progress=lines.append)
    assert not sol.success and sol.status == "iteration_limit"
    assert any(": iteration 0," in line for line in lines)  # IPOPT reports every iteration
    # stopped in the first stage, nothing after it but the record of why
    assert [s.name for s in sol.stages] == ["smooth", "time-limit"]


def test_fatrop_stage_is_cut_to_the_time_left():
    # fatrop takes no wall-time limit: the time left becomes its iteration budget
    # (a power of two, at a prior cost per iteration), the stage stops there, and
    # the solve must not call the smooth answer (no table rule) a solution.
    from liftsim.ocp.strategy.stages import DEADLINE_MARGIN, PRIOR_SECONDS_PER_ITERATION

    sc, options = _options("fatrop", time_limit=0.01)
    sol = solve(sc.subject, sc.task, options)
    assert not sol.success and sol.status == "iteration_limit"
    assert [s.name for s in sol.stages] == ["smooth", "time-limit"]
    assert "time limit" in sol.message
    # fatrop counts one iteration past its max_iter
    assert sol.stages[0].status == "iteration_limit" and sol.stages[0].iterations <= 2
    # a limit worth 20 prior iterations of this grid allows 16 at most
    per = PRIOR_SECONDS_PER_ITERATION * N
    sol = solve(sc.subject, sc.task, replace(options, time_limit=20 * DEADLINE_MARGIN * per))
    first = sol.stages[0]
    assert first.name == "smooth" and first.iterations <= 17


def test_fatrop_reports_every_iteration_and_prints_nothing(cold, capsys):
    sc, options = _options("fatrop")
    lines: list[str] = []
    warm = solve(sc.subject, sc.task, options, initial_guess=cold, progress=lines.append)
    rows = [line for line in lines if ": iteration " in line]
    assert warm.success and rows
    # one row per iteration, from 0 (the start) to fatrop's last
    assert [int(r.split("iteration ")[1].split(",")[0].split()[0]) for r in rows] == list(
        range(warm.iterations + 1))
    assert float(rows[-1].rsplit(" ", 1)[1]) == pytest.approx(warm.stages[-1].objective,
                                                                rel=1e-5)
    assert capsys.readouterr().out == ""  # fatrop's table went to the progress lines only


def test_fatrop_iterations_count_its_restoration_phase():
    from liftsim.ocp.strategy.settings import iterations, status_of

    # The stats of a failed fatrop stage: 103 iterations counted, 1001 run (restoration).
    stats = {"iter_count": 103, "n_call_nlp_hess_l": 1001, "success": False,
             "return_status": "", "fatrop": {"return_flag": 4, "iterations_count": 103}}
    assert iterations(stats) == 1001
    assert status_of(stats, 1000)[0] == "iteration_limit"
    assert status_of(stats, 3000)[0] == "solver_error"
    ipopt = {"iter_count": 57, "n_call_nlp_hess_l": 58, "return_status": "Solve_Succeeded"}
    assert iterations(ipopt) == 57 and status_of(ipopt, 1000)[0] == "success"


def test_only_a_stage_that_ran_out_while_converging_is_continued():
    from liftsim.ocp.strategy.settings import FATROP_MAX_ITERATIONS
    from liftsim.ocp.strategy.stages import SolvedStage
    from liftsim.solution import StageStats

    def stage(status: str, solver: str, flag: int | None, name: str = "warm") -> SolvedStage:
        stats = StageStats(name=name, return_status="", status=status, iterations=121,
                           solve_time_s=1.0, build_time_s=0.0, objective=1.0, variables=1,
                           constraints=1)
        empty = np.zeros(1)
        return SolvedStage(None, None, empty, empty, empty, empty, empty, empty, empty, stats,
                     solver=solver, flag=flag)

    assert stage("iteration_limit", "fatrop", FATROP_MAX_ITERATIONS).still_converging
    assert stage("iteration_limit", "ipopt", None).still_converging
    # stuck, not slow: a failed line search (4) at the limit, or any other end
    assert not stage("iteration_limit", "fatrop", 4).still_converging
    assert not stage("solver_error", "fatrop", FATROP_MAX_ITERATIONS).still_converging
    assert not stage("success", "fatrop", 0).still_converging
    assert not stage("iteration_limit", "ipopt", None, name="time-limit").still_converging


def test_only_a_stage_that_continues_a_found_motion_gets_the_acceptable_tolerance():
    from liftsim.ocp.strategy.settings import FATROP_ACCEPTABLE_TOLERANCE, solver_options
    from liftsim.options import Options

    options = Options()
    loose = solver_options(options, "fatrop", warm=True, acceptable=True)
    assert loose["fatrop.tol_acceptable"] == FATROP_ACCEPTABLE_TOLERANCE
    # looser than the strict tolerance, held as long as fatrop's own count asks
    assert FATROP_ACCEPTABLE_TOLERANCE > loose["fatrop.tol"]
    assert "fatrop.tol_acceptable" not in solver_options(options, "fatrop", warm=True)
    assert not any("acceptable_tol" in k or "tol_acceptable" in k
                   for k in solver_options(options, "ipopt", acceptable=True))


@pytest.mark.parametrize("atlas_starts", [0, 1])
def test_ipopt_retries_a_failed_coarse_stage_only_when_no_atlas_start_follows(atlas_starts):
    """A coarse stage fatrop fails goes to IPOPT on the cold path alone.

    After atlas starts, none of ~160 such retries in 22 population runs solved
    (session 24). Three iterations per stage make every fatrop stage fail.
    """
    sc = load_scenario(PAPER_TOML)
    options = replace(sc.options, intervals=N, coarse_intervals=10, max_iterations=3,
                      atlas_starts=atlas_starts, lift_time_ladder=False)
    sol = solve(sc.subject, sc.task, options)
    names = [s.name for s in sol.stages]
    assert not sol.success and any(n.startswith("coarse-") for n in names), names
    retried = [n for n in names if n.startswith("coarse-") and n.endswith("-ipopt")]
    assert bool(retried) == (atlas_starts == 0), names
