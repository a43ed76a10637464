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

Each warm stage has an iteration budget (:func:`warm_iteration_budget`), each
cold one :func:`cold_iteration_budget`; the solve checks ``options.time_limit``
after every stage.

Every stage runs with ``options.solver`` (fatrop by default); on the coarse
grid a stage fatrop fails is solved again by IPOPT (``<stage>-ipopt``)
(:mod:`liftsim.ocp.strategy.stages`). Tasks that no motion can solve are refused before
any of this (:mod:`liftsim.ocp.formulation.preflight`).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, replace

import numpy as np

from liftsim._validation import check_instance
from liftsim.body.dynamics import Dynamics, dynamics_for
from liftsim.body.model import POINT_INDEX, model_for
from liftsim.body.posture import end_postures
from liftsim.errors import InputError
from liftsim.ocp.formulation import schedule as sched
from liftsim.ocp.formulation.motion import minimum_jerk
from liftsim.ocp.formulation.multipliers import sensitivity
from liftsim.ocp.formulation.parameters import parameter_vector, unpack_params
from liftsim.ocp.formulation.preflight import (
    check_body_clearance,
    check_static_strength,
    parameter_values,
    points_at_rest,
)
from liftsim.ocp.formulation.rules import Structure
from liftsim.ocp.strategy import atlas, starts
from liftsim.ocp.strategy.assemble import assemble
from liftsim.ocp.strategy.stages import Progress, SolvedStage, StageRunner, WarmStart, violations
from liftsim.ocp.strategy.waypoints import check_exit, through
from liftsim.options import Options
from liftsim.solution import Solution
from liftsim.subject import Subject
from liftsim.task import Task, check_layout

#: Re-solves of a warm start while samples switch alternative.
MAX_SWITCH_ROUNDS = 2
#: A switch round that lowers the objective by less than this share ends the rounds.
SWITCH_GAIN = 2e-3
#: Iterations of the last resort, IPOPT on the stage fatrop failed: 60-85 ms each,
#: and the runs that failed went on to "infeasible" after 250-990.
IPOPT_BUDGET = 150
#: How many more budgets a warm stage that is still converging may take (:func:`_continued`).
MORE_BUDGETS = 2
#: Families of rules that can make a task infeasible, each left out in turn to
#: find the one that blocks it (:func:`_diagnose`).
BLOCKING_FAMILIES: tuple[tuple[str, ...], ...] = (
    ("balance.stability",), ("kinetic.strength",), ("layout.box_table",),
    ("layout.box_knee",),
    ("layout.box_head", "layout.box_trunk", "layout.box_thigh", "layout.box_shin"),
    ("other.cg_behind", "other.cg_above"),
)
#: Share of ``options.time_limit`` kept for the diagnosis. Across the population
#: benchmark (10 s limit, 200 draws) every solved lift was solved within 4.4 s of
#: its solve call, while 6 of the 18 that stopped at the limit had found the
#: blocking rule (balance) and were cut while trying the whole task from there.
DIAGNOSIS_SHARE = 0.4
#: Below this reserve [s] the search keeps the whole time limit: a diagnosis
#: stage from an atlas lift takes 0.3-1 s, and one restoration as much again.
MIN_DIAGNOSIS_TIME = 1.0
#: Single families tried before a failed solve gives up naming the blocking rule;
#: then balance and the body outline together (:data:`JOINT_FAMILY`).
DIAGNOSIS_TRIES = 2
#: Balance and the body outline left out together: a box that must pass close in
#: front of the legs can need both (a 7.7 kg box from under a 1.28 m table in
#: 1.7 s solved without both and with either, never with both on).
JOINT_FAMILY = ("balance.stability", "layout.box_head", "layout.box_trunk",
                "layout.box_thigh", "layout.box_shin")
