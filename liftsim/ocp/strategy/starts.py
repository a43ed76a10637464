"""The atlas starts of a solve: the nearest solved lifts, their motions on this task, ranked.

A solve without a caller's guess starts from atlas lifts
(:mod:`liftsim.ocp.strategy.atlas`). The nearest by their task's features is
often not the start that converges: its motion, stretched to the new lift time
and bent to the new end postures, can pass through the table or the body. So
the :data:`SCREENED_STARTS` nearest are screened. Each one's start is evaluated
once (a few milliseconds), and they are tried in the order of distance +
:data:`START_VIOLATION_WEIGHT` x the start's largest violation (:func:`ranked`).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from liftsim.body.dynamics import Dynamics
from liftsim.body.model import POINT_INDEX
from liftsim.ocp.formulation import schedule as sched
from liftsim.ocp.formulation.preflight import points_at_rest
from liftsim.ocp.formulation.problem import StageProblem
from liftsim.ocp.strategy import atlas
from liftsim.ocp.strategy.stages import StageRunner, largest_violation
from liftsim.subject import Subject
from liftsim.task import Task

#: Atlas lifts nearest by their task's features that are screened as starts;
#: the ``Options.atlas_starts`` best of them are tried.
SCREENED_STARTS = 8
#: Weight of a start's largest violation [m, or the rule's own unit] against
#: its distance in the atlas's features [-]: 1 cm of a body or table rule broken
#: counts as much as one unit of distance. Chosen on 42 population lifts (22 that
#: stopped at the time limit, 20 solved), each of their 8 nearest atlas lifts
#: solved alone as a start: by distance alone, 23 solved within four starts,
#: after 392 iterations on average, and 11 ended more than 1 % above the best
#: optimum of the 8 (once 110 %); with this weight 24, 302 and 7 (at most 18 %).
#: Moments above strength are left out: a heavy lift breaks them from every
#: start, and they told the starts that converge from those that do not apart
#: no better than the distance. Across the whole benchmark (session 16,
#: ``benchmarks/bench_optima.py``) the first start that solves was more than 5 %
#: above the best of the 8 on 37 of 144 lifts with the atlas then shipped; no
#: ranking tried did much better (the start's effort + 100 x violation: 31),
#: while polishing the atlas brought it to 12.
START_VIOLATION_WEIGHT = 100.0


class Motion(Protocol):
    """A known motion: node times [s], states and interval jerks, as a solution holds them."""

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray


def motion_of(guess: Motion, run: StageRunner) -> tuple[np.ndarray, ...]:
    """Node states and jerks of a known motion on this task's grid, lift time and end postures."""
    return atlas.start_motion(guess.time, guess.q, guess.qd, guess.qdd, guess.jerk, run.q0,
                              run.q1, run.task.duration, run.options.intervals)


def nearest_lifts(subject: Subject, task: Task, dynamics: Dynamics, q0: np.ndarray,
                  q1: np.ndarray, count: int) -> list[tuple[atlas.AtlasLift, float]]:
    """The ``count`` atlas lifts nearest to the task, nearest first, with their distances.

    Args:
        subject: who lifts
        task: the lift
        dynamics: the subject's dynamics
        q0: start posture [rad]
        q1: end posture [rad]
        count: how many
    """
    grip = POINT_INDEX["grip"]
    boxes = [points_at_rest(dynamics, q)[:, grip] for q in (q0, q1)]
    weakest = min(subject.strength_multiplier.as_array())
    found = atlas.features(subject.height, subject.mass, task, *boxes, weakest=weakest)
    return atlas.nearest(found, atlas.table_kind(task.table), count)


def best_starts(run: StageRunner, dynamics: Dynamics, problem: StageProblem,
                count: int = SCREENED_STARTS) -> list[tuple[atlas.AtlasLift, float, float]]:
    """The ``count`` atlas lifts nearest to the run's task as starts, best first.

    :func:`nearest_lifts`, then :func:`ranked`: (lift, distance, violation) triples.
    """
    return ranked(run, problem, nearest_lifts(run.subject, run.task, dynamics, run.q0,
                                              run.q1, count))


def start_violation(run: StageRunner, problem: StageProblem, bounds: tuple[np.ndarray, ...],
                    lift: Motion) -> float:
    """The largest violation of the start from ``lift`` of every rule but strength.

    Args:
        run: the solve's stage runner (task, end postures, parameters)
        problem: the task's problem in the mode form
        bounds: ``(lbx, ubx, lbg, ubg)``: the variable bounds, and the rows'
            bounds without a mode schedule (the if-then rules' rows free), with
            strength's rows free too
        lift: the known motion

    Returns:
        The violation, in its rule's unit (m for the layout). The start is put
        within the variable bounds first, as a solve does. An if-then rule is
        violated by as much as its best alternative falls short, which is what
        the schedule read off this start would enforce.
    """
    lbx, ubx = bounds[:2]
    w = problem.pack(*motion_of(lift, run), run.params)
    worst = largest_violation(problem, np.clip(w, lbx, ubx), run.params, *bounds)
    for values in sched.alternatives(problem, w, run.params).values():
        worst = max(worst, float(-values.max(axis=0).min()))
    return worst


def ranked(run: StageRunner, problem: StageProblem,
           candidates: list[tuple[atlas.AtlasLift, float]]
           ) -> list[tuple[atlas.AtlasLift, float, float]]:
    """Atlas lifts as starts, best first: by distance plus their start's violation.

    On d190 of the population benchmark the first three starts by distance cut
    the table top by 6-13 cm and stalled; the fourth cut nothing and solved.

    Args:
        run: the solve's stage runner
        problem: the task's problem in the mode form
        candidates: (lift, distance) pairs

    Returns:
        (lift, distance, violation) triples, by distance +
        :data:`START_VIOLATION_WEIGHT` x violation.
    """
    if not candidates:
        return []
    lbx, ubx = problem.variable_bounds(run.limits, run.q0, run.q1, run.use)
    lbg, ubg = problem.bounds(run.subject, None)
    strength = problem.group_slices().get("kinetic.strength", np.array([], dtype=int))
    lbg[strength], ubg[strength] = -np.inf, np.inf
    scored = [(lift, d, start_violation(run, problem, (lbx, ubx, lbg, ubg), lift))
              for lift, d in candidates]
    return sorted(scored, key=lambda item: item[1] + START_VIOLATION_WEIGHT * item[2])
