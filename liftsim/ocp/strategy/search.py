"""The search for one task's solution: its starts in turn, then the diagnosis.

:func:`solve_between` is a solve once the end postures are known: the starts of
:mod:`liftsim.ocp.strategy.solve`'s docstring in turn (a known motion, the
atlas's lifts, the way out from under a table, the coarse pass, the cold
stages) until one solves the task, and, with a limit, the diagnosis of a task
none solves in the time it leaves (:mod:`liftsim.ocp.strategy.diagnosis`). What
:func:`~liftsim.ocp.strategy.solve.solve` does with the answer afterwards (the
lift-time ladder, the smoother) re-enters here with a known motion.
"""

from __future__ import annotations

import time as _time
from contextlib import closing
from dataclasses import replace

import numpy as np

from liftsim.body.dynamics import Dynamics
from liftsim.ocp.formulation.multipliers import sensitivity
from liftsim.ocp.formulation.parameters import parameter_vector, unpack_params
from liftsim.ocp.formulation.preflight import check_body_clearance, parameter_values
from liftsim.ocp.strategy import parallel_starts, starts
from liftsim.ocp.strategy.assemble import assemble
from liftsim.ocp.strategy.cold import cold_stages
from liftsim.ocp.strategy.diagnosis import diagnose
from liftsim.ocp.strategy.stages import Progress, SolvedStage, StageRunner, WarmStart, violations
from liftsim.ocp.strategy.warm import StartMotion, finished, structure_for, warm_stages
from liftsim.ocp.strategy.waypoints import check_exit, through
from liftsim.options import Options
from liftsim.solution import Solution
from liftsim.subject import Subject
from liftsim.task import Task

#: Iterations of the last resort of a solve without atlas starts, IPOPT on the
#: coarse stage fatrop failed: 60-85 ms each, and the runs that failed went on
#: to "infeasible" after 250-990.
IPOPT_BUDGET = 150
#: Share of ``options.time_limit`` kept for the diagnosis. Across the population
#: benchmark (10 s limit, 200 draws) every solved lift was solved within 4.4 s of
#: its solve call, while 6 of the 18 that stopped at the limit had found the
#: blocking rule (balance) and were cut while trying the whole task from there.
DIAGNOSIS_SHARE = 0.4
#: Below this reserve [s] the search keeps the whole time limit: a diagnosis
#: stage from an atlas lift takes 0.3-1 s, and one restoration as much again.
MIN_DIAGNOSIS_TIME = 1.0
#: ``initial_guess`` that asks for the nearest lifts of :mod:`liftsim.ocp.strategy.atlas` (the
#: default without a guess; kept as a name for scripts that ask for it).
ATLAS = "atlas"
#: The old name of :data:`ATLAS`, still accepted; "library" now means the compiled kernels.
LIBRARY = "library"


def _coarse_guess(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
                  run: StageRunner) -> tuple[Solution | None, dict | None]:
    """The task solved cold on ``options.coarse_intervals``, for the fine grid to start from.

    It reuses the fine solve's end postures. Its stages join the fine solve's
    statistics (``coarse-`` in front of their names), so iterations and times
    count all the work.
    """
    n = options.coarse_intervals
    smoothed = options.jerk_weight > 0 or options.jerk_change_weight > 0
    if n == 0 or options.intervals < 2 * n or not smoothed or run.out_of_time():
        # Without smoothing, the coarse motion led to higher optima (Options.coarse_intervals).
        return None, None
    left = None if run.deadline is None else max(run.deadline - _time.perf_counter(), 1e-3)
    coarse_options = replace(options, intervals=n, coarse_intervals=0, time_limit=left)
    progress = run.progress
    coarse = solve_between(
        subject, task, coarse_options, dynamics, run.q0, run.q1,
        None if progress is None else (lambda line: progress("coarse " + line)),
        initial_guess=None, cold_fallback=True, t_build=_time.perf_counter(), use_atlas=False)
    run.adopt(coarse.stages, prefix="coarse-", build_time=coarse.build_time_s)
    origin = {"from": "coarse grid", "intervals": n, "used": False}
    return (coarse if coarse.success else None), origin


