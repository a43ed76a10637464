"""The atlas starts' first budgets: watched row by row, the next one beside a slow one.

A solve tries its ranked atlas starts in turn until one converges
(:func:`liftsim.ocp.strategy.search._from_atlas`). Across the population
benchmark the starts that failed ran their whole 121-iteration budget, and
the slowest solved lifts spent most of their time so, before the next start
converged in 31-60 iterations. Two things shorten that, and neither changes
which start answers nor its iterates:

* **A start heading into a poorer optimum is stopped.** On the iteration
  tables of every first budget of the benchmark (session 17's trace, 144
  that converged and 84 that did not), no start that converged ever had an
  objective above 1.62 times its start's (:data:`POORER_OPTIMUM`), while 23
  of the failing ones passed twice their start's, after 12-65 iterations,
  and never came back within their budget. A start running in this process
  is stopped through :mod:`liftsim.ocp.backend.stop_flag`; one in a forked
  child (:mod:`liftsim.ocp.strategy.forked`), whose table the parent reads
  row by row, is killed.
* **The next start runs beside a slow one.** The first start runs in this
  process (a solve in a child costs more: :func:`_in_process`). With
  ``Options.start_processes`` >= 2, one still running after
  :data:`MOVE_AFTER` iterations moves into a forked child, where it runs on
  unchanged, and the second-ranked start is forked beside it on the second
  core. The answer is still the first start, in rank order, that converges:
  a later start's stage waits until every start before it has failed, and
  is killed, unread, once one before it converged.

Each stage's statistics count the wall time it added to the solve (a stage
that ran beside the one before it counts only its time after that one
ended), so the stages' times still add up to the solve's. A stage killed
unread is not in the statistics at all.

Off Linux, with another thread running (the background kernel build, a
sweep worker's watch, a Jupyter kernel) or with ``start_processes`` = 0, the
first budgets run in this process one after another, each still stopped by
the rule (:func:`liftsim.ocp.strategy.forked.usable`); with IPOPT as the
solver, or without a C compiler (no stop flag), they run to their budgets.
"""

from __future__ import annotations

import functools
import os
import time as _time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from liftsim.body.dynamics import Dynamics
from liftsim.ocp.backend.stop_flag import StopFlag, stop_flag
from liftsim.ocp.strategy import forked, warm
from liftsim.ocp.strategy.atlas import AtlasLift
from liftsim.ocp.strategy.iterations import FatropReport
from liftsim.ocp.strategy.stages import SolvedStage, StageCall, StageRunner

#: A first budget whose objective rises above this many times its value at the
#: start is heading into a poorer optimum and is stopped. The highest ratio a
#: converging start reached on the benchmark's tables was 1.62 (d038, at
#: iterations 6-10); failing starts rose to 1.7-13.
POORER_OPTIMUM = 2.0
#: The rule applies from this iteration on: the first steps of a start far from
#: feasibility may raise the objective before the motion settles.
WATCH_FROM = 10
#: The next start is launched beside the running ones only once the last of
#: them has run this many iterations: half of all lifts converge from their
#: first start within 22, and a fork and the copies it makes cost 10-20 ms.
SPARE_AFTER = 20
#: The first start runs in this process for this many iterations, then moves
#: into a forked child (:func:`_in_process`): 70 % of the benchmark's lifts
#: converged from their first start within 30 (median 22).
MOVE_AFTER = 30


@dataclass
class _Running:
    """A first budget in a forked child, and what the parent has read of it."""

    lift: AtlasLift
    call: StageCall
    child: forked.Child
    report: FatropReport
    start_objective: float | None = None
    last_objective: float = float("nan")
    #: (sol, stats, elapsed) from the child, once it answered
    result: tuple[dict, dict, float] | None = None
    #: why the parent stopped it, once it did
    stopped: str | None = None
    rows: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def done(self) -> bool:
        return self.result is not None or self.stopped is not None

    def watch(self, iteration: int, objective: float, restoration: bool) -> None:
        """One row of the child's table: stop it when it heads into a poorer optimum."""
        self.rows += 1
        self.last_objective = objective
        if restoration or self.stopped is not None:
            return
        if self.start_objective is None:
            self.start_objective = objective
            return
        reason = _poorer_optimum(self.start_objective, iteration, objective)
        if reason is not None:
            self.child.kill()
            self.stopped = reason


def _poorer_optimum(start: float, iteration: int, objective: float) -> str | None:
    """Why a start whose table began at ``start`` is stopped at this row, or None."""
    if iteration >= WATCH_FROM and start > 0 and objective > POORER_OPTIMUM * start:
        return (f"stopped: objective {objective / start:.2f} x its start's at "
                f"iteration {iteration}, heading into a poorer optimum")
    return None


