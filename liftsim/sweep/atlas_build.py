"""Build the atlas of solved lifts, :mod:`liftsim.ocp.strategy.atlas`.

Run ``python -m liftsim.sweep.atlas_build [--count 300] [--path PATH] [--time-limit S]``.

A path other than the installed atlas's builds a new atlas whose solves start
from the installed one (each draw's nearest lifts), which is how the atlas was
rebuilt at jerk weight 100: ``--count 600 --time-limit 12`` into a new file,
then copied over ``atlas.json``. The 16 grid lifts of the old file (the only
ones without a table) are not draws of :data:`SEED`: they were carried over and
solved again at 100 from their tasks, which their stored features give
exactly (the paper's subject and the median woman, a 0.3 m box).

The atlas's lifts are drawn from the working population with
:func:`liftsim.sweep.population.draw` under :data:`SEED`, which the population
benchmark never uses, so the benchmark measures lifts the atlas has not seen.
Each is solved with liftsim's defaults, in draw order, starting from the atlas
built so far (the first ones from the entries already in the file, or cold),
and kept when it succeeds with the body and balance checks of
:mod:`liftsim.analysis.plausibility` met (a box through the legs should not
seed others; a joint that turns once more than the smoothness check allows
still gives a good order of contacts). The file is written after every kept
lift, so an interrupted build resumes where it stopped.

Kept apart from the atlas itself, which the solver reads: building it needs
the solver and the population sampler.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

from liftsim.analysis.plausibility import check
from liftsim.errors import LiftsimError
from liftsim.ocp.strategy import atlas
from liftsim.ocp.strategy.solve import solve
from liftsim.options import Options
from liftsim.sweep.population import Draw, draw

#: The atlas's own sample; the benchmark draws under other seeds.
SEED = 20261221


def _entry_of(d: Draw, options: Options) -> tuple[dict | None, str]:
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
          options: Options | None = None) -> Path:
    """Solve the first ``count`` draws of :data:`SEED` and write the kept ones to ``path``.

    Entries already in ``path`` under the same names are kept and not solved
    again (a rebuild after a model change starts from an empty file).

    Args:
        count: draws to try
        path: the atlas file
        progress: called with one line per draw
        options: the solve options (default: liftsim's defaults)
    """
    options = options or Options()
    entries: dict[str, dict] = {}
    if path.exists():
        data = json.loads(path.read_text())
        if data.get("format") == atlas.FORMAT:
            entries = {e["name"]: e for e in data["lifts"]}
    seen = set(entries)
    for d in draw(SEED, count):
        if d.id in seen:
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
    args = parser.parse_args(argv)
    build(args.count, args.path, options=Options(time_limit=args.time_limit))
    return 0


if __name__ == "__main__":
    sys.exit(main())