def _from_atlas(run: StageRunner, dynamics: Dynamics, count: int
                ) -> tuple[SolvedStage | None, dict]:
    """The warm stages from the best ``count`` atlas starts in turn, until one succeeds.

    The starts are the :data:`~liftsim.ocp.strategy.starts.SCREENED_STARTS`
    nearest atlas lifts, ranked by :func:`liftsim.ocp.strategy.starts.ranked`.
    Each gets one iteration budget first, in forked processes beside each other
    where it can (:mod:`~liftsim.ocp.strategy.parallel_starts`: the answer is the
    same as one after another); when none solves, the one that ran
    out of budget still converging, nearest feasibility, gets its more budgets
    and switch rounds (:func:`~liftsim.ocp.strategy.warm.finished`). With
    ``options.atlas_best_of`` above 1, the starts go on after one solves until
    that many have, and the lowest optimum is kept.

    Returns:
        The last stage run (None if the atlas has no comparable lift) and what
        the solution records about the start.
    """
    s, t = run.subject, run.task
    origin: dict = {"from": ATLAS, "name": None, "used": False, "tried": []}
    stage = None
    if count == 0:
        return stage, origin
    problem = run.problem(dynamics, structure_for(run.options, t, s, "modes"))
    converging = []
    best = starts.best_starts(run, dynamics, problem, max(count, starts.SCREENED_STARTS))
    solved: list[tuple[SolvedStage, dict]] = []
    ranks = {id(lift): (dist, excess) for lift, dist, excess in best[:count]}
    lifts = [lift for lift, _, _ in best[:count]]
    wanted = run.options.atlas_best_of
    with closing(parallel_starts.first_budgets(run, dynamics, lifts, wanted)) as budgets:
        for lift, first in budgets:
            # a start that converged gets its switch rounds
            stage = finished(run, first, more=0) if first.success else first
            dist, excess = ranks[id(lift)]
            origin["tried"].append(lift.name)
            record = dict(origin, name=lift.name, distance=round(dist, 3), used=stage.success,
                          start_violation=round(excess, 4))
            if stage.success:
                solved.append((stage, record))
                if len(solved) >= wanted:
                    break
                continue
            origin = record
            if stage.still_converging:
                converging.append((stage.violation(run.params), lift, dist, excess, stage))
    if solved:
        # Each record shares origin's "tried" list, so it names every start tried.
        return min(solved, key=lambda s: s[0].stats.objective)
    if converging and not run.out_of_time():
        # A start that ran out of budget while closing in gets more only once the
        # others failed: where another start solved, the more budgets were spent
        # in vain (1-3 s of the slowest solved lifts of the population benchmark).
        _, lift, dist, excess, first = min(converging, key=lambda c: c[0])
        stage = finished(run, first)
        origin.update(name=lift.name, distance=round(dist, 3), used=stage.success,
                      start_violation=round(excess, 4), continued=True)
    return stage, origin


def solve_between(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
                   q0: np.ndarray, q1: np.ndarray, progress: Progress | None,
                   initial_guess: Solution | StartMotion | str | None, cold_fallback: bool,
                   t_build: float, use_atlas: bool = True, compare_atlas: bool = True,
                   diagnose_failure: bool = True) -> Solution:
    """:func:`solve` once the end postures are known (the coarse pass reuses them).

    ``t_build``: the ``time.perf_counter()`` at which this solve's set-up began;
    ``use_atlas``: whether to try the atlas's lifts (not on the coarse pass, which
    runs when they failed). With ``options.time_limit``, the search for a
    solution ends :data:`DIAGNOSIS_SHARE` of it before the limit (when that is
    at least :data:`MIN_DIAGNOSIS_TIME`), so that a task no start solves still
    gets its blocking rule named in time.
    """
    values = parameter_values(subject, task, options, dynamics, q0, q1)
    check_body_clearance(options, task, dynamics, values, q0, q1)
    way_out = check_exit(subject, task, options, dynamics, q0, values["head_axis"])
    params = parameter_vector(values)
    run = StageRunner(subject, task, options, q0, q1, params, progress, started=t_build)
    via = None
    if way_out is not None:
        via = StartMotion(*through(q0, way_out[0], q1, task.duration, options.intervals))
    build_time = _time.perf_counter() - t_build

    search_end = None
    if use_atlas and run.deadline is not None:
        reserve = DIAGNOSIS_SHARE * options.time_limit
        search_end = run.deadline - reserve if reserve >= MIN_DIAGNOSIS_TIME else None
    with run.until(search_end):
        result, origin, final = _search(run, dynamics, initial_guess, via, cold_fallback,
                                        use_atlas, compare_atlas)
    if final or result.success or not use_atlas or not diagnose_failure:
        return _solution(run, result, dynamics, origin, build_time)
    if not run.out_of_time():
        result, found = diagnose(run, dynamics, result, via)
        if found is not None:
            result, origin = _adopt(None, origin, result, found)
    if not result.success and run.out_of_time() and result.stats.name not in (
            "time-limit", "diagnosis", "unsolved"):
        result = run.stop(result, "time limit reached: no start solved the task in time, and "
                                  "the rule that blocks it was not found")
    return _solution(run, result, dynamics, origin, build_time)


