"""Build the library of solved lifts, :mod:`liftsim.ocp.library`.

Run ``python -m liftsim.ocp.library_build [PATH]``.

Kept apart from the library itself, which the solver reads: building it needs
the solver.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from liftsim.ocp import library
from liftsim.ocp.solve import solve
from liftsim.scenario import load_scenario

#: (label, height [m], mass [kg]): the paper's subject and ANSUR II's median woman.
SUBJECTS = (("paper-subject", 1.8, 96.8), ("median-woman", 1.626, 66.8))
TABLES = (None, 0.75, 1.05, 1.37)
LOADS = (5.0, 15.0)


def build(path: Path = library.PATH, progress: Callable[[str], None] = print,
          keep: bool = True) -> Path:
    """Solve the library's lifts with the defaults and write them to ``path``.

    Each lift is solved cold; one that fails cold is solved again from the
    solved lift of the same subject nearest to it (recorded as ``warm_from``).
    With ``keep``, entries already in ``path`` are kept and only the missing
    ones are solved (a rebuild after a model change needs ``keep=False``).
    """
    base = load_scenario("paper_lift")
    old = {}
    if keep and path.exists():
        old = {e["name"]: e for e in json.loads(path.read_text()).get("lifts", [])}
    entries, solved = [], {}
    for label, height, mass in SUBJECTS:
        subject = replace(base.subject, height=height, mass=mass)
        for top in TABLES:
            for load in LOADS:
                task = replace(base.task, load=load, table=None if top is None
                               else replace(base.task.table, top_height=top))
                if top is not None:
                    end = replace(base.task.end, box_center=(0.55, top + base.task.box_height / 2))
                    task = replace(task, end=end)
                name = f"{label}_table{'none' if top is None else top}_load{load:g}"
                if name in old:
                    entries.append(old[name])
                    continue
                sol = solve(subject, task, base.options)
                warm_from = None
                if not sol.success:
                    near = _nearest_solved(solved, label, top, load)
                    if near is not None:
                        warm_from, guess = near
                        sol = solve(subject, task, base.options, initial_guess=guess)
                progress(f"{name}: {sol.summary()}"
                         + (f" (from {warm_from})" if warm_from else ""))
                if not sol.success:
                    continue
                solved[(label, top, load)] = (name, sol)
                box = sol.box_center
                entries.append({
                    "name": name, "table": top is not None, "warm_from": warm_from,
                    "features": library.features(height, mass, load, task.duration, box[0],
                                                 box[-1], task.table),
                    **{k: np.round(getattr(sol, k), 9).tolist()
                       for k in ("time", "q", "qd", "qdd", "jerk")}})
    path.write_text(json.dumps({"format": library.FORMAT, "lifts": entries}, separators=(",", ":")))
    library.lifts.cache_clear()
    return path


def _nearest_solved(solved: dict, label: str, top: float | None, load: float
                    ) -> tuple[str, object] | None:
    """The solved lift of the same subject with the nearest table, then load."""
    if top is None:
        return None
    same = [(abs(t - top), abs(ld - load), value) for (lb, t, ld), value in solved.items()
            if lb == label and t is not None]
    return min(same, key=lambda item: item[:2])[2] if same else None


if __name__ == "__main__":
    build(Path(sys.argv[1]) if len(sys.argv) > 1 else library.PATH)
