"""One lift of the population benchmark, in a fresh process, as a user runs it.

Usage (the parent, ``benchmarks/bench_population.py``, runs it)::

    python population_worker.py solve TREE CASE.json OUT_DIR TIME_LIMIT   (0: none)
    python population_worker.py post TREE CASE.json OUT_DIR

``solve`` imports liftsim from the source tree TREE (first on ``sys.path``),
builds the Subject and Task from the case's plain inputs, calls
``liftsim.solve(subject, task, Options(time_limit=TIME_LIMIT, **extra))`` (extra:
the JSON in ``$LIFTSIM_BENCH_OPTIONS``, from ``--option``) and writes
``OUT_DIR/solution.json``. ``post`` (a second fresh process, so that the first
one's wall time is the user's) writes ``OUT_DIR/human.urdf`` for the independent
plausibility check and the worst layout violation on the exact motion sampled
20 times per interval. Each prints one line ``RESULT {json}``.

Only the public API is used (``liftsim.solve``, ``Subject``, ``Task``, ``Table``,
``Posture``, ``Options``, ``Solution``, ``render_urdf``, the errors), so one copy
serves every revision of liftsim under test.
"""

from __future__ import annotations

import json
import os
import sys
import time
import traceback
from pathlib import Path

T_START = time.perf_counter()
#: Samples per interval of the dense layout check.
DENSE_PER_INTERVAL = 20
MARKER = "RESULT "
#: Extra Options fields for every solve, as JSON (``bench_population.py --option``).
OPTIONS_ENV = "LIFTSIM_BENCH_OPTIONS"


def _emit(record: dict) -> None:
    print(MARKER + json.dumps(record), flush=True)


def _import_tree(tree: str):
    sys.path.insert(0, str(Path(tree).resolve()))
    import liftsim

    return liftsim


def _task(liftsim, task: dict):
    plain = dict(task)
    plain["start"] = liftsim.Posture(box_center=tuple(task["start"]["box_center"]))
    plain["end"] = liftsim.Posture(box_center=tuple(task["end"]["box_center"]))
    plain["table"] = liftsim.Table(**task["table"]) if task.get("table") else None
    return liftsim.Task(**plain)


def _stopped_by_limit(solution, time_limit: float) -> bool:
    """Whether an unsuccessful solve ended because the time ran out, not by itself."""
    for stage in solution.stages:
        text = f"{stage.name} {stage.return_status}".lower()
        if "time-limit" in text or "walltime" in text or "time limit" in text:
            return True
    # fatrop takes no limit and stops only after its stage: a failed stage that ran
    # past the limit was stopped by it as far as the user can tell.
    return (time_limit > 0 and solution.status == "iteration_limit"
            and solution.solve_time_s >= time_limit)


def solve(tree: str, case_path: str, out: str, time_limit: float) -> dict:
    """Solve one case; the record the parent stores."""
    t0 = time.perf_counter()
    liftsim = _import_tree(tree)
    record: dict = {"liftsim_file": liftsim.__file__,
                    "liftsim_version": getattr(liftsim, "__version__", "?"),
                    "import_s": time.perf_counter() - t0}
    case = json.loads(Path(case_path).read_text())
    try:
        subject = liftsim.Subject(**case["inputs"]["subject"])
        task = _task(liftsim, case["inputs"]["task"])
        options = liftsim.Options(time_limit=time_limit if time_limit > 0 else None,
                                  **json.loads(os.environ.get(OPTIONS_ENV) or "{}"))
    except liftsim.InputError as exc:
        return record | {"outcome": "invalid", "status": "invalid", "success": False,
                         "message": str(exc)[:300]}
    t_solve = time.perf_counter()
    try:
        solution = liftsim.solve(subject, task, options)
    except (liftsim.InputError, liftsim.InfeasibleError) as exc:
        # Raised before any solve: the end postures, static strength or body clearance.
        rule = getattr(exc, "field", None) or getattr(exc, "constraint", None) or "?"
        return record | {"outcome": "refused", "status": "refused", "success": False,
                         "refused_rule": rule, "message": str(exc)[:300],
                         "refusal_s": time.perf_counter() - t_solve}
    except liftsim.SolverError as exc:
        return record | {"outcome": "solver_error", "status": getattr(exc, "status", "?"),
                         "success": False, "message": str(exc)[:300],
                         "solve_call_s": time.perf_counter() - t_solve}
    solve_call = time.perf_counter() - t_solve
    Path(out).mkdir(parents=True, exist_ok=True)
    solution.to_json(Path(out) / "solution.json")
    if solution.success:
        outcome = "solved"
    elif _stopped_by_limit(solution, time_limit):
        outcome = "time_limit"
    elif solution.status == "infeasible":
        outcome = "infeasible"
    else:
        outcome = "solver_error"
    return record | {
        "outcome": outcome, "status": solution.status, "success": bool(solution.success),
        "blocking": solution.blocking or None, "message": solution.message,
        "effort": float(solution.effort),
        "solver_time_s": float(sum(s.solve_time_s for s in solution.stages)),
        "iterations": int(sum(s.iterations for s in solution.stages)),
        "build_time_s": float(solution.build_time_s), "solve_call_s": solve_call,
        "stages": [f"{s.name}:{s.status}:{s.iterations}" for s in solution.stages],
        "max_violation": float(solution.max_violation),
    }