def _search(run: StageRunner, dynamics: Dynamics,
            initial_guess: Solution | StartMotion | str | None, via: StartMotion | None,
            cold_fallback: bool, use_atlas: bool, compare_atlas: bool
            ) -> tuple[SolvedStage, dict | None, bool]:
    """The starts of the module docstring in turn, until one solves the task.

    Returns:
        The answer (a failed stage if none solved), what the solution records
        about its start, and whether it is final (a failed ``initial_guess``
        without ``cold_fallback``: no other start is wanted).
    """
    subject, task, options = run.subject, run.task, run.options
    result, origin = None, None
    if isinstance(initial_guess, StartMotion):  # the solve's own re-solves
        result = warm_stages(run, dynamics, initial_guess, acceptable=True)
        origin = {"from": "motion", "used": result.success}
        if not (result.success or cold_fallback):
            return result, origin, True
    if isinstance(initial_guess, Solution):
        origin = {"from": "solution", "name": initial_guess.name}
        result = warm_stages(run, dynamics, initial_guess)
        origin["used"] = result.success
        if not (result.success or cold_fallback):
            return result, origin, True
        if compare_atlas and result.success and (initial_guess.task != task
                                                 or initial_guess.subject != subject):
            # A neighbour's optimum can lead to another local optimum than the atlas's
            # starts (a sweep case ended 1.4 % above its cold solve): the better of both.
            # The atlas answer is the one a solve without a guess finds, not only its
            # first start's: where that failed and a later one solved, the first alone
            # left a warm answer 2.1 % above the solve from defaults (tests/sweep,
            # session 16). With atlas_starts = 0, compare_atlas still asks for one start.
            other, found = _from_atlas(run, dynamics, max(1, options.atlas_starts))
            result, origin = _lower(result, origin, other, found)
    # Some stage always runs, even past the time limit (its answer is reported as stopped).
    if use_atlas and not _solved(result) and not run.out_of_time():
        stage, found = _from_atlas(run, dynamics, options.atlas_starts)
        if stage is not None:
            result, origin = _adopt(result, origin, stage, found)
    by_way_out = False
    if (via is not None and use_atlas and options.atlas_starts > 0 and not _solved(result)
            and not run.out_of_time()):
        # The box starts under the table: through the posture that brings it out.
        stage = warm_stages(run, dynamics, via)
        by_way_out = stage.success
        result, origin = _adopt(result, origin, stage, {"from": "way out from under the table",
                                                        "used": stage.success})
    coarse_ran = False
    if (not _solved(result) or by_way_out) and not run.out_of_time():
        # The way out is a hand-made path, and its optimum can be a poorer local one:
        # on measured lifts from under a table it cost 0.82-0.98 where the coarse
        # pass found 0.72-0.85, and the thigh and trunk were 15 deg off the
        # measured ones instead of 6. So the coarse pass runs after it too, and the
        # lower criterion is kept.
        guess, found = _coarse_guess(subject, task, options, dynamics, run)
        coarse_ran = found is not None
        if guess is not None:
            stage = warm_stages(run, dynamics, guess)
            found["used"] = stage.success
            if by_way_out:
                result, origin = _lower(result, {**origin, "after": found}, stage, found)
            else:
                result, origin = _adopt(result, origin, stage, found)
    if result is None or (not result.success and not run.out_of_time() and not coarse_ran):
        # The cold stages on the fine grid only when no coarse pass ran: where the
        # cold stages failed on 15 intervals they failed on 50 too, 5x dearer.
        cold = cold_stages(run, dynamics, fallback=False)
        if result is None or cold.success or cold.solver == "fatrop":
            result = cold
    if (result.ipopt_may_help and not run.out_of_time() and not use_atlas
            and options.atlas_starts == 0):
        # Only on the coarse grid (IPOPT costs 5-10 fatrop iterations per iteration),
        # and only when no atlas start follows: in 22 runs of the population
        # benchmark none of the ~160 retries after atlas starts solved, at 0.8-1.7 s
        # each, all on lifts then answered infeasible. On the fine grid a failed
        # solve goes on to find the blocking rule instead.
        result = run.ipopt_retry(result, IPOPT_BUDGET)
    return result, origin, False


