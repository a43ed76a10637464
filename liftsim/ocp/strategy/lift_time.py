"""How long a lift that no start solves would have to take: a ladder of slower lifts.

Most tasks the population benchmark answered "infeasible" (13 of 16 by the
balance rule) are 11-22 kg boxes put on 1.0-1.3 m open tables in 1.2-2.0 s.
Solved 1.5 times as slowly, 16 of 17 solved at once (session 15), and from
there, a few per cent faster at a time, down to 1.05-1.3 times the lift time
asked for (docs/population.md). So an ergonomist's next question, "how much
time does this lift need?", has an answer the solver can give in a few
seconds: the same lift at :data:`LADDER` times its lift time, each rung
starting from the one before, down to the asked-for time itself, which then
counts as solved. Within the benchmark's 10 s limit, 8-10 of the 16
infeasible answers (by run) named such a lift time (1.1-1.3 x); the others ran
out of time first.

The rungs are local answers like every other solve: a rung that fails does
not prove the shorter lifts impossible (d100-light failed at 1.02 x from its
1.05 x rung, and solved at 1.0 x from its heavier twin's motion).
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from dataclasses import dataclass, replace

from liftsim.solution import Solution, StageStats
from liftsim.task import MAX_DURATION, Task

#: Lift times tried, as multiples of the task's, slowest first. 1.5 solved 16
#: of the 17 population lifts called infeasible; the last rungs are a few per
#: cent apart because the ones that stopped, stopped between 1.02 and 1.15.
LADDER: tuple[float, ...] = (1.5, 1.3, 1.15, 1.1, 1.05, 1.0)
#: The least time left [s] for which the ladder starts: a rung from the atlas
#: takes about 1 s, each rung from the one before 0.4-0.8 s.
MIN_TIME_LEFT = 2.0
#: The least time left [s] for a rung after the first.
MIN_RUNG_TIME = 0.5

#: ``solve_at(task, previous, time_limit)``: the lift solved from ``previous`` (a
#: rung's solution, or None: from defaults, without a diagnosis when it fails).
SolveAt = Callable[[Task, Solution | None, float | None], Solution]


@dataclass(frozen=True)
class LadderResult:
    """What the ladder found.

    Attributes:
        factor: the shortest rung solved, as a multiple of the task's lift time,
            or None when the slowest failed (or there was no time for it)
        lift_time: that rung's lift time [s], or None
        solution: the solved rung's :class:`Solution` (the task's own when
            ``factor`` is 1.0), or None
        tried: each rung tried, as (factor, solved)
        stages: every rung's solver stages, named ``"<factor>x-<stage>"``, as spent
    """

    factor: float | None
    lift_time: float | None
    solution: Solution | None
    tried: tuple[tuple[float, bool], ...]
    stages: tuple[StageStats, ...] = ()


def climb(task: Task, solve_at: SolveAt, deadline: float | None) -> LadderResult:
    """Solve ``task`` at each rung of :data:`LADDER` in turn until one fails.

    Args:
        task: the lift no start solved
        solve_at: solves a lift (see :data:`SolveAt`)
        deadline: ``time.perf_counter()`` value by which to stop, or None

    Returns:
        The shortest rung that solved, with its solution.
    """
    best: Solution | None = None
    factor: float | None = None
    tried: list[tuple[float, bool]] = []
    stages: list[StageStats] = []
    for rung in LADDER:
        left = None if deadline is None else deadline - _time.perf_counter()
        if left is not None and left < (MIN_TIME_LEFT if best is None else MIN_RUNG_TIME):
            break
        duration = round(task.duration * rung, 3)
        if duration > MAX_DURATION:
            continue  # a lift time no task may have: the next rung is shorter
        slower = task if rung == 1.0 else replace(task, duration=duration)
        solution = solve_at(slower, best, left)
        tried.append((rung, bool(solution.success)))
        stages.extend(replace(st, name=f"{rung:g}x-{st.name}") for st in solution.stages)
        if not solution.success:
            break
        best, factor = solution, rung
    lift_time = None if best is None else best.task.duration
    return LadderResult(factor, lift_time, best, tuple(tried), tuple(stages))


def note(result: LadderResult, task: Task) -> str:
    """The sentence an infeasible answer gains from the ladder."""
    rungs = ", ".join(f"{f:g}x {'solved' if ok else 'failed'}" for f, ok in result.tried)
    if result.factor is None:
        if not result.tried:
            return ""
        return (f"; nor did it solve in {task.duration * result.tried[0][0]:.2f} s "
                f"({rungs})")
    return (f"; it keeps every rule when it takes {result.lift_time:.2f} s "
            f"({result.factor:g} x {task.duration:g} s; rungs {rungs})")
