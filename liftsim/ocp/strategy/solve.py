"""Predict a lift: validate the task, solve the stage-ordered OCP in stages, assemble a Solution.

Stages of a solve (each reported in ``Solution.stages``), in the order they are
tried until one succeeds:

* from a known motion (``initial_guess``, a neighbouring task's solution):
  ``warm``, the paper's if-then rules in the mode form with the schedule read
  off the guess, started from the guess; then ``switch`` re-solves while some
  sample's enforced alternative binds and another holds (see
  :mod:`liftsim.ocp.formulation.schedule`), so the result is a local optimum of the rules
  themselves, not only of the schedule. The nearest atlas lift is tried too and
  the better answer kept.
* from the ``options.atlas_starts`` best starts among the nearest lifts of the atlas
  (:mod:`liftsim.ocp.strategy.atlas`), each stretched to the lift time and bent to the
  task's end postures: the same ``warm`` and ``switch`` stages.
* for a box under an open table, from a motion through the posture that
  brings it out (:mod:`liftsim.ocp.strategy.waypoints`). That path is made by
  hand, so when it succeeds the coarse pass below runs as well and the lower
  criterion is kept.
* on a fine grid with a smoothing weight on, the task solved cold on
  ``options.coarse_intervals`` first (``coarse-smooth``, ``coarse-full``), then
  the ``warm`` stages from that motion; else the cold stages on the grid itself:
  ``smooth``, the box in front of the knee everywhere and no table rule, from a
  minimum-jerk motion, then ``full``, the rules as exact disjunctions.
* when none succeeds, the diagnosis: rule families left out in turn until the
  lift solves, which names the rule that blocks it (status ``infeasible``).

The stages live in :mod:`~liftsim.ocp.strategy.warm` (from a known motion),
:mod:`~liftsim.ocp.strategy.cold` (from a minimum-jerk motion) and
:mod:`~liftsim.ocp.strategy.diagnosis`. Each warm stage has an iteration budget
(:func:`~liftsim.ocp.strategy.warm.warm_iteration_budget`), each cold one
:func:`~liftsim.ocp.strategy.cold.cold_iteration_budget`; the solve checks
``options.time_limit`` after every stage, and with a limit the search for a
solution leaves :data:`DIAGNOSIS_SHARE` of it to the diagnosis.

Every stage runs with ``options.solver`` (fatrop by default); on the coarse
grid a stage fatrop fails is solved again by IPOPT (``<stage>-ipopt``)
(:mod:`liftsim.ocp.strategy.stages`). Tasks that no motion can solve are refused before
any of this (:mod:`liftsim.ocp.formulation.preflight`).
"""

from __future__ import annotations

import time as _time
from dataclasses import replace

import numpy as np

from liftsim._validation import check_instance
from liftsim.body.dynamics import Dynamics, dynamics_for
from liftsim.body.model import model_for
from liftsim.body.posture import end_postures
from liftsim.errors import InputError
from liftsim.ocp.formulation.multipliers import sensitivity
from liftsim.ocp.formulation.parameters import parameter_vector, unpack_params
from liftsim.ocp.formulation.preflight import (
    check_body_clearance,
    check_static_strength,
    parameter_values,
)
from liftsim.ocp.strategy import lift_time, smoother, starts
from liftsim.ocp.strategy.assemble import assemble
from liftsim.ocp.strategy.cold import cold_stages
from liftsim.ocp.strategy.diagnosis import diagnose
from liftsim.ocp.strategy.stages import Progress, SolvedStage, StageRunner, WarmStart, violations
from liftsim.ocp.strategy.warm import StartMotion, finished, structure_for, warm_stages
from liftsim.ocp.strategy.waypoints import check_exit, through
from liftsim.options import Options
from liftsim.solution import Solution
from liftsim.subject import Subject
from liftsim.task import Task, check_layout

#: Iterations of the last resort, IPOPT on the stage fatrop failed: 60-85 ms each,
#: and the runs that failed went on to "infeasible" after 250-990.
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