def _adopt(result: SolvedStage | None, origin: dict | None, stage: SolvedStage, found: dict
           ) -> tuple[SolvedStage, dict]:
    """The solve's answer and start record after another start ran ``stage``.

    A success replaces the answer; a failure only when there was none. The start
    is recorded as the origin, or after the earlier ones.
    """
    result = stage if result is None or stage.success else result
    return result, found if origin is None else {**origin, "after": found}


def _lower(result: SolvedStage, origin: dict, other: SolvedStage | None, found: dict
           ) -> tuple[SolvedStage, dict]:
    """The solved ``result``, or ``other`` when it solved with a lower criterion.

    Two starts of the same task can end in different local optima; the lower
    one is kept, and the start record then names ``other``'s (``found``).
    """
    if other is not None and other.success and other.stats.objective < result.stats.objective:
        return other, {**origin, "used": False, "after": found}
    return result, origin


def _solved(stage: SolvedStage | None) -> bool:
    return stage is not None and stage.success


def _solution(run: StageRunner, result: SolvedStage, dynamics: Dynamics, origin: dict | None,
              build_time: float) -> Solution:
    """The :class:`Solution` of a solve's last stage."""
    subject, task, options, params = run.subject, run.task, run.options, run.params
    if run.stats and result.stats is not run.stats[-1]:
        # An earlier stage's answer is kept (the better of two starts): it is the
        # solve's last word, its cost already counted.
        run.stats.append(replace(result.stats, name=result.stats.name + "-kept", iterations=0,
                                 solve_time_s=0.0, build_time_s=0.0))
    problem, w = result.problem, result.w
    nodes = problem.unpack(w)
    X = np.hstack([nodes["q"], nodes["qd"], nodes["qdd"]]).T
    effort = problem.effort(w, params)
    solution = assemble(subject=subject, task=task, options=options, dynamics=dynamics,
                        X=X, U=nodes["jerk"].T, stages=run.stats,
                        violations=violations(result, params),
                        build_time=build_time + run.build_time,
                        effort=effort,
                        sensitivity=sensitivity(problem, w, params, result.lam_g, result.lam_x,
                                                result.lbg, result.ubg))
    # What a warm start from this solution can reuse (not serialised with the solution).
    object.__setattr__(solution, "_warm_start", WarmStart(result.problem.structure, result.w,
                                                          result.lam_g, result.lam_x,
                                                          result.schedule))
    if origin is not None:
        solution.extra["warm_start"] = origin
    solution.extra["criterion"] = {
        "name": options.criterion, "jerk_weight": options.jerk_weight,
        "jerk_change_weight": options.jerk_change_weight,
        "box_path_weight": options.box_path_weight,
        # the weight in the criterion: scaled with the lift time and its held effort
        "jerk_weight_applied": float(unpack_params(params)["jerk_weight"][0]),
        "objective": result.stats.objective,
        "effort": effort,
    }
    return solution