#: What a row's violation is measured in, by group.
UNITS = {"balance.stability": "moment about the foot's edge / (m g H)",
         "kinetic.strength": "moment / strength - 1",
         "layout.box_table": "m", "layout.box_knee": "m", "layout.box_head": "m",
         "layout.box_trunk": "m", "layout.box_thigh": "m", "layout.box_shin": "m",
         "other.cg_behind": "m", "other.cg_above": "m"}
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


@dataclass(frozen=True)
class _Motion:
    """A start motion of the solve's own (node times, states and interval jerks)."""

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray


def _structure(options: Options, task: Task, subject: Subject, form: str,
               constraints=None) -> Structure:
    return Structure(options.intervals, options.samples_between_nodes,
                     constraints or options.constraints, task.table is not None,
                     bool(task.table and task.table.open_below),
                     strength_model=subject.strength_model, criterion=options.criterion,
                     layout_form=form)


def warm_iteration_budget(intervals: int) -> int:
    """Iterations a warm stage gets (from a neighbour's or an atlas lift's motion).

    Warm stages that converged took 12-80 iterations (atlas starts across the
    population benchmark, N = 15-100); the ones that ran longer sat in fatrop's
    restoration phase and failed after up to 1000 (15 s), where the next
    candidate start converged. So a stage that has not converged by this budget
    gives way to the next start.
    """
    return max(120, 2 * intervals)


def _warm_stages(run: StageRunner, dynamics: Dynamics,
                 guess: Solution | atlas.AtlasLift | _Motion, relax: tuple[str, ...] = (),
                 name: str = "warm") -> SolvedStage:
    """Start from a known motion (a neighbouring solution, an atlas lift).

    With the guess's own decision vector and multipliers (same problem shape):
    that problem, warm, by IPOPT, which takes multipliers. Otherwise the mode
    form with the schedule read off the guess's motion (stretched to this lift
    time and bent to this task's end postures), then switch rounds until no
    sample needs one. Every stage has :func:`warm_iteration_budget`; a fatrop
    failure is left to the caller, who has other starts to try first. ``relax``:
    constraint groups left out (:meth:`StageRunner.run`), with no switch rounds.
    ``name``: the first stage's name in the statistics, without ``relax``.
    """
    o, t, s = run.options, run.task, run.subject
    budget = warm_iteration_budget(o.intervals)
    previous = getattr(guess, "_warm_start", None)
    if previous is not None:
        problem = run.problem(dynamics, previous.structure)
        same = (previous.structure == _structure(o, t, s, previous.structure.layout_form)
                and guess.time[-1] == t.duration)
        if same and previous.w.size == problem.nw:
            return run.run("warm", problem, previous.w, previous.schedule,
                           warm=(previous.lam_g, previous.lam_x), solver="ipopt",
                           fallback=False, max_iterations=budget)
    problem = run.problem(dynamics, _structure(o, t, s, "modes"))
    w = problem.pack(*starts.motion_of(guess, run), run.params)
    schedule = sched.from_values(sched.alternatives(problem, w, run.params))
    name = name if not relax else "without-" + "+".join(relax)
    stage = run.run(name, problem, w, schedule, warm=True, fallback=False,
                    max_iterations=budget, relax=relax)
    stage = _continued(run, stage, budget, relax)
    for k in range(0 if relax else MAX_SWITCH_ROUNDS):
        if not stage.success or run.out_of_time():
            break
        values = sched.alternatives(problem, stage.w, run.params)
        schedule, count = sched.switches(stage.schedule, values,
                                         sched.multipliers(problem, stage.lam_g))
        if count == 0:
            break
        nxt = run.run(f"switch{k + 1}", problem, stage.w, schedule, warm=True,
                      fallback=False, max_iterations=budget)
        if not nxt.success or nxt.stats.objective >= stage.stats.objective:
            break
        gain = 1.0 - nxt.stats.objective / stage.stats.objective
        stage = nxt
        if gain < SWITCH_GAIN:
            break
    return stage