def _check_arguments(subject: object, task: object, options: object, progress: object,
                     initial_guess: object) -> None:
    """solve()'s arguments are the input objects, not their dictionaries or names."""
    check_instance("subject", subject, Subject, "a liftsim.Subject")
    check_instance("task", task, Task, "a liftsim.Task")
    if options is not None:
        check_instance("options", options, Options, "a liftsim.Options or None")
    if progress is not None and not callable(progress):
        raise InputError("progress", progress, "a function of one line of text, or None")
    if initial_guess is not None and not (isinstance(initial_guess, str)
                                          and initial_guess in (ATLAS, LIBRARY)):
        check_instance("initial_guess", initial_guess, Solution,
                       f'a liftsim.Solution, "{ATLAS}" or None')
    check_layout(task, subject.height)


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
    coarse = _solve_between(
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
    Each gets one iteration budget first; when none solves, the one that ran
    out of budget still converging, nearest feasibility, gets its more budgets
    and switch rounds (:func:`~liftsim.ocp.strategy.warm.finished`).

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
    for lift, dist, excess in best[:count]:
        if run.out_of_time():
            break
        stage = warm_stages(run, dynamics, lift, more=0)
        origin["tried"].append(lift.name)
        origin.update(name=lift.name, distance=round(dist, 3), used=stage.success,
                      start_violation=round(excess, 4))
        if stage.success:
            return stage, origin
        if stage.still_converging:
            converging.append((stage.violation(run.params), lift, dist, excess, stage))
    if converging and not run.out_of_time():
        # A start that ran out of budget while closing in gets more only once the
        # others failed: where another start solved, the more budgets were spent
        # in vain (1-3 s of the slowest solved lifts of the population benchmark).
        _, lift, dist, excess, first = min(converging, key=lambda c: c[0])
        stage = finished(run, first)
        origin.update(name=lift.name, distance=round(dist, 3), used=stage.success,
                      start_violation=round(excess, 4), continued=True)
    return stage, origin


def solve(subject: Subject, task: Task, options: Options | None = None,
          progress: Progress | None = None,
          initial_guess: Solution | str | None = None, cold_fallback: bool = True,
          compare_atlas: bool = True) -> Solution:
    """Predict the lift that minimises total muscular effort.

    Args:
        subject: who lifts
        task: what is lifted, where to, how fast
        options: discretisation, constraints and solver settings
        progress: called with one line per stage and one per iteration (both
            solvers; ``options.time_limit`` stops IPOPT within an iteration,
            fatrop, which takes no limit, after its stage)
        initial_guess: a solution of a neighbouring task: the problem starts
            from its motion (resampled to this task's grid, lift time and end
            postures), and the other starts run only if that fails. None (or
            ``"atlas"``, the same; ``"library"`` is its old name): the starts of
            the module docstring, the atlas first. The solution says where it
            started in ``extra["warm_start"]``.
        cold_fallback: whether a failed start from ``initial_guess`` runs the
            cold stages (False: the failed warm result is returned, as a sweep's
            rescue wants when it tries several neighbours in turn)
        compare_atlas: whether a start from ``initial_guess`` that succeeded is
            compared with the nearest atlas lift's, the better kept (a
            neighbour's optimum can be another local optimum; a sweep case once
            ended 1.4 % above its cold solve). False: the neighbour's answer
            alone, in about half the time, as an interactive re-solve wants

    Returns:
        The :class:`Solution`; check ``solution.success``. Bad input raises
        :class:`~liftsim.errors.InputError`; a task that is infeasible before any
        solve (a held posture beyond strength, a box inside the body at an end
        posture) raises :class:`~liftsim.errors.InfeasibleError`.
    """
    _check_arguments(subject, task, options, progress, initial_guess)
    for name, flag in (("cold_fallback", cold_fallback), ("compare_atlas", compare_atlas)):
        if not isinstance(flag, bool):
            raise InputError(name, flag, "True or False")
    options = options or Options()
    t_build = _time.perf_counter()
    human = model_for(subject, task)
    dynamics = dynamics_for(human)
    q0, q1 = end_postures(subject, task, dynamics, options.contact_tolerance)
    if options.constraints.strength:
        check_static_strength(subject, task, dynamics, q0, q1)
    solution = _solve_between(subject, task, options, dynamics, q0, q1, progress,
                              initial_guess, cold_fallback, t_build, compare_atlas=compare_atlas)
    if solution.status == "infeasible" and options.lift_time_ladder:
        solution = _slower(subject, task, options, dynamics, q0, q1, progress, solution,
                           t_build)
    if solution.success and options.raise_smoothing:
        solution = _smoother(subject, task, dynamics, q0, q1, progress, solution, t_build)
    return solution


def _smoother(subject: Subject, task: Task, dynamics: Dynamics, q0: np.ndarray,
              q1: np.ndarray, progress: Progress | None, solution: Solution,
              t_build: float) -> Solution:
    """The solved lift, or the same lift with more smoothing when its joints chatter."""
    limit = solution.options.time_limit
    deadline = None if limit is None else t_build + limit

    def solve_again(raised: Options, previous: Solution) -> Solution:
        if deadline is not None:
            raised = replace(raised, time_limit=max(1e-3, deadline - _time.perf_counter()))
        if progress is not None:
            progress(f"smoothing raised: jerk weights {raised.jerk_weight:g} and "
                     f"{raised.jerk_change_weight:g}")
        # From its motion, by fatrop: with the solution itself the same problem shape
        # would go to IPOPT for its multipliers, 5-10x dearer per iteration.
        motion = StartMotion(previous.time, previous.q, previous.qd, previous.qdd,
                             previous.jerk)
        return _solve_between(subject, task, raised, dynamics, q0, q1, progress, motion,
                              False, _time.perf_counter(), compare_atlas=False,
                              diagnose_failure=False)

    return smoother.smoothed(solution, solve_again, deadline)


def _slower(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
            q0: np.ndarray, q1: np.ndarray, progress: Progress | None, infeasible: Solution,
            t_build: float) -> Solution:
    """An infeasible answer with the lift time that works, or the task solved by the ladder."""
    deadline = None if options.time_limit is None else t_build + options.time_limit

    def solve_at(slower: Task, previous: Solution | None, left: float | None) -> Solution:
        rung = options if left is None else replace(options, time_limit=left)
        if progress is not None:
            progress(f"lift-time ladder: the lift in {slower.duration:.2f} s")
        return _solve_between(subject, slower, rung, dynamics, q0, q1, progress, previous,
                              False, _time.perf_counter(), compare_atlas=False,
                              diagnose_failure=False)

    ladder = lift_time.climb(task, solve_at, deadline)
    record = {"tried": [list(r) for r in ladder.tried], "factor": ladder.factor,
              "lift_time_s": ladder.lift_time}
    # Every stage is counted as spent: the failed search's, then the ladder's.
    stages = (*infeasible.stages, *ladder.stages)
    if ladder.factor == 1.0 and ladder.solution is not None:
        solved = ladder.solution.replaced(stages=stages)
        solved.extra["warm_start"] = {"from": "lift-time ladder", "used": True, **record}
        return solved
    infeasible.extra["lift_time_ladder"] = record
    return infeasible.replaced(stages=stages,
                               message=infeasible.message + lift_time.note(ladder, task))


def _solve_between(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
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
        result = warm_stages(run, dynamics, initial_guess)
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
            # start (a sweep case ended 1.4 % above its cold solve): the better of both.
            other, found = _from_atlas(run, dynamics, 1)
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
    if result.ipopt_may_help and not run.out_of_time() and not use_atlas:
        # Only on the coarse grid (IPOPT costs 5-10 fatrop iterations per iteration);
        # on the fine grid a failed solve goes on to find the blocking rule instead.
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
        # the weight in the criterion: scaled with the lift time and its held effort
        "jerk_weight_applied": float(unpack_params(params)["jerk_weight"][0]),
        "objective": result.stats.objective,
        "effort": effort,
    }
    return solution

