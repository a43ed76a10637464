"""The diagnosis's rule families: several tried at once, each in a forked process.

The diagnosis of a task no start solves leaves families of rules out in turn
(:func:`liftsim.ocp.strategy.diagnosis.diagnose`); the first whose absence lets
the lift solve is the answer. A family that does not solve runs its whole
budgets (121 iterations, and more while it converges) before the next is
tried: in the population benchmark three lifts ran out of a 10 s limit so,
with the family that would have answered (strength, or balance and strength
together) cut to a few iterations.

Here the next family runs beside the one before it, each in a child forked
from the solve (:mod:`liftsim.ocp.strategy.forked`) that runs its stages
(:func:`~liftsim.ocp.strategy.warm.warm_stages`) and sends back the last one.
The answer is still the first family, in order, that solves: a later
family's stage waits until every one before it has failed, and the others
still running are killed once one before them solved. Each child's stages
count only the wall time they added to the solve, as the atlas starts'
(:mod:`liftsim.ocp.strategy.parallel_starts`).

With fewer than 2 ``Options.start_processes``, off Linux, with IPOPT or with
another thread running, the families run in this process one after another.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace

from liftsim.body.dynamics import Dynamics
from liftsim.ocp.strategy import forked
from liftsim.ocp.strategy.stages import SolvedStage, StageRunner
from liftsim.ocp.strategy.warm import warm_stages

__all__ = ["family_stages"]


@dataclass
class _Family:
    """One family's stages running in a child, and what came back."""

    family: tuple[str, ...]
    child: forked.Child
    result: dict | None = None
    ended: bool = False


def family_stages(run: StageRunner, dynamics: Dynamics, lift: object,
                  families: Sequence[tuple[str, ...]]
                  ) -> Iterator[tuple[tuple[str, ...], SolvedStage | None]]:
    """Each family's last stage without its rules, from ``lift``, in the order given.

    Args:
        run: the solve's stage runner
        dynamics: the body
        lift: the motion to start from (an atlas lift or a start motion)
        families: the families of rule groups to leave out, in order

    Yields:
        (family, its last stage), in order; (family, None) when the time ran
        out before that family could be tried, and nothing after it; nothing
        after a stage that succeeded either (the families still running are
        killed: the caller takes that answer).
    """
    processes = run.options.start_processes
    if processes < 2 or run.options.solver != "fatrop" or not forked.usable():
        for family in families:
            if run.out_of_time():
                yield family, None
                return
            stage = warm_stages(run, dynamics, lift, relax=family)
            yield family, stage
            if stage.success:
                return
        return
    yield from _forked(run, dynamics, lift, list(families), processes)


def _forked(run: StageRunner, dynamics: Dynamics, lift: object,
            queue: list[tuple[str, ...]], processes: int
            ) -> Iterator[tuple[tuple[str, ...], SolvedStage | None]]:
    running: list[_Family] = []
    share = forked.WallShare()
    try:
        while True:
            # The head's answer first, as the starts' (a solved head makes the
            # next family moot).
            if not running or not running[0].ended:
                while (queue and len([r for r in running if not r.ended]) < processes
                       and not run.out_of_time()):
                    running.append(_launch(run, dynamics, lift, queue.pop(0)))
                if not running:
                    if queue:  # out of time before the next family
                        yield queue[0], None
                    return
                if not running[0].ended:
                    _read(running)
                    continue
            head = running.pop(0)
            stage = _adopt(run, dynamics, head, share.of(head.child))
            if stage is None:  # the child died: this family again, here
                stage = warm_stages(run, dynamics, lift, relax=head.family)
            if stage.success:
                for other in running:
                    other.child.kill()
                running.clear()
                queue.clear()
            yield head.family, stage
    finally:
        for other in running:
            other.child.kill()
        forked.collect()


def _launch(run: StageRunner, dynamics: Dynamics, lift: object,
            family: tuple[str, ...]) -> _Family:
    return _Family(family, forked.Child(lambda: _solve(run, dynamics, lift, family)))


def _solve(run: StageRunner, dynamics: Dynamics, lift: object, family: tuple[str, ...]) -> dict:
    """The child's work: the family's stages; the last one and the statistics, as arrays."""
    first, build = len(run.stats), run.build_time
    stage = warm_stages(run, dynamics, lift, relax=family)
    return {"stage": replace(stage, problem=None), "structure": stage.problem.structure,
            "stats": run.stats[first:], "build": run.build_time - build}


def _read(running: list[_Family]) -> None:
    """Take the messages waiting from the children still running (blocks for one)."""
    active = {r.child: r for r in running if not r.ended}
    for child in forked.ready(active):
        entry = active[child]
        message = child.read()
        if message is None:
            entry.ended = True
        elif message[0] == "text":
            # What the child would have printed: its progress lines.
            sys.stdout.write(message[1])
        else:
            entry.result, entry.ended = message[1], True


def _adopt(run: StageRunner, dynamics: Dynamics, entry: _Family,
           counted: float) -> SolvedStage | None:
    """The child's last stage, its statistics counted as this solve's; None if it died."""
    if entry.result is None:
        return None
    result = entry.result
    # Stages that ran beside another count only the wall time they added.
    share = counted / max(entry.child.ended - entry.child.started, 1e-9)
    run.stats.extend(replace(s, solve_time_s=s.solve_time_s * share,
                             build_time_s=s.build_time_s * share) for s in result["stats"])
    run.build_time += result["build"] * share
    problem = run.problem(dynamics, result["structure"])
    return replace(result["stage"], problem=problem)