def _continued(run: StageRunner, stage: SolvedStage, budget: int,
               relax: tuple[str, ...]) -> SolvedStage:
    """A warm stage that ran out of budget while still closing in, continued where it stopped.

    Across the population benchmark, most warm stages that hit the budget were
    stuck (fatrop's line search failed, or it sat in restoration) and the next
    start did better. But some ended with fatrop's plain iteration-limit flag and
    their violation 2-40x smaller than at their start, and converged within one
    or two more budgets (d005: 0.28 -> 0.0072 -> 1.2e-5 -> solved at 275
    iterations; d038: 0.064 -> 0.035 -> solved at 220), where no other start
    solved the task. Each further budget needs the violation to have fallen in
    the last one.
    """
    before = stage.violation(run.params, stage.start[0])
    for _ in range(MORE_BUDGETS):
        after = stage.violation(run.params)
        if not stage.still_converging or after >= before or run.out_of_time():
            break
        stage = run.run(f"{stage.stats.name}-more", stage.problem, stage.w, stage.schedule,
                        warm=True, fallback=False, max_iterations=budget, relax=relax)
        before = after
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
        initial_guess=None, cold_fallback=True, t_build=_time.perf_counter(), use_atlas=False)
    run.adopt(coarse.stages, prefix="coarse-", build_time=coarse.build_time_s)
    origin = {"from": "coarse grid", "intervals": n, "used": False}
    return (coarse if coarse.success else None), origin


def _from_atlas(run: StageRunner, dynamics: Dynamics, count: int
                ) -> tuple[SolvedStage | None, dict]:
    """The warm stages from the best ``count`` atlas starts in turn, until one succeeds.

    The starts are the :data:`~liftsim.ocp.strategy.starts.SCREENED_STARTS`
    nearest atlas lifts, ranked by :func:`liftsim.ocp.strategy.starts.ranked`.

    Returns:
        The last stage run (None if the atlas has no comparable lift) and what
        the solution records about the start.
    """
    s, t = run.subject, run.task
    origin: dict = {"from": ATLAS, "name": None, "used": False, "tried": []}
    stage = None
    if count == 0:
        return stage, origin
    candidates = starts.nearest_lifts(s, t, dynamics, run.q0, run.q1,
                                      max(count, starts.SCREENED_STARTS))
    problem = run.problem(dynamics, _structure(run.options, t, s, "modes"))
    for lift, dist, excess in starts.ranked(run, problem, candidates)[:count]:
        if run.out_of_time():
            break
        stage = _warm_stages(run, dynamics, lift)
        origin["tried"].append(lift.name)
        origin.update(name=lift.name, distance=round(dist, 3), used=stage.success,
                      start_violation=round(excess, 4))
        if stage.success:
            break
    return stage, origin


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
    """Iterations a cold stage gets when other starts come next.

    Converging cold full stages took 54-290 iterations (N = 16-100: the paper's
    lifts, the sweep grids); the ones that took more sat in fatrop's restoration
    phase for up to 1000 (17-30 s), failed or ended in a poor local optimum
    (effort 0.87 where its neighbours had 0.53-0.66), while a solved
    neighbour's start then converged in 28-41 iterations (once 237).
    """
    return max(300, 4 * intervals)


