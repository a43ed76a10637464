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
  Then the lift-time ladder (:mod:`~liftsim.ocp.strategy.lift_time`): the same
  lift slower, 1.5 down to 1.0 times its lift time, which says how long it
  must take, or solves it.
* a solved lift whose joints chatter is solved again from its own motion with
  larger jerk weights (:mod:`~liftsim.ocp.strategy.smoother`).

The search for one task's answer is :mod:`~liftsim.ocp.strategy.search`.

The stages live in :mod:`~liftsim.ocp.strategy.warm` (from a known motion),
:mod:`~liftsim.ocp.strategy.cold` (from a minimum-jerk motion) and
:mod:`~liftsim.ocp.strategy.diagnosis`. Each warm stage has an iteration budget
(:func:`~liftsim.ocp.strategy.warm.warm_iteration_budget`), each cold one
:func:`~liftsim.ocp.strategy.cold.cold_iteration_budget`; the solve checks
``options.time_limit`` after every stage, and with a limit the search for a
solution leaves :data:`~liftsim.ocp.strategy.search.DIAGNOSIS_SHARE` of it to the diagnosis.

Every stage runs with ``options.solver`` (fatrop by default); without atlas
starts (``options.atlas_starts`` 0), a coarse-grid stage fatrop fails is solved
again by IPOPT (``<stage>-ipopt``) (:mod:`liftsim.ocp.strategy.stages`). Tasks
that no motion can solve are refused before any of this
(:mod:`liftsim.ocp.formulation.preflight`).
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
from liftsim.ocp.formulation.preflight import check_static_strength
from liftsim.ocp.strategy import lift_time, smoother
from liftsim.ocp.strategy.search import ATLAS, LIBRARY, solve_between
from liftsim.ocp.strategy.stages import Progress
from liftsim.ocp.strategy.warm import StartMotion
from liftsim.options import Options
from liftsim.solution import Solution
from liftsim.subject import Subject
from liftsim.task import Task, check_layout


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
            compared with the answer from the atlas's starts (as without a
            guess: the first of them that solves; the first start alone when
            ``options.atlas_starts`` is 0), the better kept (a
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
    solution = solve_between(subject, task, options, dynamics, q0, q1, progress,
                              initial_guess, cold_fallback, t_build, compare_atlas=compare_atlas)
    # The ladder and the smoother share the solve's time limit.
    deadline = None if options.time_limit is None else t_build + options.time_limit
    if solution.status == "infeasible" and options.lift_time_ladder:
        solution = _slower(subject, task, options, dynamics, q0, q1, progress, solution,
                           deadline)
    if solution.success and options.raise_smoothing:
        solution = _smoother(subject, task, dynamics, q0, q1, progress, solution, deadline)
    return solution


def _again(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
           q0: np.ndarray, q1: np.ndarray, progress: Progress | None,
           guess: Solution | StartMotion | None, time_limit: float | None) -> Solution:
    """``task`` solved once more from ``guess`` alone (None: from defaults), undiagnosed.

    What the ladder and the smoother ask of the search: no other start after
    ``guess``, no comparison with the atlas, no diagnosis when it fails, within
    ``time_limit`` [s] (None: ``options.time_limit``). The answer's options
    carry ``options.time_limit``, the user's, not the time that was left.
    """
    limited = options if time_limit is None else replace(options, time_limit=time_limit)
    solution = solve_between(subject, task, limited, dynamics, q0, q1, progress, guess, False,
                             _time.perf_counter(), compare_atlas=False,
                             diagnose_failure=False)
    if solution.options.time_limit == options.time_limit:
        return solution
    return solution.replaced(options=replace(solution.options, time_limit=options.time_limit))


def _smoother(subject: Subject, task: Task, dynamics: Dynamics, q0: np.ndarray,
              q1: np.ndarray, progress: Progress | None, solution: Solution,
              deadline: float | None) -> Solution:
    """The solved lift, or the same lift with more smoothing when its joints chatter."""

    def solve_again(raised: Options, previous: Solution) -> Solution:
        if progress is not None:
            progress(f"smoothing raised: jerk weights {raised.jerk_weight:g} and "
                     f"{raised.jerk_change_weight:g}")
        # From its motion, by fatrop: with the solution itself the same problem shape
        # would go to IPOPT for its multipliers, 5-10x dearer per iteration.
        motion = StartMotion(previous.time, previous.q, previous.qd, previous.qdd,
                             previous.jerk)
        left = None if deadline is None else max(1e-3, deadline - _time.perf_counter())
        return _again(subject, task, raised, dynamics, q0, q1, progress, motion, left)

    return smoother.smoothed(solution, solve_again, deadline)


def _slower(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
            q0: np.ndarray, q1: np.ndarray, progress: Progress | None, infeasible: Solution,
            deadline: float | None) -> Solution:
    """An infeasible answer with the lift time that works, or the task solved by the ladder."""

    def solve_at(slower: Task, previous: Solution | None, left: float | None) -> Solution:
        if progress is not None:
            progress(f"lift-time ladder: the lift in {slower.duration:.2f} s")
        return _again(subject, slower, options, dynamics, q0, q1, progress, previous, left)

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
