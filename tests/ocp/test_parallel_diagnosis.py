"""The diagnosis's rule families in forked processes: the first in order answers."""

from __future__ import annotations

import os
import sys
import time
from types import SimpleNamespace

import numpy as np
import pytest

from liftsim.ocp.strategy import forked, parallel_diagnosis
from liftsim.ocp.strategy.stages import SolvedStage
from liftsim.options import Options
from liftsim.solution import StageStats

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="forks on Linux only")

#: family -> (seconds it takes, whether it solves); "dies" ends its child
PLAN = {("a",): (0.3, False), ("b",): (0.05, True), ("c",): (30.0, True),
        ("dies",): (0.0, True)}


def _stage(family: tuple[str, ...], success: bool) -> SolvedStage:
    z = np.zeros(1)
    stats = StageStats("without-" + family[0], "-", "success" if success else "iteration_limit",
                       10, 0.0, 0.0, 1.0, 1, 1)
    return SolvedStage(problem=SimpleNamespace(structure=family), schedule=None, w=z,
                       lam_g=z, lam_x=z, lbx=z, ubx=z, lbg=z, ubg=z, stats=stats)


class _Run:
    """What the families need of a stage runner."""

    def __init__(self, processes: int) -> None:
        self.options = Options(start_processes=processes)
        self.stats: list[StageStats] = []
        self.build_time = 0.0
        self.parent = os.getpid()
        self.ran: list[tuple[str, ...]] = []

    def out_of_time(self) -> bool:
        return False

    def problem(self, dynamics: object, structure: tuple[str, ...]) -> SimpleNamespace:
        return SimpleNamespace(structure=structure, rebuilt_here=True)


def _fake_warm_stages(run: _Run, dynamics: object, lift: object,
                      relax: tuple[str, ...]) -> SolvedStage:
    seconds, success = PLAN[relax]
    if relax == ("dies",) and os.getpid() != run.parent:
        os._exit(3)
    time.sleep(seconds)
    run.ran.append(relax)
    stage = _stage(relax, success)
    run.stats.append(stage.stats)
    return stage


@pytest.fixture
def families(monkeypatch):
    monkeypatch.setattr(parallel_diagnosis, "warm_stages", _fake_warm_stages)
    # The fakes hold no locks: fork here even beside the test worker's threads.
    monkeypatch.setattr(forked, "usable", lambda: True)

    def run(processes: int, order: list[tuple[str, ...]]):
        r = _Run(processes)
        started = time.perf_counter()
        out = list(parallel_diagnosis.family_stages(r, None, None, order))
        return r, out, time.perf_counter() - started
    return run


def test_a_later_family_that_solves_first_waits_for_the_one_before(families):
    run, out, wall = families(2, [("a",), ("b",), ("c",)])
    assert [(f, s.success) for f, s in out] == [(("a",), False), (("b",), True)]
    # the stages come back from the children, with this solve's problem
    assert run.ran == [] and out[1][1].problem.rebuilt_here
    # c was killed once b had solved: never waited for, never counted
    assert wall < 5.0
    assert [s.name for s in run.stats] == ["without-a", "without-b"]
    forked.collect(block=True)
    assert forked._unreaped == []


def test_the_stages_count_only_the_wall_time_they_added(families, monkeypatch):
    def timed(run, dynamics, lift, relax):
        stage = _fake_warm_stages(run, dynamics, lift, relax)
        run.stats[-1] = StageStats(stage.stats.name, "-", stage.stats.status, 10,
                                   PLAN[relax][0], 0.0, 1.0, 1, 1)
        return stage
    monkeypatch.setattr(parallel_diagnosis, "warm_stages", timed)
    run, out, wall = families(2, [("a",), ("b",)])
    assert [s.success for _, s in out] == [False, True]
    # b ran beside a and was done before a ended: it adds (almost) nothing
    assert sum(s.solve_time_s for s in run.stats) <= wall
    assert run.stats[1].solve_time_s < 0.05


def test_a_family_whose_child_died_is_tried_again_here(families):
    run, out, _ = families(2, [("dies",), ("a",)])
    assert [(f, s.success) for f, s in out] == [(("dies",), True)]
    assert run.ran == [("dies",)]  # in this process, after the child died


def test_one_process_tries_the_families_here_in_turn(families):
    run, out, _ = families(1, [("a",), ("b",), ("c",)])
    assert [(f, s.success) for f, s in out] == [(("a",), False), (("b",), True)]
    assert run.ran == [("a",), ("b",)]


def test_no_family_is_forked_once_the_one_before_it_solved(families, monkeypatch):
    forks: list[tuple[str, ...]] = []
    original = parallel_diagnosis._launch

    def launch(run, dynamics, lift, family):  # noqa: ANN001, ANN202
        forks.append(family)
        return original(run, dynamics, lift, family)

    monkeypatch.setattr(parallel_diagnosis, "_launch", launch)
    _, out, _ = families(2, [("b",), ("a",), ("c",)])
    assert [(f, s.success) for f, s in out] == [(("b",), True)]
    assert forks == [("b",), ("a",)]
