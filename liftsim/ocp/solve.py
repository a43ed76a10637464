"""Predict a lift: validate the task, solve the stage-ordered OCP in stages, assemble a Solution.

Stages of a solve (each reported in ``Solution.stages``):

* from a known motion (``initial_guess``, a neighbouring task's solution):
  ``warm``, the paper's if-then rules in the mode form with the schedule read
  off the guess, started from the guess; then ``switch`` re-solves while some
  sample's enforced alternative binds and another holds (see
  :mod:`liftsim.ocp.schedule`), so the result is a local optimum of the rules
  themselves, not only of the schedule. If this fails, the cold stages run.
* from defaults (the cold stages): ``smooth``, the box in front of the knee
  everywhere and no table rule (mode form), from a minimum-jerk motion; then
  ``full``, the rules as exact disjunctions (convex weights per sample) warm
  from ``smooth``. If they fail, the ``warm`` stages run from the nearest lift
  of the built-in library (:mod:`liftsim.ocp.library`), which
  ``initial_guess="library"`` asks for first.
* from defaults on a fine grid (``options.intervals`` at least twice
  ``options.coarse_intervals``, a smoothing weight on): the cold stages on the
  coarse grid first (``coarse-smooth``, ``coarse-full``: a fifth of the cost per
  iteration at N = 50), then the ``warm`` stages on the fine grid from that
  motion. If the coarse solve or the warm stages fail, the cold stages run on
  the fine grid.

Every stage runs with ``options.solver`` (fatrop by default); if fatrop does
not converge the same stage is solved again by IPOPT (``<stage>-ipopt``)
(:mod:`liftsim.ocp.stages`). Tasks that no motion can solve are refused before
any of this (:mod:`liftsim.ocp.preflight`).
"""

from __future__ import annotations

import time as _time
from dataclasses import replace

import numpy as np

from liftsim._validation import check_instance
from liftsim.body.dynamics import Dynamics, dynamics_for
from liftsim.body.model import POINT_INDEX, load_model
from liftsim.body.posture import end_postures
from liftsim.errors import InputError
from liftsim.ocp import library
from liftsim.ocp import schedule as sched
from liftsim.ocp.assemble import assemble
from liftsim.ocp.motion import minimum_jerk
from liftsim.ocp.motion import sample as sample_motion
from liftsim.ocp.parameters import parameter_vector
from liftsim.ocp.preflight import (
    check_body_clearance,
    check_static_strength,
    parameter_values,
    points_at_rest,
)
from liftsim.ocp.rules import Structure
from liftsim.ocp.sensitivity import sensitivity
from liftsim.ocp.stages import Progress, Stage, StageRunner, WarmStart, violations
from liftsim.options import Options
from liftsim.solution import Solution
from liftsim.subject import Subject
from liftsim.task import Task, check_layout

#: Re-solves of a warm start while samples switch alternative.
MAX_SWITCH_ROUNDS = 2
#: ``initial_guess`` that asks for the nearest lift of :mod:`liftsim.ocp.library`.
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
                                          and initial_guess == LIBRARY):
        check_instance("initial_guess", initial_guess, Solution,
                       f'a liftsim.Solution, "{LIBRARY}" or None')
    check_layout(task, subject.height)


def _motion_of(guess: Solution | library.LibraryLift, n: int, duration: float
               ) -> tuple[np.ndarray, ...]:
    """Node states and jerks of a previous solution, resampled onto ``n`` intervals."""
    scale = guess.time[-1] / duration  # a guess of another lift time is stretched
    t_new = np.linspace(0.0, duration, n + 1)
    q, qd, qdd = sample_motion(guess.time, guess.q, guess.qd, guess.qdd, guess.jerk,
                               t_new * scale)
    qd, qdd = qd * scale, qdd * scale**2
    jerk = np.diff(qdd, axis=0) / np.diff(t_new)[:, None]
    return q, qd, qdd, jerk


def _structure(options: Options, task: Task, subject: Subject, form: str,
               constraints=None) -> Structure:
    return Structure(options.intervals, options.samples_between_nodes,
                     constraints or options.constraints, task.table is not None,
                     bool(task.table and task.table.open_below),
                     strength_model=subject.strength_model, criterion=options.criterion,
                     layout_form=form)


