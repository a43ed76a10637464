"""benchmarks/bench_optima.py: which optimum each choice of starts keeps, and the report."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_optima.py"
_spec = importlib.util.spec_from_file_location("bench_optima", _PATH)
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


def _row(rank: int, objective: float | None, seconds: float = 0.1) -> dict:
    return {"rank": rank, "start": f"s{rank}", "distance": 1.0 + rank, "violation": 0.0,
            "start_effort": 1.0, "success": objective is not None, "objective": objective,
            "solver_s": seconds, "wall_s": seconds}


def test_the_default_keeps_the_first_start_in_rank_order_that_solves():
    rows = [_row(2, 1.0), _row(0, None, 0.5), _row(1, 2.0, 0.2)]
    assert bench._choice(rows, best_of=1, tried=4) == (2.0, pytest.approx(0.7))
    assert bench._choice(rows, best_of=2, tried=4) == (1.0, pytest.approx(0.8))
    # Beyond the starts the search tries, nothing solves.
    assert bench._choice(rows, best_of=1, tried=1) == (None, pytest.approx(0.5))


def test_the_gap_is_against_the_lowest_optimum_of_any_start_of_any_atlas():
    records = [{"atlas": "old", "id": "d1", "starts": [_row(0, 1.5), _row(1, 1.0)]},
               {"atlas": "new", "id": "d1", "starts": [_row(0, 1.02), _row(1, 1.2)]}]
    lines = bench.report(records).splitlines()
    old1 = next(line for line in lines if line.startswith("old, best of 1"))
    new1 = next(line for line in lines if line.startswith("new, best of 1"))
    old2 = next(line for line in lines if line.startswith("old, best of 2"))
    assert "50.0%" in old1 and "d1 50 %" in old1  # 1.5 against the best, 1.0
    assert "2.0%" in new1
    assert "0.0%" in old2
