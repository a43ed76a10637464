"""A small built-in library of solved lifts, to start a new task from the nearest one.

A cold solve spends most of its iterations finding the order of contacts (box
in front of the table edge, then above it; box in front of the knee or not).
A solved lift of a similar task already has that order: started from its motion
(resampled to the new grid and lift time), the solve reads the mode schedule
off it and needs a third of the iterations (:func:`liftsim.ocp.solve.solve`
with ``initial_guess="library"``).

The library (``lifts.json`` beside this module) holds the motions of a grid of
floor-to-table lifts: two subjects (the paper's, and a median woman), four
tables (none, 0.75, 1.05 and 1.37 m) and two loads (5 and 15 kg), each solved
cold with liftsim's defaults at N = 50. :func:`nearest` picks the entry whose
task is closest, in the scaled distance of :data:`SCALES`, among the entries
with a table when the task has one (and without when not).

Rebuild it after a change to the model or the defaults (a few minutes; see
:mod:`liftsim.ocp.library_build`)::

    python -m liftsim.ocp.library_build
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from liftsim.errors import LiftsimError

PATH = Path(__file__).with_name("lifts.json")
FORMAT = 1
#: Scale of each feature in the distance [its unit]: a difference of one scale
#: counts as much as any other's.
SCALES: dict[str, float] = {
    "height": 0.1, "mass": 15.0, "load": 5.0, "duration": 0.5, "start_x": 0.1, "start_z": 0.1,
    "end_x": 0.1, "end_z": 0.1, "table_top": 0.2, "table_edge": 0.1,
}


@dataclass(frozen=True)
class LibraryLift:
    """One solved lift of the library: its task's features and its motion.

    Attributes:
        name: a short label, e.g. ``"paper-subject_table1.37_load15"``
        features: the task's numbers (:data:`SCALES` keys; the table ones only with a table)
        table: whether the task has a table
        time: node times [s], (N + 1,)
        q: joint angles at the nodes [rad], (N + 1, 5)
        qd: joint velocities [rad/s], (N + 1, 5)
        qdd: joint accelerations [rad/s^2], (N + 1, 5)
        jerk: jerk per interval [rad/s^3], (N, 5)
    """

    name: str
    features: dict[str, float]
    table: bool
    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray


def features(height: float, mass: float, load: float, duration: float, start_box: np.ndarray,
             end_box: np.ndarray, table: object | None) -> dict[str, float]:
    """A task's features for :func:`nearest`.

    Args:
        height: body height [m]
        mass: body mass [kg]
        load: box mass [kg]
        duration: lift time [s]
        start_box: box centre (x, z) at the start posture [m]
        end_box: box centre (x, z) at the end posture [m]
        table: the task's :class:`~liftsim.task.Table`, or None
    """
    out = {"height": height, "mass": mass, "load": load, "duration": duration,
           "start_x": float(start_box[0]), "start_z": float(start_box[1]),
           "end_x": float(end_box[0]), "end_z": float(end_box[1])}
    if table is not None:
        out["table_top"] = float(table.top_height)
        out["table_edge"] = float(table.front_edge_x)
    return out


def distance(a: dict[str, float], b: dict[str, float]) -> float:
    """Scaled distance between two tasks' features (inf when one has a table and one not)."""
    if a.keys() != b.keys():
        return math.inf
    return math.sqrt(sum(((a[k] - b[k]) / SCALES[k]) ** 2 for k in a))


@functools.lru_cache(maxsize=1)
def lifts(path: Path = PATH) -> tuple[LibraryLift, ...]:
    """The library's lifts (read once per process; empty when the file is absent)."""
    if not path.exists():
        return ()
    data = json.loads(path.read_text())
    if data.get("format") != FORMAT:
        raise LiftsimError(f"{path} has format {data.get('format')!r}, not {FORMAT}; "
                           "rebuild it with: python -m liftsim.ocp.library_build")
    return tuple(LibraryLift(name=e["name"], features=e["features"], table=e["table"],
                             **{k: np.asarray(e[k], dtype=float)
                                for k in ("time", "q", "qd", "qdd", "jerk")})
                 for e in data["lifts"])


def nearest(task_features: dict[str, float], library: tuple[LibraryLift, ...] | None = None
            ) -> tuple[LibraryLift, float] | None:
    """The library lift closest to a task, and its distance; None if none is comparable."""
    best = None
    for lift in lifts() if library is None else library:
        d = distance(task_features, lift.features)
        if math.isfinite(d) and (best is None or d < best[1]):
            best = (lift, d)
    return best
