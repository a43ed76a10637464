"""A solved lift whose joints chatter, solved again with more smoothing.

The criterion's two jerk weights (``Options.jerk_weight`` and
``jerk_change_weight``) are scaled per unit of time and by the lift's held
effort (:func:`liftsim.ocp.formulation.preflight.smoothing_scale` and
``effort_scale``), and chosen across the population benchmark. On 2 of its 144
solved lifts they were still too small: d040-light's ankle moment saw-toothed
from node to node while the balance rule held its CoP at the heel (zig-zag
share 0.26 against the checker's 0.25), and d058's knee bounced 4-5 deg
around 35 deg (three turning points). Solved again from their own motion with
both weights 1.5 times larger, both pass the smoothness check, at 3.6 and 2.7 %
more effort (2 times: 5.1 and 4.7 %; session 15). So a solve checks its answer
(:func:`liftsim.analysis.plausibility.smoothness`, about a millisecond) and,
when it chatters, raises both weights by :data:`RAISES` in turn until it does
not; the answer says so in ``extra["smoothing_raised"]`` and its ``options``
carry the weights it was solved with.

With the box-path term on (``Options.box_path_weight``), a lift that still
chatters after every raise is solved once more without that term, at the
user's jerk weights: on the population benchmark at weight 25 the term left
d045's arm moments zig-zagging (share 0.28) and d050's knee bobbing (three
turning points) at every raise, while both are smooth without it.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Iterator
from dataclasses import replace

from liftsim.analysis.plausibility import smoothness
from liftsim.options import MAX_JERK_CHANGE_WEIGHT, MAX_JERK_WEIGHT, Options
from liftsim.solution import Solution

#: Factors on both jerk weights, tried in turn on a lift that chatters.
RAISES: tuple[float, ...] = (1.5, 2.0, 3.0)
#: The least time left [s] for a re-solve (each took 13-20 iterations, 0.1-0.2 s).
MIN_TIME_LEFT = 0.5

#: ``solve_again(options, previous)``: the same lift under ``options``, from ``previous``.
SolveAgain = Callable[[Options, Solution], Solution]


def smoothed(solution: Solution, solve_again: SolveAgain, deadline: float | None) -> Solution:
    """``solution``, or the same lift solved with more smoothing when it chatters.

    Args:
        solution: a solved lift
        solve_again: re-solves the lift (see :data:`SolveAgain`)
        deadline: ``time.perf_counter()`` value by which to stop, or None

    Returns:
        The first answer that passes the smoothness check, its stages after
        ``solution``'s; ``solution`` itself (with the tries recorded in
        ``extra["smoothing_raised"]``) when none does, or when it was smooth.
    """
    options = solution.options
    if not solution.success or smoothness(solution).passed:
        return solution
    if options.jerk_weight == 0 and options.jerk_change_weight == 0:
        return solution  # the paper's own criterion, without smoothing: as asked
    stages = list(solution.stages)
    tried: list[float] = []
    for factor, changed in _tries(options):
        if deadline is not None and deadline - _time.perf_counter() < MIN_TIME_LEFT:
            break
        again = solve_again(changed, solution)
        label = "-no-box-path" if factor is None else f"{factor:g}x"
        if factor is not None:
            tried.append(factor)
        stages.extend(replace(st, name=f"smooth{label}-{st.name}") for st in again.stages)
        if again.success and smoothness(again).passed:
            out = again.replaced(stages=tuple(stages))
            out.extra["smoothing_raised"] = {"factor": factor, "tried": tried,
                                             "effort_before": solution.effort}
            if factor is None:
                out.extra["smoothing_raised"]["box_path_weight"] = 0.0
            if "warm_start" in solution.extra:
                out.extra["warm_start"] = solution.extra["warm_start"]
            return out
    solution.extra["smoothing_raised"] = {"factor": None, "tried": tried}
    if len(stages) == len(solution.stages):
        return solution  # no time was left for a re-solve
    return solution.replaced(stages=tuple(stages))


def _tries(options: Options) -> Iterator[tuple[float | None, Options]]:
    """The options to solve a chattering lift again with, in turn.

    Both jerk weights raised by each of :data:`RAISES` while ``Options`` accepts
    them, then (with the box-path term on) the term off at the user's weights;
    the factor is None for that last one.
    """
    for factor in RAISES:
        weights = (options.jerk_weight * factor, options.jerk_change_weight * factor)
        if weights[0] > MAX_JERK_WEIGHT or weights[1] > MAX_JERK_CHANGE_WEIGHT:
            break  # beyond what Options accepts: the weights were large already
        yield factor, replace(options, jerk_weight=weights[0], jerk_change_weight=weights[1])
    if options.box_path_weight > 0:
        yield None, replace(options, box_path_weight=0.0)
