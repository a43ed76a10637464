"""Build the atlas of solved lifts, :mod:`liftsim.ocp.strategy.atlas`.

Run ``python -m liftsim.sweep.atlas_build [--count 300] [--path PATH] [--time-limit S]
[--best-of 4] [--refresh]``.

A path other than the installed atlas's builds a new atlas whose solves start
from the installed one (each lift's nearest lifts), which is how the atlas is
rebuilt after a change of the defaults (session 13: the jerk-change weight 30):
``--count 600 --time-limit 12`` into a new file, then copied over
``atlas.json``.

The atlas's lifts are the 16 of :func:`grid` (the only ones without a table)
and draws from the working population with
:func:`liftsim.sweep.population.draw` under :data:`SEED`, which the population
benchmark never uses, so the benchmark measures lifts the atlas has not seen.
Each is solved with liftsim's defaults but :data:`BEST_OF`, in order, starting from the atlas
built so far (the first ones from the entries already in the file, or cold),
and kept when it succeeds with the body and balance checks of
:mod:`liftsim.analysis.plausibility` met (a box through the legs should not
seed others; a joint that turns once more than the smoothness check allows
still gives a good order of contacts). The file is written after every kept
lift, so an interrupted build resumes where it stopped.

Polishing (session 16): ``--refresh`` with the default ``--best-of 4`` solves
each installed lift again from its four best-ranked atlas starts (its own
entry among them) and keeps the lowest optimum; copied over ``atlas.json`` and
run again, each pass lets a better motion found for one lift seed its
neighbours. The shipped atlas has had three passes (about 10 minutes each with
two processes). Measured with ``benchmarks/bench_optima.py``: see
``docs/population.md``.

Kept apart from the atlas itself, which the solver reads: building it needs
the solver and the population sampler.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from liftsim.analysis.plausibility import check
from liftsim.errors import LiftsimError
from liftsim.ocp.strategy import atlas
from liftsim.ocp.strategy.solve import solve
from liftsim.options import Options
from liftsim.subject import Subject
from liftsim.sweep.population import Draw, draw
from liftsim.task import Posture, Table, Task

#: The atlas's own sample; the benchmark draws under other seeds.
SEED = 20261221
#: ``Options.atlas_best_of`` of the atlas's own solves: an entry is a start for
#: many lifts, so it is the lowest optimum of its four best-ranked starts, not
#: the first found (session 16: a first-found entry that carried the box up to
#: 1.75 m and down onto a 1.12 m table led its neighbours to optima twice the
#: best).
BEST_OF = 4


#: The grid's subjects: the paper's (1.80 m, 96.8 kg) and the median woman of
#: ANSUR II (1.626 m, 66.8 kg), each with the paper's strengths.
GRID_SUBJECTS = {"paper-subject": (1.8, 96.8), "median-woman": (1.626, 66.8)}
#: The grid's open tables' top heights [m] (front edge 0.35 m), None for no table.
GRID_TABLES = (0.75, 1.05, 1.37, None)
#: The grid's loads [kg].
GRID_LOADS = (15.0, 5.0)


@dataclass(frozen=True)
class GridLift:
    """A lift of the atlas's grid: a 0.3 m box from (0.45, 0.15) m in 2.6 s.

    Onto an open table with its front edge at 0.35 m (the box's centre 0.55 m
    out, resting on the top), or with no table to (0.55, 1.52) m.

    Attributes:
        id: its atlas name, ``paper-subject_table1.05_load15``
        height: stature [m]
        mass: body mass [kg]
        table_top: the table's top height [m], or None
        load: box mass [kg]
    """

    id: str
    height: float
    mass: float
    table_top: float | None
    load: float

    def subject(self) -> Subject:
        """Who lifts: height and mass, the paper's strengths."""
        return Subject(height=self.height, mass=self.mass)

    def task(self) -> Task:
        """The lift."""
        table = None if self.table_top is None else Table(
            front_edge_x=0.35, top_height=self.table_top, open_below=True)
        end_z = 1.52 if self.table_top is None else self.table_top + 0.15
        return Task(load=self.load, box_width=0.3, box_height=0.3, duration=2.6, table=table,
                    start=Posture(box_center=(0.45, 0.15)),
                    end=Posture(box_center=(0.55, end_z)))

    def description(self) -> str:
        """One line: who lifts what onto which table."""
        where = "no table" if self.table_top is None else f"an open table {self.table_top} m"
        return (f"{self.id}: {self.height:.3f} m {self.mass:.1f} kg; {self.load:g} kg box "
                f"onto {where} in 2.6 s")