def _warm_stages(run: StageRunner, dynamics: Dynamics,
                 guess: Solution | library.LibraryLift) -> Stage:
    """Start from a neighbouring solution.

    With the guess's own decision vector and multipliers (same problem shape):
    that problem, warm, by IPOPT, which takes multipliers. Otherwise the mode
    form with the schedule read off the guess's motion, then switch rounds until
    no sample needs one.
    """
    o, t, s = run.options, run.task, run.subject
    previous = getattr(guess, "_warm_start", None)
    if previous is not None:
        problem = run.problem(dynamics, previous.structure)
        same = (previous.structure == _structure(o, t, s, previous.structure.layout_form)
                and guess.time[-1] == t.duration)
        if same and previous.w.size == problem.nw:
            return run.run("warm", problem, previous.w, previous.schedule,
                           warm=(previous.lam_g, previous.lam_x), solver="ipopt")
    problem = run.problem(dynamics, _structure(o, t, s, "modes"))
    w = problem.pack(*_motion_of(guess, o.intervals, t.duration), run.params)
    schedule = sched.from_values(sched.alternatives(problem, w, run.params))
    stage = run.run("warm", problem, w, schedule, warm=True)
    for k in range(MAX_SWITCH_ROUNDS):
        if not stage.success or run.out_of_time():
            break
        values = sched.alternatives(problem, stage.w, run.params)
        schedule, count = sched.switches(stage.schedule, values,
                                         sched.multipliers(problem, stage.lam_g))
        if count == 0:
            break
        nxt = run.run(f"switch{k + 1}", problem, stage.w, schedule, warm=True)
        if not nxt.success or nxt.stats.objective >= stage.stats.objective:
            break
        stage = nxt
    return stage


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
        initial_guess=None, cold_fallback=True, t_build=_time.perf_counter())
    run.adopt(coarse.stages, prefix="coarse-", build_time=coarse.build_time_s)
    origin = {"from": "coarse grid", "intervals": n, "used": False}
    return (coarse if coarse.success else None), origin


def _library_guess(subject: Subject, task: Task, dynamics: Dynamics, q0: np.ndarray,
                   q1: np.ndarray) -> tuple[library.LibraryLift | None, dict]:
    """The library lift nearest to the task, and what the solution records about it."""
    grip = POINT_INDEX["grip"]
    boxes = [points_at_rest(dynamics, q)[:, grip] for q in (q0, q1)]
    found = library.nearest(library.features(subject.height, subject.mass, task.load,
                                             task.duration, *boxes, task.table))
    if found is None:
        return None, {"from": LIBRARY, "name": None, "used": False}
    lift, dist = found
    return lift, {"from": LIBRARY, "name": lift.name, "distance": dist}


def _box_in_front_of_knees(run: StageRunner, dynamics: Dynamics) -> bool:
    """Whether both end postures have the box's back face in front of the knee (less tolerance)."""
    half = run.task.box_width / 2
    for q in (run.q0, run.q1):
        x = points_at_rest(dynamics, q)[0]
        knee, grip = x[POINT_INDEX["knee"]], x[POINT_INDEX["grip"]]
        if grip - half < knee + run.task.tolerance:
            return False
    return True


def cold_iteration_budget(intervals: int) -> int:
    """Iterations a cold ``full`` stage gets when the library's start comes next.

    Converging cold full stages took 54-290 iterations (N = 16-100: the paper's
    lifts, the sweep grids); the ones that took more sat in fatrop's restoration
    phase for up to 1000 (17-30 s), failed or ended in a poor local optimum
    (effort 0.87 where its neighbours had 0.53-0.66), while the library start
    then converged in 28-41 iterations (once 237).
    """
    return max(300, 4 * intervals)


def _cold_stages(run: StageRunner, dynamics: Dynamics, fallback: bool = True) -> Stage:
    """``smooth`` (box in front of the knee, no table rule) then ``full`` (disjunctions).

    ``full`` starts from the minimum-jerk motion instead when ``smooth`` cannot
    hold next to an end posture (box behind the knee) or fails. ``fallback``:
    whether a ``full`` that fatrop fails is retried with IPOPT at once; without
    it, ``full`` also gets only :func:`cold_iteration_budget` iterations, since
    the library's start comes next.
    """
    o, t, s = run.options, run.task, run.subject
    cap = None if fallback else cold_iteration_budget(o.intervals)
    _, q, qd, qdd, jerk = minimum_jerk(run.q0, run.q1, t.duration, o.intervals)
    cons = o.constraints
    if not (o.continuation and cons.continuation_needed) or (
            cons.box_knee and not _box_in_front_of_knees(run, dynamics)):
        # The smooth stage's "box in front of the knee" cannot hold next to an end
        # posture with the box behind the knee (a deep squat): the full rules directly.
        problem = run.problem(dynamics, _structure(o, t, s, "disjunction"))
        return run.run("full", problem, problem.pack(q, qd, qdd, jerk, run.params), None,
                       fallback=fallback, max_iterations=cap)
    modes = run.problem(dynamics, _structure(o, t, s, "modes"))
    smooth = run.run("smooth", modes, modes.pack(q, qd, qdd, jerk, run.params),
                     sched.in_front_of_knee(modes) if cons.box_knee else {})
    if run.out_of_time():
        return smooth if not smooth.success else run.stop(
            smooth, "time limit reached after the smooth stage: the table and knee rules "
            "are not solved yet")
    full = run.problem(dynamics, _structure(o, t, s, "disjunction"))
    if not smooth.success:
        return run.run("full", full, full.pack(q, qd, qdd, jerk, run.params), None,
                       fallback=fallback, max_iterations=cap)
    m = modes.unpack(smooth.w)
    return run.run("full", full, full.pack(m["q"], m["qd"], m["qdd"], m["jerk"], run.params),
                   None, fallback=fallback, max_iterations=cap)


