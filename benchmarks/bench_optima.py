"""How far above the best known optimum the default start lands (issue 19: "within 1 %").

Two atlas starts of the same task can end in different local optima. For each
population lift that passes the static check (:mod:`liftsim.sweep.population`,
the benchmark's seed), every one of the
:data:`~liftsim.ocp.strategy.starts.SCREENED_STARTS` ranked atlas starts is
solved alone (its warm stages, more budgets and switch rounds, as the search
runs them), once per atlas given. The default's answer is the first start in
rank order, of the first ``Options.atlas_starts``, that solves (the search
gives a start still converging its more budgets only after the others, so a
few lifts differ); its gap is its optimum over the lowest optimum any start of
any atlas reached. Printed per atlas, side by side: the share of lifts more
than 1 % and 5 % above that best, the mean and worst gap, the same for the
best of the first two starts that solve (``Options(atlas_best_of=2)``), and
the solver time each choice costs.

Usage::

    python benchmarks/bench_optima.py --count 50 --out /tmp/optima.jsonl
    python benchmarks/bench_optima.py --atlas old=/tmp/old.json \\
        --atlas new=liftsim/ocp/strategy/atlas.json --count 200 --out /tmp/optima.jsonl
    python benchmarks/bench_optima.py --report-only /tmp/optima.jsonl

Each solve runs in this process, one after the other (about 1-3 s per lift and
atlas, 200 draws in 15-30 min per atlas).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import liftsim
from liftsim.ocp.strategy import atlas, search, starts
from liftsim.ocp.strategy.warm import structure_for, warm_stages
from liftsim.sweep.population import population

DEFAULT_SEED = 19  # the population benchmark's


class _Measured(Exception):
    """Ends a solve once its starts are measured."""


def _starts_of(run: Any, dynamics: Any, count: int) -> list[dict[str, Any]]:
    """Every screened atlas start of the run's task, each solved alone."""
    problem = run.problem(dynamics, structure_for(run.options, run.task, run.subject, "modes"))
    out = []
    for rank, (lift, dist, excess) in enumerate(starts.best_starts(run, dynamics, problem)):
        start = problem.pack(*starts.motion_of(lift, run), run.params)
        t0 = time.perf_counter()
        stage = warm_stages(run, dynamics, lift)
        spent = sum(s.solve_time_s for s in run.stats)
        run.stats.clear()
        out.append({"rank": rank, "start": lift.name, "distance": dist, "violation": excess,
                    "start_effort": problem.effort(start, run.params), "success": stage.success,
                    "objective": stage.stats.objective if stage.success else None,
                    "solver_s": spent, "wall_s": time.perf_counter() - t0})
    return out


def measure(label: str, path: Path, seed: int, count: int, out: Any,
            shard: tuple[int, int] = (0, 1)) -> None:
    """Measure the lifts of the sample with the atlas at ``path``; one JSON line each.

    ``shard``: (i, n) measures every n-th lift from the i-th, so that n processes
    share a run.
    """
    load = atlas.lifts
    atlas.lifts = lambda _path=atlas.PATH: load(path)  # the search reads this atlas
    found: list[list[dict[str, Any]]] = []

    def intercept(run: Any, dynamics: Any, count_: int) -> Any:
        found.append(_starts_of(run, dynamics, count_))
        raise _Measured

    original = search._from_atlas
    search._from_atlas = intercept
    options = liftsim.Options(lift_time_ladder=False, raise_smoothing=False)
    try:
        for d in population(seed, count)[shard[0]::shard[1]]:
            found.clear()
            try:
                liftsim.solve(d.subject(), d.task(), options)
            except _Measured:
                pass
            except (liftsim.InputError, liftsim.InfeasibleError):
                continue  # refused by the static check
            if found:
                out.write(json.dumps({"atlas": label, "id": d.id, "starts": found[0]}) + "\n")
                out.flush()
    finally:
        search._from_atlas = original
        atlas.lifts = load


def _choice(rows: list[dict[str, Any]], best_of: int, tried: int) -> tuple[float | None, float]:
    """The optimum the search keeps with ``best_of`` and ``tried`` starts, and its solver time."""
    solved, spent = [], 0.0
    for row in sorted(rows, key=lambda r: r["rank"])[:tried]:
        spent += row["solver_s"]
        if row["success"]:
            solved.append(row["objective"])
            if len(solved) == best_of:
                break
    return (min(solved) if solved else None), spent


def report(records: list[dict[str, Any]], tried: int = 4) -> str:
    """The side-by-side table of every atlas measured."""
    best: dict[str, float] = {}
    for r in records:
        for row in r["starts"]:
            if row["success"]:
                best[r["id"]] = min(best.get(r["id"], np.inf), row["objective"])
    labels = list(dict.fromkeys(r["atlas"] for r in records))
    lines = [f"{len(best)} lifts solved by some start; gap = optimum / lowest of any start "
             "of any atlas - 1",
             f"{'atlas, choice':28s} {'solved':>6s} {'>1 %':>5s} {'>5 %':>5s} {'mean':>6s} "
             f"{'worst':>6s} {'solver s median':>15s} {'p95':>5s}  worst lifts"]
    for label in labels:
        mine = [r for r in records if r["atlas"] == label and r["id"] in best]
        for best_of in (1, 2):
            gaps, times, worst = [], [], []
            for r in mine:
                value, spent = _choice(r["starts"], best_of, tried)
                times.append(spent)
                if value is not None:
                    gaps.append(value / best[r["id"]] - 1)
                    worst.append((gaps[-1], r["id"]))
            g = np.array(gaps) if gaps else np.zeros(1)
            names = ", ".join(f"{i} {100 * x:.0f} %" for x, i in sorted(worst)[::-1][:3])
            lines.append(f"{label + f', best of {best_of}':28s} {len(gaps):6d} "
                         f"{int(np.sum(g > 0.01)):5d} {int(np.sum(g > 0.05)):5d} "
                         f"{100 * g.mean():5.1f}% {100 * g.max():5.0f}% "
                         f"{np.median(times):15.2f} {np.percentile(times, 95):5.2f}  {names}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--count", type=int, default=50, help="draws (twins come on top)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--atlas", action="append", default=[], metavar="LABEL=PATH",
                   help="an atlas file to measure (repeatable; default: the installed one)")
    p.add_argument("--out", type=Path, default=Path("bench-optima.jsonl"))
    p.add_argument("--shard", default="0/1", metavar="I/N",
                   help="measure every N-th lift from the I-th (default 0/1: all); run N "
                        "processes and --report-only their files put together")
    p.add_argument("--report-only", type=Path, metavar="FILE")
    args = p.parse_args(argv)
    if args.report_only is not None:
        print(report([json.loads(line) for line in args.report_only.open()]))
        return 0
    atlases = [tuple(a.split("=", 1)) for a in args.atlas] or [("installed", str(atlas.PATH))]
    index, _, parts = args.shard.partition("/")
    shard = (int(index), int(parts or 1))
    with args.out.open("w") as out:
        for label, path in atlases:
            measure(label, Path(path), args.seed, args.count, out, shard)
    print(report([json.loads(line) for line in args.out.open()]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