def first_budgets(run: StageRunner, dynamics: Dynamics, lifts: Sequence[AtlasLift],
                  wanted: int = 1) -> Iterator[tuple[AtlasLift, SolvedStage]]:
    """Each atlas start's first warm stage, in the order of ``lifts``.

    Args:
        run: the solve's stage runner
        dynamics: the body
        lifts: the ranked starts
        wanted: how many converged stages the caller needs: once that many have
            been yielded, the others still running are killed first

    Yields:
        (start, its first stage), in rank order, until the starts are
        exhausted, the caller stops, or the time is up.
    """
    processes = run.options.start_processes
    fatrop = run.options.solver == "fatrop"
    if processes > 0 and fatrop and forked.usable():
        yield from _forked(run, dynamics, list(lifts), processes, wanted)
        return
    stop = stop_flag() if fatrop else None
    for lift in lifts:
        if run.out_of_time():
            return
        if stop is not None:
            stage = _in_process(run, dynamics, lift, stop, [], movable=False)
            assert stage is not None  # nothing moves
            yield lift, stage
            continue
        problem, w, schedule = warm.first_stage(run, dynamics, lift)
        yield lift, run.run("warm", problem, w, schedule, warm=True, fallback=False,
                            max_iterations=warm.warm_iteration_budget(run.options.intervals))


def _forked(run: StageRunner, dynamics: Dynamics, queue: list[AtlasLift], processes: int,
            wanted: int) -> Iterator[tuple[AtlasLift, SolvedStage]]:
    running: list[_Running] = []
    share = forked.WallShare()
    converged = 0
    try:
        stop = stop_flag()
        if stop is not None and not run.out_of_time():
            head = queue.pop(0)
            stage = _in_process(run, dynamics, head, stop, running,
                                movable=bool(queue) and processes >= 2)
            if stage is not None:  # else it moved into a child, now running[0]
                converged += stage.success
                if converged >= wanted:
                    _drop(running, queue)
                yield head, stage
        while True:
            # The head's answer first: launching the next start before it is
            # seen would fork (and build) a start that a converged head makes moot.
            if not running or not running[0].done:
                while queue and not run.out_of_time() and _room(running, processes):
                    alone = all(r.done for r in running)
                    running.append(_launch(run, dynamics, queue.pop(0), build=alone))
                if not running:
                    return
                if not running[0].done:
                    _read(running)
                    continue
            head_entry = running.pop(0)
            stage = _stage(run, head_entry, share.of(head_entry.child))
            if stage.success:
                converged += 1
                if converged >= wanted:
                    _drop(running, queue)
            yield head_entry.lift, stage
    finally:
        for other in running:
            other.child.kill()
        forked.collect()


def _drop(running: list[_Running], queue: list[AtlasLift]) -> None:
    """Kill the starts still running and forget the rest: enough have converged."""
    for other in running:
        other.child.kill()
    running.clear()
    queue.clear()


def _in_process(run: StageRunner, dynamics: Dynamics, lift: AtlasLift, stop: StopFlag,
                running: list[_Running], movable: bool) -> SolvedStage | None:
    """The first start's first budget, run in this process and watched through the stop flag.

    A solve in a forked child costs more than the same solve here (36 ms at the
    median of the benchmark's lifts): the child's first writes to the pages it
    shares with this process are copies. So the first start runs here, where
    about 70 % of all lifts converge within :data:`MOVE_AFTER` iterations. A
    start heading into a poorer optimum is stopped as in a child. One still
    running after :data:`MOVE_AFTER` iterations (when ``movable``: a next start
    and a second process exist) moves into a forked child, where it goes on
    iterate for iterate, so that this process can launch the next start beside
    it; it is then appended to ``running`` and None is returned.
    """
    problem, w, schedule = warm.first_stage(run, dynamics, lift)
    call = run.prepare("warm", problem, "fatrop", w, True, schedule,
                       run.stage_bounds(problem, schedule),
                       warm.warm_iteration_budget(run.options.intervals))
    watch = _Watch(stop, MOVE_AFTER if movable else None)
    report = FatropReport("warm", run.progress, echo=run.options.verbose, on_row=watch.row)
    read, write = os.pipe() if movable else (-1, -1)
    here = os.getpid()
    writer = forked.PipeWriter(write)
    if movable:  # in the child a move forked, the table goes to the pipe
        report.divert = lambda text: os.getpid() != here and writer.write(text) >= 0
    solver = call.nlpsol()
    start = _time.perf_counter()
    sol = None
    try:
        with report:
            sol = solver(**call.args)
    except RuntimeError as error:
        if os.getpid() != here:  # never back into the parent's code
            writer.finish(functools.partial(_raise, error))
        if watch.asked is None:
            stop.clear()
            _close(read, write)
            raise
    elapsed = _time.perf_counter() - start
    if os.getpid() != here:  # the moved solve ended, in the child: answer, exit
        writer.finish(lambda: (_outputs(sol), solver.stats(), elapsed))
    moved = stop.moved()
    stop.clear()
    if sol is not None:
        _close(read, write)
        return run.record(call, sol, solver.stats(), elapsed)
    if watch.asked == "move" and moved is not None:
        os.close(write)
        child = forked.Child.adopted(moved, read, start)
        entry = _Running(lift, call, child, FatropReport("warm", run.progress,
                                                          echo=run.options.verbose),
                         start_objective=watch.first, last_objective=watch.last,
                         rows=watch.rows)
        entry.report.on_row = entry.watch
        running.append(entry)
        return None
    _close(read, write)
    return run.stopped(call, watch.stopped or "stopped", watch.rows, watch.last, elapsed)