def grid() -> list[GridLift]:
    """The atlas's 16 grid lifts, the only ones without a table."""
    return [GridLift(f"{who}_table{'none' if top is None else top}_load{load:g}", h, m, top,
                     load)
            for who, (h, m) in GRID_SUBJECTS.items() for top in GRID_TABLES
            for load in GRID_LOADS]


def _entry_of(d: Draw | GridLift, options: Options) -> tuple[dict | None, str]:
    """Solve one draw; its atlas entry (None when it is not kept) and a line saying why."""
    try:
        sol = solve(d.subject(), d.task(), options)
    except LiftsimError as exc:
        return None, f"refused: {exc}"
    its = sum(s.iterations for s in sol.stages)
    line = f"{sol.status}, effort {sol.effort:.3f}, {its} iterations"
    if not sol.success:
        return None, line
    verdict = check(sol)
    broken = [name for name in verdict.failed if name != "smooth"]
    if broken:
        return None, line + f", implausible ({', '.join(broken)})"
    if verdict.failed:
        line += " (kept; not smooth)"
    box = sol.box_center
    weakest = min(d.subject().strength_multiplier.as_array())
    feats = atlas.features(d.height, d.mass, d.task(), box[0], box[-1], weakest=weakest)
    return atlas.entry(d.id, atlas.table_kind(d.task().table), feats, sol.q,
                       sol.jerk), line


def build(count: int, path: Path = atlas.PATH, progress: Callable[[str], None] = print,
          options: Options | None = None, only: frozenset[str] | None = None) -> Path:
    """Solve :func:`grid` and the first ``count`` draws of :data:`SEED`; write the kept ones.

    Entries already in ``path`` under the same names are kept and not solved
    again (a rebuild after a model change starts from an empty file).

    Args:
        count: draws to try
        path: the atlas file
        progress: called with one line per draw
        options: the solve options (default: liftsim's defaults but
            ``atlas_best_of`` = :data:`BEST_OF`)
        only: solve only the lifts of these names (``--refresh``: the installed
            atlas's, each starting from its own entry; minutes instead of the
            hour the draws that are not kept cost)
    """
    options = options or Options(atlas_best_of=BEST_OF)
    entries: dict[str, dict] = {}
    if path.exists():
        data = json.loads(path.read_text())
        if data.get("format") == atlas.FORMAT:
            entries = {e["name"]: e for e in data["lifts"]}
    seen = set(entries)
    for d in [*grid(), *draw(SEED, count)]:
        if d.id in seen or (only is not None and d.id not in only):
            continue
        start = time.perf_counter()
        entry, line = _entry_of(d, options)
        progress(f"{d.id} {d.description()}: {line} ({time.perf_counter() - start:.1f} s)")
        if entry is None:
            continue
        entries[d.id] = entry
        _write(path, list(entries.values()))
    _write(path, list(entries.values()))
    return path


def _write(path: Path, entries: list[dict]) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps({"format": atlas.FORMAT, "lifts": entries},
                              separators=(",", ":")))
    tmp.replace(path)
    atlas.lifts.cache_clear()  # the next solve starts from the atlas as it is now


def main(argv: list[str] | None = None) -> int:
    """The command line: ``--count``, ``--path``, ``--time-limit``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=300, help="draws to try (default 300)")
    parser.add_argument("--path", type=Path, default=atlas.PATH, help="the atlas file")
    parser.add_argument("--time-limit", type=float, default=None,
                        help="Options.time_limit of each solve [s] (default: none)")
    parser.add_argument("--best-of", type=int, default=BEST_OF,
                        help="Options.atlas_best_of of each solve: keep the lowest optimum of "
                             f"this many atlas starts that solve (default {BEST_OF})")
    parser.add_argument("--refresh", action="store_true",
                        help="re-solve only the installed atlas's lifts (into --path, which "
                             "must then be another file), after a small change of the "
                             "formulation")
    args = parser.parse_args(argv)
    only = None
    if args.refresh:
        if args.path.resolve() == atlas.PATH.resolve():
            parser.error("--refresh writes a new file: give --path")
        only = frozenset(lift.name for lift in atlas.lifts())
    options = Options(time_limit=args.time_limit, atlas_best_of=args.best_of)
    build(args.count, args.path, options=options, only=only)
    return 0


if __name__ == "__main__":
    sys.exit(main())