def _cold_stages(run: StageRunner, dynamics: Dynamics, fallback: bool = True) -> SolvedStage:
    """``smooth`` (box in front of the knee, no table rule) then ``full`` (disjunctions).

    ``full`` starts from the minimum-jerk motion instead when ``smooth`` cannot
    hold next to an end posture (box behind the knee) or fails. ``fallback``:
    whether a ``full`` that fatrop fails is retried with IPOPT at once; without
    it, both stages get only :func:`cold_iteration_budget` iterations, since
    other starts come next.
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
                     sched.in_front_of_knee(modes) if cons.box_knee else {},
                     fallback=fallback, max_iterations=cap)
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
    return _solve_between(subject, task, options, dynamics, q0, q1, progress, initial_guess,
                          cold_fallback, t_build, compare_atlas=compare_atlas)


def _solve_between(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
                   q0: np.ndarray, q1: np.ndarray, progress: Progress | None,
                   initial_guess: Solution | str | None, cold_fallback: bool,
                   t_build: float, use_atlas: bool = True, compare_atlas: bool = True
                   ) -> Solution:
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
        via = _Motion(*through(q0, way_out[0], q1, task.duration, options.intervals))
    build_time = _time.perf_counter() - t_build

    search_end = None
    if use_atlas and run.deadline is not None:
        reserve = DIAGNOSIS_SHARE * options.time_limit
        search_end = run.deadline - reserve if reserve >= MIN_DIAGNOSIS_TIME else None
    with run.until(search_end):
        result, origin, final = _search(run, dynamics, initial_guess, via, cold_fallback,
                                        use_atlas, compare_atlas)
    if final or result.success or not use_atlas:
        return _solution(run, result, dynamics, origin, build_time)
    if not run.out_of_time():
        result, found = _diagnose(run, dynamics, result, via)
        if found is not None:
            result, origin = _adopt(None, origin, result, found)
    if not result.success and run.out_of_time() and result.stats.name not in (
            "time-limit", "diagnosis", "unsolved"):
        result = run.stop(result, "time limit reached: no start solved the task in time, and "
                                  "the rule that blocks it was not found")
    return _solution(run, result, dynamics, origin, build_time)


def _search(run: StageRunner, dynamics: Dynamics, initial_guess: Solution | str | None,
            via: _Motion | None, cold_fallback: bool, use_atlas: bool, compare_atlas: bool
            ) -> tuple[SolvedStage, dict | None, bool]:
    """The starts of the module docstring in turn, until one solves the task.

    Returns:
        The answer (a failed stage if none solved), what the solution records
        about its start, and whether it is final (a failed ``initial_guess``
        without ``cold_fallback``: no other start is wanted).
    """
    subject, task, options = run.subject, run.task, run.options
    result, origin = None, None
    if isinstance(initial_guess, Solution):
        origin = {"from": "solution", "name": initial_guess.name}
        result = _warm_stages(run, dynamics, initial_guess)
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
        stage = _warm_stages(run, dynamics, via)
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
            stage = _warm_stages(run, dynamics, guess)
            found["used"] = stage.success
            if by_way_out:
                result, origin = _lower(result, {**origin, "after": found}, stage, found)
            else:
                result, origin = _adopt(result, origin, stage, found)
    if result is None or (not result.success and not run.out_of_time() and not coarse_ran):
        # The cold stages on the fine grid only when no coarse pass ran: where the
        # cold stages failed on 15 intervals they failed on 50 too, 5x dearer.
        cold = _cold_stages(run, dynamics, fallback=False)
        if result is None or cold.success or cold.solver == "fatrop":
            result = cold
    if result.ipopt_may_help and not run.out_of_time() and not use_atlas:
        # Only on the coarse grid (IPOPT costs 5-10 fatrop iterations per iteration);
        # on the fine grid a failed solve goes on to find the blocking rule instead.
        result = run.ipopt_retry(result, IPOPT_BUDGET)
    return result, origin, False


def _suspects(run: StageRunner, failed: SolvedStage) -> list[tuple[str, ...]]:
    """Families of rules that may block a task, in the order they are tried.

    Balance and strength first: a motion without them is still one a person
    could make with a step or more strength, so it says what to change (a T =
    1.5 s paper lift solves without the balance rule and also, through the
    table top, without the table rule). Then the others, the most violated at
    the failed answer first.
    """
    cons = run.options.constraints
    on = [family for family in BLOCKING_FAMILIES
          if any(getattr(cons, g.split(".", 1)[1]) for g in family)]
    worst = violations(failed, run.params)
    first = [f for f in on if f in BLOCKING_FAMILIES[:2]]
    rest = sorted((f for f in on if f not in first),
                  key=lambda family: -max(worst.get(g, 0.0) for g in family))
    joint = [JOINT_FAMILY] if cons.stability and cons.box_thigh else []
    return (first + rest)[:DIAGNOSIS_TRIES] + joint


def _diagnose(run: StageRunner, dynamics: Dynamics, failed: SolvedStage,
              via: _Motion | None = None) -> tuple[SolvedStage, dict | None]:
    """Which rule blocks a task no start could solve: the answer without it, marked infeasible.

    Each suspect family of rules (:func:`_suspects`) is left out in
    turn, from the best ranked atlas start (else the motion through the way out from
    under the table, ``via``). The first that lets the lift solve is the
    answer: the returned stage holds that motion, with the task's full bounds,
    so the solution's violations (and ``blocking``) show which rule it breaks
    and by how much, unless the whole task then solves from that motion
    (:func:`_restored`). If none does, the failed stage is returned with a
    message that names the families tried (an ``unsolved`` entry in the
    statistics); as it was when the time ran out first. The second value is
    the start record of a restored solution, else None.
    """
    candidates = starts.nearest_lifts(run.subject, run.task, dynamics, run.q0, run.q1,
                                      starts.SCREENED_STARTS)
    if via is None and not candidates:
        return failed, None
    # The best ranked start, as the search's first: the nearest by distance failed
    # without balance on lifts that then solved from the ranked one (d116).
    problem = run.problem(dynamics, _structure(run.options, run.task, run.subject, "modes"))
    best = starts.ranked(run, problem, candidates)
    lift = best[0][0] if best else via
    tried = []
    for family in _suspects(run, failed):
        if run.out_of_time():
            return failed, None
        tried.append(" and ".join(family))
        stage = _warm_stages(run, dynamics, lift, relax=family)
        if not stage.success:
            continue
        lbg, ubg = stage.problem.bounds(run.subject, stage.schedule)
        full = replace(stage, lbg=lbg, ubg=ubg)
        broken = {g: v for g, v in violations(full, run.params).items() if g in family}
        rule = max(broken, key=broken.get)
        if broken[rule] <= 1e-6:
            # Solved with every rule met after all: a start the cascade lacked.
            return full, None
        restored = _restored(run, dynamics, stage)
        if restored is not None:
            return restored, {"from": f"the lift without {' and '.join(family)}",
                              "used": True}
        message = (f"infeasible: without {' and '.join(family)} the lift solves, and it "
                   f"then breaks {rule} by {broken[rule]:.3g} ({UNITS.get(rule, '-')}); "
                   "no motion found keeps every rule")
        stats = replace(stage.stats, name="diagnosis", status="infeasible",
                        return_status=message, iterations=0, solve_time_s=0.0,
                        build_time_s=0.0)
        run.stats.append(stats)
        return replace(full, stats=stats), None
    if not tried:
        return failed, None
    return run.give_up(failed, "no start solved the task, nor did it solve without "
                               + "; nor without ".join(tried) + ". The last stage ended: "
                               + failed.stats.return_status), None


def _restored(run: StageRunner, dynamics: Dynamics, relaxed: SolvedStage) -> SolvedStage | None:
    """The whole task solved warm from the answer of a stage that left rules out, or None.

    That answer often breaks the left-out rule only slightly (the paper lift from
    the coarse grid: balance by 0.003, where the atlas start solves it), and it is
    a nearer start than any the cascade had: a task is called infeasible only
    after the whole task failed from there too.
    """
    if run.out_of_time():
        return None
    nodes = relaxed.problem.unpack(relaxed.w)
    time = np.linspace(0.0, run.task.duration, relaxed.problem.n + 1)
    motion = _Motion(time, nodes["q"], nodes["qd"], nodes["qdd"], nodes["jerk"])
    stage = _warm_stages(run, dynamics, motion, name="restored")
    return stage if stage.success else None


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