def solve(subject: Subject, task: Task, options: Options | None = None,
          progress: Progress | None = None,
          initial_guess: Solution | str | None = None, cold_fallback: bool = True) -> Solution:
    """Predict the lift that minimises total muscular effort.

    Args:
        subject: who lifts
        task: what is lifted, where to, how fast
        options: discretisation, constraints and solver settings
        progress: called with one line per stage and one per iteration (both
            solvers; ``options.time_limit`` stops IPOPT within an iteration,
            fatrop, which takes no limit, after its stage)
        initial_guess: a solution of a neighbouring task, or ``"library"`` for
            the nearest lift of the built-in library (:mod:`liftsim.ocp.library`);
            when given, the problem starts from its motion (resampled to this
            task's grid and lift time) and the cold stages run only if that
            fails. Without one, a fine grid starts from the task solved on a
            coarse one (``options.coarse_intervals``), and a cold start that
            fails is retried from the library's nearest lift. The solution says
            where it started in ``extra["warm_start"]``.
        cold_fallback: whether a failed start from ``initial_guess`` runs the
            cold stages (False: the failed warm result is returned, as a sweep's
            rescue wants when it tries several neighbours in turn)

    Returns:
        The :class:`Solution`; check ``solution.success``. Bad input raises
        :class:`~liftsim.errors.InputError`; a task that is infeasible before any
        solve (a held posture beyond strength, a box inside the body at an end
        posture) raises :class:`~liftsim.errors.InfeasibleError`.
    """
    _check_arguments(subject, task, options, progress, initial_guess)
    if not isinstance(cold_fallback, bool):
        raise InputError("cold_fallback", cold_fallback, "True or False")
    options = options or Options()
    t_build = _time.perf_counter()
    human = load_model(subject.height, subject.mass)
    dynamics = dynamics_for(human)
    q0, q1 = end_postures(subject, task, dynamics, options.contact_tolerance)
    if options.constraints.strength:
        check_static_strength(subject, task, dynamics, q0, q1)
    return _solve_between(subject, task, options, dynamics, q0, q1, progress, initial_guess,
                          cold_fallback, t_build)


def _solve_between(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
                   q0: np.ndarray, q1: np.ndarray, progress: Progress | None,
                   initial_guess: Solution | str | None, cold_fallback: bool,
                   t_build: float) -> Solution:
    """:func:`solve` once the end postures are known (the coarse pass reuses them).

    ``t_build``: the ``time.perf_counter()`` at which this solve's set-up began.
    """
    values = parameter_values(subject, task, options, dynamics, q0, q1)
    check_body_clearance(options, task, dynamics, values, q0, q1)
    params = parameter_vector(values)
    run = StageRunner(subject, task, options, q0, q1, params, progress)
    build_time = _time.perf_counter() - t_build

    result = None
    guess, origin = initial_guess, None
    if isinstance(initial_guess, str):
        guess, origin = _library_guess(subject, task, dynamics, q0, q1)
    elif initial_guess is not None:
        origin = {"from": "solution", "name": initial_guess.name}
    else:
        guess, origin = _coarse_guess(subject, task, options, dynamics, run)
    if guess is not None:
        result = _warm_stages(run, dynamics, guess)
        origin["used"] = result.success
    caller_guess = initial_guess is not None
    # Some stage always runs, even past the time limit (its answer is reported as stopped).
    if result is None or (not result.success and (cold_fallback or not caller_guess)
                          and not run.out_of_time()):
        # Without a guess of the caller's, a full stage that fatrop fails tries the
        # library before IPOPT: on the lifts measured (10-15 kg onto a 1.0 m table,
        # N = 16 and 30) IPOPT from the cold start ended infeasible after 250-530
        # iterations every time, where the library start converged in 28-41.
        library_next = not caller_guess
        result = _cold_stages(run, dynamics, fallback=not library_next)
        if not result.success and library_next and not run.out_of_time():
            # A cold start can stall in the disjunctions (a table at chest height, say)
            # where a solved neighbour's order of contacts leads straight to a solution.
            guess, origin = _library_guess(subject, task, dynamics, q0, q1)
            origin["after"] = "cold start failed"
            if guess is not None:
                retry = _warm_stages(run, dynamics, guess)
                origin["used"] = retry.success
                if retry.success:
                    result = retry
        if result.ipopt_may_help and not run.out_of_time():
            result = run.ipopt_retry(result)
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
        "objective": result.stats.objective,
        "effort": effort,
    }
    return solution

