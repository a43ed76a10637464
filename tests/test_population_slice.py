"""A slice of the population benchmark (benchmarks/bench_population.py) solved in the suite.

Twelve everyday lifts of the benchmark's sample (seed 19), solved from defaults:
each must succeed and pass the independent plausibility check
(``shared/tools/plausibility_check.py`` beside the repository), and the twins
of those that have them must keep the monotone checks (a lighter box costs no
more effort; a faster lift costs more effort per second). Times are never
asserted. Select the slice with ``pytest tests/test_population_slice.py``; its
lifts run in two xdist groups (each original with its twins), one per core.
"""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import pytest

from liftsim import Solution, render_urdf, solve
from liftsim.sweep.population import pair_verdict, population

SEED = 19  # the benchmark's default seed (bench_population.DEFAULT_SEED)
#: The first 12 draws of seed 19 that the static check (end postures, static strength,
#: body clearance) accepts, at ca13356; the others of d000-d021 are refused before any
#: solve (their end box is out of reach with the CG over the feet, or a held posture
#: exceeds the knee's strength), which no solver can change. Fixed here, so that the
#: slice does not move when the static check does.
SLICE = ("d000", "d002", "d003", "d004", "d005", "d007", "d010", "d012", "d014", "d016",
         "d018", "d021")
DRAWS = {d.id: d for d in population(SEED, 22)}
TWINS = tuple(d.id for d in DRAWS.values() if d.twin_of in SLICE)
REPO = Path(__file__).resolve().parents[1]
CHECKER = REPO.parent / "shared" / "tools" / "plausibility_check.py"


#: Known misses of issue 19's targets, measured on this tree (its note has the figures).
#: With four atlas starts every lift of the slice solves (d005, d018, d016-light
#: did not with two; d012 and its twins did not with two after the atlas was
#: rebuilt). Every solved lift is smooth: d021 (16.6 kg onto a 1.14 m table),
#: whose knee turned three times, passes since the smoothing grows with the held
#: effort rate, and d005 (20.7 kg in 1.65 s), whose moments zig-zagged, since the
#: jerk-change weight is 30.
#: Not strict: a lift that starts passing does not fail the suite.
UNSOLVED: set[str] = set()
NOT_SMOOTH: set[str] = set()


def _param(draw_id: str, known: set[str] = frozenset(), why: str = ""):
    original = DRAWS[draw_id].twin_of or draw_id
    # Each original with its twins (their check needs its solution): two groups, two cores.
    group = f"population-slice-{SLICE.index(original) % 2}"
    marks = [pytest.mark.xdist_group(group)]
    if draw_id in known:
        marks.append(pytest.mark.xfail(reason=why, strict=False))
    return pytest.param(draw_id, id=draw_id, marks=marks)


@functools.cache
def solved(draw_id: str) -> Solution:
    d = DRAWS[draw_id]
    return solve(d.subject(), d.task())


def test_the_slice_is_the_benchmarks_sample():
    assert len(SLICE) >= 12
    assert set(TWINS) == {f"{o}-{k}" for o in ("d000", "d004", "d012", "d016")
                          for k in ("light", "short")}


@pytest.mark.parametrize("draw_id", [_param(i, UNSOLVED, "does not solve yet (issue 19)")
                                     for i in SLICE + TWINS])
def test_the_lift_solves(draw_id):
    d = DRAWS[draw_id]
    solution = solved(draw_id)
    assert solution.success, f"{d.description()}: {solution.summary()}"
    assert max(solution.violations.values()) <= 1e-6


@pytest.mark.parametrize("draw_id", [
    _param(i, UNSOLVED | NOT_SMOOTH, "not solved, or a joint turns 3 times (issue 19)")
    for i in SLICE + TWINS])
def test_the_lift_is_plausible(draw_id, tmp_path):
    d = DRAWS[draw_id]
    solution = solved(draw_id)
    if not solution.success:
        pytest.fail(f"{draw_id} does not solve: nothing to check")
    if not CHECKER.is_file():
        pytest.skip(f"the independent checker is absent ({CHECKER}); solved, not checked")
    path = solution.to_json(tmp_path / "solution.json")
    urdf = tmp_path / "human.urdf"
    urdf.write_text(render_urdf(d.height, d.mass))
    check = subprocess.run([sys.executable, str(CHECKER), str(path), str(urdf)],
                           capture_output=True, text=True, timeout=300)
    assert check.returncode == 0, f"{d.description()}:\n{check.stdout}{check.stderr}"


@pytest.mark.parametrize("twin_id", [_param(i, UNSOLVED, "the twin does not solve yet (issue 19)")
                                     for i in TWINS])
def test_the_twin_keeps_the_monotone_check(twin_id):
    twin = DRAWS[twin_id]
    original = DRAWS[twin.twin_of]

    def result(draw_id: str) -> dict:
        s = solved(draw_id)
        return {"success": s.success, "effort": s.effort, "status": s.status}

    verdict = pair_verdict(original, twin, result(original.id), result(twin_id))
    if verdict.verdict == "n/a":
        pytest.skip(f"{original.id} does not solve (its own test fails), so its "
                    f"{twin.twin_kind} twin has nothing to be compared with")
    assert verdict.verdict == "pass", f"{twin.description()}: {verdict.reason}"