def layout_violation(solution, per_interval: int = DENSE_PER_INTERVAL) -> tuple[float, str]:
    """Worst violation [m] of the paper's layout rules on the exact motion, and its rule.

    The rules as the OCP states them (tolerance included): box above the floor;
    box in front of the table edge, above its top or (open table) below its slab;
    box in front of the knee, or wholly above or below it. 0 when all hold.
    """
    import numpy as np

    dense = solution.dense(per_interval)
    task = solution.task
    box = np.asarray(dense["box_center"], dtype=float)
    bx, bz = box[:, 0], box[:, 1]
    hw, hh, tol = task.box_width / 2, task.box_height / 2, task.tolerance
    worst = {"box_floor": float(np.max(np.maximum(0.0, task.floor_z - (bz - hh))))}
    table = task.table
    if table is not None:
        alts = [table.front_edge_x - task.table_tolerance - (bx + hw), bz - hh - table.top_height]
        if table.open_below:
            alts.append(table.top_height - table.thickness - (bz + hh))
        worst["box_table"] = float(np.max(np.maximum(0.0, -np.max(alts, axis=0))))
    knee = np.asarray(dense["knee"], dtype=float).reshape(len(bx), -1)
    kx, kz = knee[:, 0], knee[:, -1]
    alts = [bx - hw - (kx + tol), kz - (bz + hh), (bz - hh) - kz]
    worst["box_knee"] = float(np.max(np.maximum(0.0, -np.max(alts, axis=0))))
    rule = max(worst, key=worst.get)
    return worst[rule], rule


def post(tree: str, case_path: str, out: str) -> dict:
    """The model for the plausibility check and the dense layout check of a solved case."""
    liftsim = _import_tree(tree)
    case = json.loads(Path(case_path).read_text())
    subject = case["inputs"]["subject"]
    (Path(out) / "human.urdf").write_text(liftsim.render_urdf(subject["height"],
                                                               subject["mass"]))
    record: dict = {}
    try:
        solution = liftsim.Solution.from_json(Path(out) / "solution.json")
        value, rule = layout_violation(solution)
        record |= {"layout_violation_m": value, "layout_rule": rule}
    except Exception as exc:  # noqa: BLE001 - an older tree may lack a field; say so
        record["layout_error"] = f"{type(exc).__name__}: {exc}"[:300]
    return record


def main(argv: list[str]) -> int:
    """Run ``solve`` or ``post``; always print one RESULT line."""
    try:
        if argv[0] == "solve":
            record = solve(argv[1], argv[2], argv[3], float(argv[4]))
        elif argv[0] == "post":
            record = post(argv[1], argv[2], argv[3])
        else:
            raise SystemExit(f"unknown mode {argv[0]!r}; use solve or post")
    except Exception as exc:  # noqa: BLE001 - the parent records the crash, then goes on
        traceback.print_exc()
        record = {"outcome": "crashed", "status": "crashed", "success": False,
                  "message": f"{type(exc).__name__}: {exc}"[:300]}
    record["process_s"] = time.perf_counter() - T_START
    _emit(record)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