def _raise(error: BaseException) -> None:
    raise error


def _close(*fds: int) -> None:
    for fd in fds:
        if fd >= 0:
            os.close(fd)


class _Watch:
    """The rows of the first start's table, read in this process while it runs."""

    def __init__(self, stop: StopFlag, move_after: int | None) -> None:
        self.stop, self.move_after = stop, move_after
        self.rows = 0
        self.first: float | None = None
        self.last = float("nan")
        #: "stop" or "move", once asked of the stop flag
        self.asked: str | None = None
        self.stopped: str | None = None

    def row(self, iteration: int, objective: float, restoration: bool) -> None:
        """One row: stop a start heading into a poorer optimum, move a slow one."""
        self.rows += 1
        self.last = objective
        if self.asked is not None:
            return
        reason = None
        if self.first is None and not restoration:
            self.first = objective
        elif not restoration and self.first is not None:
            reason = _poorer_optimum(self.first, iteration, objective)
        if reason is not None:
            self.stop.request()
            self.asked, self.stopped = "stop", reason
        elif self.move_after is not None and self.rows >= self.move_after:
            self.stop.move()
            self.asked = "move"


def _room(running: list[_Running], processes: int) -> bool:
    """Whether the next start may be launched now."""
    active = [r for r in running if not r.done]
    return len(active) < processes and (not active or active[-1].rows >= SPARE_AFTER)


def _launch(run: StageRunner, dynamics: Dynamics, lift: AtlasLift, build: bool) -> _Running:
    """Fork a child for the first budget of ``lift``.

    ``build``: build the solver here, where it stays cached for later solves (a
    start nothing else runs beside). A start launched beside a running one
    leaves its solver to its child (another bound pattern, 70-150 ms): the
    parent would be building while the one before may have converged.
    """
    problem, w, schedule = warm.first_stage(run, dynamics, lift)
    call = run.prepare("warm", problem, "fatrop", w, True, schedule,
                       run.stage_bounds(problem, schedule),
                       warm.warm_iteration_budget(run.options.intervals), build=build)
    child = forked.Child(lambda: _solve(call))
    report = FatropReport("warm", run.progress, echo=run.options.verbose)
    entry = _Running(lift, call, child, report)
    report.on_row = entry.watch
    return entry


def _solve(call: StageCall) -> tuple[dict, dict, float]:
    """The child's work: the stage's solver, built and called; its outputs as arrays."""
    solver = call.nlpsol()
    start = _time.perf_counter()
    sol = solver(**call.args)
    elapsed = _time.perf_counter() - start
    return _outputs(sol), solver.stats(), elapsed


def _outputs(sol: dict) -> dict:
    """A solver's outputs as plain arrays (they pickle)."""
    return ({k: np.array(sol[k]).ravel() for k in ("x", "lam_g", "lam_x")}
            | {"f": float(sol["f"])})


def _read(running: list[_Running]) -> None:
    """Take the messages waiting from the children still running (blocks for one)."""
    active = {r.child: r for r in running if not r.done}
    for child in forked.ready(active):
        entry = active[child]
        message = child.read()
        if message is None:  # killed by the watch, or died
            entry.report.close()
            if entry.stopped is None:
                entry.stopped = "stopped: the forked solver process ended without an answer"
        elif message[0] == "text":
            entry.report.feed(message[1])
        else:
            entry.report.close()
            entry.result = message[1]


def _stage(run: StageRunner, entry: _Running, counted: float) -> SolvedStage:
    if entry.result is not None:
        sol, raw, elapsed = entry.result
        # Of the wall time it added, what is not its solver's is set-up: the fork,
        # the child's solver build, the answer's way back.
        solving = min(counted, elapsed)
        return run.record(entry.call, sol, raw, elapsed, counted=solving,
                          extra_build=counted - solving)
    return run.stopped(entry.call, entry.stopped or "stopped", entry.rows,
                       entry.last_objective, counted)
