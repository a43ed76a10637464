"""The atlas starts' first budgets in forked processes: the same answer, sooner."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from liftsim.ocp.strategy import forked, parallel_starts
from liftsim.ocp.strategy.parallel_starts import MOVE_AFTER, POORER_OPTIMUM, WATCH_FROM


def _entry() -> tuple[parallel_starts._Running, list[bool]]:
    killed: list[bool] = []
    child = SimpleNamespace(kill=lambda: killed.append(True))
    entry = parallel_starts._Running(lift=None, call=None, child=child, report=None)
    return entry, killed


def test_the_watch_stops_a_start_whose_objective_doubles_after_its_first_steps():
    entry, killed = _entry()
    entry.watch(0, 1.0, False)
    entry.watch(3, 3.0 * POORER_OPTIMUM, False)  # early steps may overshoot
    entry.watch(WATCH_FROM, 5.0, True)  # restoration rows do not count
    assert not killed and entry.stopped is None
    entry.watch(WATCH_FROM + 1, 1.01 * POORER_OPTIMUM, False)
    assert killed == [True] and "2.02 x its start's" in entry.stopped
    entry.watch(WATCH_FROM + 2, 10.0, False)  # the first reason stays
    assert killed == [True] and "iteration 11" in entry.stopped


def test_a_start_that_stays_below_the_ratio_runs_on():
    entry, killed = _entry()
    for k, f in enumerate([1.0, 1.3, 1.62, 1.9, 1.2]):  # d038's worst was 1.62
        entry.watch(k * 10, f, False)
    assert not killed and entry.stopped is None and entry.rows == 5


def _watch(move_after: int | None) -> tuple[parallel_starts._Watch, list[str]]:
    asked: list[str] = []
    flag = SimpleNamespace(request=lambda: asked.append("stop"),
                           move=lambda: asked.append("move"))
    return parallel_starts._Watch(flag, move_after), asked


def test_the_first_start_in_process_is_stopped_by_the_same_rule():
    watch, asked = _watch(MOVE_AFTER)
    watch.row(0, 1.0, False)
    watch.row(3, 3.0 * POORER_OPTIMUM, False)
    watch.row(WATCH_FROM, 5.0, True)
    assert asked == []
    watch.row(WATCH_FROM + 1, 1.01 * POORER_OPTIMUM, False)
    assert asked == ["stop"] and "2.02 x its start's" in watch.stopped
    for k in range(MOVE_AFTER):  # once asked, nothing more is
        watch.row(WATCH_FROM + 2 + k, 1.0, False)
    assert asked == ["stop"] and watch.asked == "stop"


def test_a_slow_first_start_moves_once_and_only_when_it_may():
    watch, asked = _watch(MOVE_AFTER)
    for k in range(2 * MOVE_AFTER):
        watch.row(k, 1.0 + 0.01 * k, False)
    assert asked == ["move"] and watch.asked == "move" and watch.rows == 2 * MOVE_AFTER
    alone, asked = _watch(None)  # no next start, or one process: it stays here
    for k in range(2 * MOVE_AFTER):
        alone.row(k, 1.0, False)
    assert asked == [] and alone.asked is None


def _in_a_fresh_process(check: str) -> None:
    """Run ``check`` of this module in a new interpreter.

    A test worker runs threads left by other tests (a process pool's
    manager, a server), and with another thread running the starts run in
    process (:func:`forked.usable`); a fresh interpreter has one thread, as a
    user's solve does.
    """
    code = f"import runpy; runpy.run_path({__file__!r})[{check!r}]()"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]


def _recording_children() -> tuple[list[int], list[int]]:
    """Patch :class:`forked.Child` to note the pids of the children it forks and adopts."""
    pids: list[int] = []
    moved: list[int] = []
    original, adopted = forked.Child.__init__, forked.Child.adopted.__func__

    def init(self, call):  # noqa: ANN001, ANN202
        original(self, call)
        pids.append(self.pid)

    def adopt(cls, pid, fd, started):  # noqa: ANN001, ANN202
        moved.append(pid)
        return adopted(cls, pid, fd, started)

    forked.Child.__init__ = init
    forked.Child.adopted = classmethod(adopt)
    return pids, moved


def _no_child_left(pids: list[int]) -> None:
    """No child is left behind, running or unreaped."""
    forked.collect(block=True)
    assert forked._unreaped == []
    for pid in pids:
        with pytest.raises(ChildProcessError):
            os.waitpid(pid, os.WNOHANG)


def _check_d164_short() -> None:
    """d164-short: its first start heads into a poorer optimum (x 4.5 by iteration 40)."""
    from liftsim.ocp.strategy.solve import solve
    from liftsim.options import Options
    from liftsim.sweep.population import population

    pids, moved = _recording_children()
    draw = next(d for d in population(19, 165) if d.id == "d164-short")
    subject, task = draw.subject(), draw.task()
    alone = solve(subject, task, Options(start_processes=0))
    assert pids == [] and moved == []
    forked_ = solve(subject, task, Options(start_processes=2))
    # the first start, stopped in process before it would move; the next one forked
    assert moved == [] and len(pids) >= 1, (pids, moved)
    assert alone.success and forked_.success, (alone.summary(), forked_.summary())
    assert forked_.extra["criterion"]["effort"] == pytest.approx(
        alone.extra["criterion"]["effort"], rel=1e-9)
    np.testing.assert_allclose(forked_.q, alone.q, atol=1e-9)
    # the same start answers; the first one is stopped, in process, with or without
    # processes, well before its budget
    assert forked_.extra["warm_start"]["name"] == alone.extra["warm_start"]["name"]
    for sol in (alone, forked_):
        first = sol.stages[0]
        assert first.status == "solver_error" and "poorer optimum" in first.return_status
        assert first.iterations < MOVE_AFTER
    assert forked_.iterations == alone.iterations
    # the stages' times add up to no more than the solve's wall time
    assert sum(s.solve_time_s for s in forked_.stages) <= forked_.solve_time_s + 1e-9
    _no_child_left(pids)


def _check_d066() -> None:
    """d066: its first start runs its whole budget, the second converges (d012-short
    did until session 23, whose first start now converges)."""
    from liftsim.ocp.strategy.solve import solve
    from liftsim.options import Options
    from liftsim.sweep.population import population

    pids, moved = _recording_children()
    draw = next(d for d in population(19, 165) if d.id == "d066")
    subject, task = draw.subject(), draw.task()
    alone = solve(subject, task, Options(start_processes=0))
    forked_ = solve(subject, task, Options(start_processes=2))
    # the first start moved into a child after MOVE_AFTER iterations, the next
    # one ran beside it
    assert len(moved) == 1 and len(pids) >= 1, (pids, moved)
    assert alone.success and forked_.success, (alone.summary(), forked_.summary())
    # iterate for iterate: the moved start ran the same table to the same end
    assert ([(s.name, s.status, s.iterations) for s in forked_.stages]
            == [(s.name, s.status, s.iterations) for s in alone.stages])
    assert forked_.stages[0].iterations > MOVE_AFTER and forked_.stages[0].status != "success"
    assert forked_.extra["criterion"]["effort"] == pytest.approx(
        alone.extra["criterion"]["effort"], rel=1e-9)
    np.testing.assert_allclose(forked_.q, alone.q, atol=1e-9)
    assert sum(s.solve_time_s for s in forked_.stages) <= forked_.solve_time_s + 1e-9
    _no_child_left(pids + moved)


def _check_paper_lift() -> None:
    """The paper lift: its first start converges in this process; nothing is forked."""
    from liftsim.ocp.strategy.solve import solve
    from liftsim.scenario import load_scenario

    pids, moved = _recording_children()
    sc = load_scenario("paper_lift")
    sol = solve(sc.subject, sc.task, replace(sc.options, start_processes=2))
    assert sol.success and [s.name for s in sol.stages][:1] == ["warm"]
    assert sol.stages[0].iterations < MOVE_AFTER
    assert sol.extra["warm_start"]["tried"] == [sol.extra["warm_start"]["name"]]
    assert pids == [] and moved == [], (pids, moved)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks on Linux only")
def test_forked_starts_give_the_in_process_answer_and_skip_the_poorer_optimum():
    _in_a_fresh_process("_check_d164_short")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks on Linux only")
def test_a_slow_first_start_moves_into_a_child_and_runs_on_unchanged():
    _in_a_fresh_process("_check_d066")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks on Linux only")
def test_a_start_that_converges_in_process_forks_nothing():
    _in_a_fresh_process("_check_paper_lift")
