"""Warm stages: the task solved from a known motion (a neighbour's solution, an atlas lift).

The motion is stretched to the lift time and bent to the task's end postures
(:func:`liftsim.ocp.strategy.starts.motion_of`); the paper's if-then rules run
in the mode form with the schedule read off it, then switch rounds re-solve
while some sample's enforced alternative binds and another holds (see
:mod:`liftsim.ocp.formulation.schedule`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from liftsim.body.dynamics import Dynamics
from liftsim.ocp.formulation import schedule as sched
from liftsim.ocp.formulation.problem import StageProblem
from liftsim.ocp.formulation.rules import Structure
from liftsim.ocp.strategy import atlas, starts
from liftsim.ocp.strategy.stages import SolvedStage, StageRunner
from liftsim.options import Constraints, Options
from liftsim.solution import Solution
from liftsim.subject import Subject
from liftsim.task import Task

#: Re-solves of a warm start while samples switch alternative.
MAX_SWITCH_ROUNDS = 2
#: A switch round that lowers the objective by less than this share ends the rounds.
SWITCH_GAIN = 2e-3
#: How many more budgets a warm stage that is still converging may take (:func:`_continued`);
#: the atlas starts give them only once every start has had its first (:func:`finished`).
MORE_BUDGETS = 2


@dataclass(frozen=True)
class StartMotion:
    """A start motion of the solve's own (node times, states and interval jerks)."""

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray


def structure_for(options: Options, task: Task, subject: Subject, form: str,
                  constraints: Constraints | None = None) -> Structure:
    """The problem shape of a task under ``options`` with the layout rules in ``form``.

    Args:
        options: grid, constraints and criterion
        task: the lift (whether there is a table, open below)
        subject: who lifts (the strength model)
        form: ``"modes"`` (the if-then rules by a schedule) or ``"disjunction"``
        constraints: instead of ``options.constraints``
    """
    return Structure(options.intervals, options.samples_between_nodes,
                     constraints or options.constraints, task.table is not None,
                     bool(task.table and task.table.open_below),
                     strength_model=subject.strength_model, criterion=options.criterion,
                     layout_form=form, box_path=options.box_path_weight > 0)


def warm_iteration_budget(intervals: int) -> int:
    """Iterations a warm stage gets (from a neighbour's or an atlas lift's motion).

    Warm stages that converged took 12-80 iterations (atlas starts across the
    population benchmark, N = 15-100); the ones that ran longer sat in fatrop's
    restoration phase and failed after up to 1000 (15 s), where the next
    candidate start converged. So a stage that has not converged by this budget
    gives way to the next start.
    """
    return max(120, 2 * intervals)


def warm_stages(run: StageRunner, dynamics: Dynamics,
                 guess: Solution | atlas.AtlasLift | StartMotion, relax: tuple[str, ...] = (),
                 name: str = "warm", more: int | None = None, acceptable: bool = False
                 ) -> SolvedStage:
    """Start from a known motion (a neighbouring solution, an atlas lift).

    With the guess's own decision vector and multipliers (same problem shape):
    that problem, warm, by IPOPT, which takes multipliers. Otherwise the mode
    form with the schedule read off the guess's motion (stretched to this lift
    time and bent to this task's end postures), then switch rounds until no
    sample needs one. Every stage has :func:`warm_iteration_budget`; a fatrop
    failure is left to the caller, who has other starts to try first. ``relax``:
    constraint groups left out (:meth:`StageRunner.run`), with no switch rounds.
    ``name``: the first stage's name in the statistics, without ``relax``.
    ``more``: how many more budgets a stage still converging may take
    (default :data:`MORE_BUDGETS`; 0: none, :func:`finished` can give them later).
    ``acceptable``: the guess is a motion this solve has found (a re-solve with
    more smoothing, a rule restored), so its stages may stop at fatrop's
    acceptable tolerance (:meth:`StageRunner.run`); an atlas lift, a neighbour's
    solution or a hand-made path may not.
    """
    o, t, s = run.options, run.task, run.subject
    budget = warm_iteration_budget(o.intervals)
    previous = getattr(guess, "_warm_start", None)
    if previous is not None:
        problem = run.problem(dynamics, previous.structure)
        same = (previous.structure == structure_for(o, t, s, previous.structure.layout_form)
                and guess.time[-1] == t.duration)
        if same and previous.w.size == problem.nw:
            return run.run("warm", problem, previous.w, previous.schedule,
                           warm=(previous.lam_g, previous.lam_x), solver="ipopt",
                           fallback=False, max_iterations=budget)
    problem, w, schedule = first_stage(run, dynamics, guess)
    name = name if not relax else "without-" + "+".join(relax)
    stage = run.run(name, problem, w, schedule, warm=True, fallback=False,
                    max_iterations=budget, relax=relax, acceptable=acceptable)
    return finished(run, stage, relax, more, acceptable)


def first_stage(run: StageRunner, dynamics: Dynamics,
                guess: Solution | atlas.AtlasLift | StartMotion
                ) -> tuple[StageProblem, np.ndarray, dict]:
    """The first warm stage of a known motion: the mode form, the start and its schedule.

    The motion is stretched to this lift time and bent to this task's end
    postures; the schedule is read off it.
    """
    problem = run.problem(dynamics, structure_for(run.options, run.task, run.subject, "modes"))
    w = problem.pack(*starts.motion_of(guess, run), run.params)
    return problem, w, sched.from_values(sched.alternatives(problem, w, run.params))


def finished(run: StageRunner, stage: SolvedStage, relax: tuple[str, ...] = (),
             more: int | None = None, acceptable: bool = False) -> SolvedStage:
    """A first warm stage taken to its end: more budgets while it converges, then switch rounds.

    Args:
        run: the solve's stage runner
        stage: the first warm stage (the mode form), as :func:`warm_stages` ran it
        relax: the constraint groups it left out (then no switch rounds)
        more: how many more budgets it may take while still converging (default
            :data:`MORE_BUDGETS`)
        acceptable: its further stages may stop at fatrop's acceptable tolerance,
            as :func:`warm_stages` says
    """
    problem, budget = stage.problem, warm_iteration_budget(run.options.intervals)
    stage = _continued(run, stage, budget, relax, MORE_BUDGETS if more is None else more,
                       acceptable)
    for k in range(0 if relax else MAX_SWITCH_ROUNDS):
        if not stage.success or run.out_of_time():
            break
        values = sched.alternatives(problem, stage.w, run.params)
        schedule, count = sched.switches(stage.schedule, values,
                                         sched.multipliers(problem, stage.lam_g))
        if count == 0:
            break
        nxt = run.run(f"switch{k + 1}", problem, stage.w, schedule, warm=True,
                      fallback=False, max_iterations=budget, acceptable=acceptable)
        if not nxt.success or nxt.stats.objective >= stage.stats.objective:
            break
        gain = 1.0 - nxt.stats.objective / stage.stats.objective
        stage = nxt
        if gain < SWITCH_GAIN:
            break
    return stage


def _continued(run: StageRunner, stage: SolvedStage, budget: int,
               relax: tuple[str, ...], more: int, acceptable: bool) -> SolvedStage:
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
    for _ in range(more):
        after = stage.violation(run.params)
        if not stage.still_converging or after >= before or run.out_of_time():
            break
        stage = run.run(f"{stage.stats.name}-more", stage.problem, stage.w, stage.schedule,
                        warm=True, fallback=False, max_iterations=budget, relax=relax,
                        acceptable=acceptable)
        before = after
    return stage
