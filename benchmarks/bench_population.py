"""Population benchmark (issue 19, item 1): everyday lifts across the working population.

A seeded sample of lifts (:mod:`liftsim.sweep.population`: ANSUR II statures,
BMI 20-30, 2-25 kg boxes from the floor or a pallet onto open or closed tables,
1.5-4 s, one subject in five with a weakened joint; every 4th draw with a lighter
and a faster twin) is solved from defaults, each lift in a fresh process as a
user runs it, by the working tree and/or a baseline revision side by side.

Usage::

    python benchmarks/bench_population.py --count 200 --out /work/bench-pop
    python benchmarks/bench_population.py --count 3 --trees new,baseline --out /tmp/pop
    python benchmarks/bench_population.py --resume --out /work/bench-pop   # go on
    python benchmarks/bench_population.py --report-only /work/bench-pop    # print again

Results stream to ``OUT/<tree>/results.jsonl`` (one line per lift; each lift's
``solution.json``, model and log in ``OUT/<tree>/<id>/``); the report is printed
and written to ``OUT/report.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import population_runner
from population_runner import REPO, Tree, export_revision, report, run_all, warm_up
from population_worker import OPTIONS_ENV

from liftsim.sweep.population import population

DEFAULT_SEED = 19  # the number: any fixed seed will do


def _parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--count", type=int, default=50, help="draws (twins come on top; default 50)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"default {DEFAULT_SEED}")
    p.add_argument("--time-limit", type=float, default=10.0,
                   help="Options(time_limit=...) of each solve [s] (default 10)")
    p.add_argument("--hard-limit", type=float, default=None,
                   help="kill a worker after this wall time [s] (default 3 x limit + 30)")
    p.add_argument("--trees", default="new,baseline",
                   help="comma-separated: new (the working tree) and/or baseline")
    p.add_argument("--baseline", default="ca13356", help="git revision of the baseline")
    p.add_argument("--jobs", type=int, default=1,
                   help="workers at once (default 1: the times are cleaner)")
    p.add_argument("--out", type=Path, default=Path("bench-population-out"))
    p.add_argument("--resume", action="store_true",
                   help="skip lifts whose result is already in OUT/<tree>/results.jsonl")
    p.add_argument("--cache-dir", type=Path, default=None,
                   help="kernel cache per tree under this folder (default: the user's cache, "
                        "as a user runs liftsim)")
    p.add_argument("--warmup", type=int, default=6,
                   help="draws solved first per tree, untimed and not counted, to build the "
                        "kernel cache (default 6; 0: none)")
    p.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                   help="an Options field for every solve of every tree, e.g. jerk_weight=60 "
                        "(repeatable; the value is read as JSON, else as text)")
    p.add_argument("--checker", type=Path, default=population_runner.PLAUSIBILITY,
                   help="the independent plausibility_check.py (default: shared/tools/ "
                        "beside the repository); the run stops if it is missing")
    p.add_argument("--report-only", type=Path, metavar="DIR",
                   help="print the report of saved results and exit")
    return p.parse_args(argv)


def _options(pairs: list[str]) -> dict[str, Any]:
    """``--option NAME=VALUE`` pairs as a dict (values as JSON where they parse)."""
    out: dict[str, Any] = {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        if not sep or not name.strip():
            sys.exit(f"--option: NAME=VALUE, not {pair!r}")
        try:
            out[name.strip()] = json.loads(text)
        except json.JSONDecodeError:
            out[name.strip()] = text
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (or re-print a report); returns the exit code."""
    args = _parse(argv)
    if args.report_only is not None:
        return _report(args.report_only)
    if not args.checker.is_file():
        # Without it every solved lift's verdict would read "-", which looks like a result.
        sys.exit(f"--checker: no plausibility checker at {args.checker}; pass its path")
    population_runner.PLAUSIBILITY = args.checker.resolve()
    names = [n.strip() for n in args.trees.split(",") if n.strip()]
    if not names or set(names) - {"new", "baseline"}:
        sys.exit(f"--trees: new and/or baseline, not {args.trees!r}")
    out = args.out.resolve()
    run_file = out / "run.json"
    options = _options(args.option)
    meta = {"seed": args.seed, "count": args.count, "time_limit": args.time_limit,
            "options": options}
    # The workers inherit the environment (population_worker.OPTIONS_ENV).
    os.environ[OPTIONS_ENV] = json.dumps(options)
    if run_file.is_file():
        old = json.loads(run_file.read_text())
        if not args.resume:
            sys.exit(f"{out} holds a run already: --resume to go on, or another --out")
        clash = {k: (old.get(k), v) for k, v in meta.items() if old.get(k) != v}
        if clash:
            sys.exit(f"--resume with other settings than the saved run: {clash}")
    trees = []
    for name in names:
        if name == "new":
            trees.append(Tree("new", REPO, "working tree"))
        else:
            trees.append(export_revision(args.baseline, out / "trees"))
    out.mkdir(parents=True, exist_ok=True)
    saved = json.loads(run_file.read_text()) if run_file.is_file() else {}
    labels = saved.get("labels", {}) | {t.name: t.label for t in trees}
    run_file.write_text(json.dumps(meta | {"jobs": args.jobs, "labels": labels,
                                           "started": saved.get("started", time.ctime())},
                                   indent=1))
    hard = args.hard_limit if args.hard_limit is not None else 3 * args.time_limit + 30
    draws = population(args.seed, args.count)
    print(f"{len(draws)} lifts ({args.count} draws and their twins) x {len(trees)} tree(s): "
          + ", ".join(f"{t.name} = {t.label} ({t.path})" for t in trees), flush=True)
    cache = args.cache_dir.resolve() if args.cache_dir else None

    def echo(line: str) -> None:
        print(line, flush=True)

    # Open and closed tables, floor and pallet, twins: the shapes the run will need.
    warm_up(draws[:args.warmup], trees, out, cache_dir=cache, echo=echo)
    run_all(draws, trees, out, args.time_limit, hard, jobs=args.jobs, resume=args.resume,
            cache_dir=cache, echo=echo)
    return _report(out)


def _report(out: Path) -> int:
    print(report(out))
    (out / "report.md").write_text(report(out, markdown=True))
    print(f"(markdown: {out / 'report.md'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
