"""The atlas: solved lifts shipped with the package, to start a new task from the nearest one.

A cold solve spends most of its iterations finding the order of contacts (box
under the table top, in front of its edge, then above it; box in front of the
knee or not). A solved lift of a similar task already has that order. Started
from its motion, stretched to the new lift time and bent to meet the new end
postures (:func:`start_motion`), a solve reads the mode schedule off it and
needs a few tens of iterations (:func:`liftsim.ocp.strategy.solve.solve`).

The atlas (``atlas.json`` beside this module) holds lifts drawn across the
working population (:mod:`liftsim.sweep.population`: women and men of the 5th
to 95th height percentile, loads 2-25 kg, boxes on the floor or a pallet,
tables of 0.5-0.8 of stature, open or closed, lift times 1.5-4 s, some weak
joints), each solved with liftsim's defaults. Its draws come from a seed of
their own, never the benchmark's. An entry is stored compactly: its task's
features, its start posture and its jerks; the motion, which starts at rest,
follows exactly from them (:mod:`liftsim.ocp.formulation.motion`).

Tasks are compared in features scaled by stature (:data:`SCALES`), since two
people of different size lift a box placed at the same fraction of their
height with nearly the same joint angles. Entries whose table differs in kind
(none, open below, closed) are further away by :data:`KIND_PENALTY`.

Rebuild after a change to the model or the defaults (see
:mod:`liftsim.sweep.atlas_build`)::

    python -m liftsim.sweep.atlas_build
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from liftsim.errors import LiftsimError
from liftsim.ocp.formulation.motion import advance, sample

PATH = Path(__file__).with_name("atlas.json")
FORMAT = 2
#: Scale of each feature in the distance: a difference of one scale counts as
#: much as any other's. Positions are fractions of stature [-] (0.03 is 5 cm
#: for a 1.7 m person), ``load`` a fraction of body mass, ``duration`` in s,
#: ``weakest`` the smallest strength multiplier.
SCALES: dict[str, float] = {
    "start_x": 0.03, "start_z": 0.03, "end_x": 0.03, "end_z": 0.03,
    "table_top": 0.03, "table_edge": 0.03, "box_width": 0.04, "box_height": 0.04,
    "load": 0.08, "duration": 0.6, "weakest": 0.25,
}
#: Added distance when the table differs in kind (none, open below, closed).
KIND_PENALTY = 6.0


@dataclass(frozen=True)
class AtlasLift:
    """One solved lift of the atlas: its task's features and its motion.

    Attributes:
        name: a short label, e.g. ``"a017"``
        features: the task's numbers (:data:`SCALES` keys; the table ones only with a table)
        kind: ``"none"``, ``"open"`` or ``"closed"``: the table's kind
        time: node times [s], (N + 1,)
        q: joint angles at the nodes [rad], (N + 1, 5)
        qd: joint velocities [rad/s], (N + 1, 5)
        qdd: joint accelerations [rad/s^2], (N + 1, 5)
        jerk: jerk per interval [rad/s^3], (N, 5)
    """

    name: str
    features: dict[str, float]
    kind: str
    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray


def table_kind(table: object | None) -> str:
    """``"none"``, ``"open"`` or ``"closed"`` for a :class:`~liftsim.task.Table` or None."""
    if table is None:
        return "none"
    return "open" if table.open_below else "closed"


def features(height: float, mass: float, task: object, start_box: np.ndarray,
             end_box: np.ndarray, weakest: float = 1.0) -> dict[str, float]:
    """A task's features for :func:`nearest`.

    Args:
        height: stature [m]
        mass: body mass [kg]
        task: the :class:`~liftsim.task.Task`
        start_box: box centre (x, z) at the start posture [m]
        end_box: box centre (x, z) at the end posture [m]
        weakest: the smallest strength multiplier of the subject [-]
    """
    out = {"start_x": float(start_box[0]) / height, "start_z": float(start_box[1]) / height,
           "end_x": float(end_box[0]) / height, "end_z": float(end_box[1]) / height,
           "box_width": task.box_width / height, "box_height": task.box_height / height,
           "load": task.load / mass, "duration": task.duration, "weakest": weakest}
    if task.table is not None:
        out["table_top"] = task.table.top_height / height
        out["table_edge"] = task.table.front_edge_x / height
    return out


def distance(a: dict[str, float], b: dict[str, float], kind_a: str = "", kind_b: str = ""
             ) -> float:
    """Scaled distance between two tasks' features (inf when one has a table and one not)."""
    if a.keys() != b.keys():
        return math.inf
    d = math.sqrt(sum(((a[k] - b[k]) / SCALES[k]) ** 2 for k in a))
    return d + (KIND_PENALTY if kind_a != kind_b else 0.0)


def _entries(entries: list[dict]) -> list[AtlasLift]:
    """Atlas entries with their motions, integrated from rest for all lifts of a grid at once.

    A lift's motion follows from its start posture and jerks; integrating the
    entries one by one cost 0.16 s per process, on every first solve.
    """
    out: list[AtlasLift | None] = [None] * len(entries)
    by_size: dict[int, list[int]] = {}
    for i, e in enumerate(entries):
        by_size.setdefault(len(e["jerk"]), []).append(i)
    for n, members in by_size.items():
        jerk = np.array([entries[i]["jerk"] for i in members], dtype=float)  # (lifts, n, 5)
        duration = np.array([entries[i]["features"]["duration"] for i in members])
        h = (duration / n)[:, None]
        q = np.zeros((len(members), n + 1, jerk.shape[2]))
        qd, qdd = np.zeros_like(q), np.zeros_like(q)
        q[:, 0] = [entries[i]["q0"] for i in members]
        for k in range(n):  # the motion is exact for piecewise-constant jerk
            q[:, k + 1], qd[:, k + 1], qdd[:, k + 1] = advance(q[:, k], qd[:, k], qdd[:, k],
                                                               jerk[:, k], h)
        for row, i in enumerate(members):
            e = entries[i]
            out[i] = AtlasLift(e["name"], e["features"], e["kind"],
                               np.linspace(0.0, duration[row], n + 1), q[row], qd[row],
                               qdd[row], jerk[row])
    return out


@functools.lru_cache(maxsize=4)
def lifts(path: Path = PATH) -> tuple[AtlasLift, ...]:
    """The atlas's lifts (read once per process; empty when the file is absent)."""
    if not path.exists():
        return ()
    data = json.loads(path.read_text())
    if data.get("format") != FORMAT:
        raise LiftsimError(f"{path} has format {data.get('format')!r}, not {FORMAT}; "
                           "rebuild it with: python -m liftsim.sweep.atlas_build")
    return tuple(_entries(data["lifts"]))


def entry(name: str, kind: str, task_features: dict[str, float], q: np.ndarray,
          jerk: np.ndarray, digits: int = 4) -> dict:
    """A solved lift as an atlas entry (what :func:`lifts` reads back).

    Args:
        name: its label
        kind: its table's kind (:func:`table_kind`)
        task_features: :func:`features` of its task (the grid is uniform over
            its ``duration``)
        q: node angles [rad], (N + 1, 5); only the first row is kept
        jerk: interval jerks [rad/s^3], (N, 5)
        digits: significant digits kept of the jerks (4 moves the end posture by
            under 1e-3 rad, which :func:`start_motion` bends away anyway)
    """
    rounded = [[float(f"{v:.{digits}g}") for v in row] for row in np.asarray(jerk)]
    return {"name": name, "kind": kind,
            "features": {k: round(v, 5) for k, v in task_features.items()},
            "q0": [round(float(v), 6) for v in q[0]], "jerk": rounded}


def nearest(task_features: dict[str, float], kind: str, count: int = 1,
            atlas: tuple[AtlasLift, ...] | None = None) -> list[tuple[AtlasLift, float]]:
    """The ``count`` atlas lifts closest to a task, nearest first, with their distances."""
    found = []
    for lift in lifts() if atlas is None else atlas:
        d = distance(task_features, lift.features, kind, lift.kind)
        if math.isfinite(d):
            found.append((d, lift.name, lift))
    found.sort(key=lambda item: item[:2])
    return [(lift, d) for d, _, lift in found[:count]]


def start_motion(time: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                 jerk: np.ndarray, q0: np.ndarray, q1: np.ndarray, duration: float, n: int
                 ) -> tuple[np.ndarray, ...]:
    """A known motion stretched to ``duration`` on ``n`` intervals and bent to meet q0 and q1.

    The stretched motion keeps its order of contacts; the differences between its
    end postures and the task's are blended in by a rest-to-rest quintic, so the
    start meets the fixed ends at rest without a jump at the first or last node.

    Args:
        time: the known motion's node times [s]
        q: its node angles [rad], (N + 1, 5)
        qd: its node velocities [rad/s]
        qdd: its node accelerations [rad/s^2]
        jerk: its interval jerks [rad/s^3], (N, 5)
        q0: the task's start posture [rad]
        q1: the task's end posture [rad]
        duration: the task's lift time [s]
        n: intervals of the new grid

    Returns:
        (q, qd, qdd, jerk) on the new grid.
    """
    scale = time[-1] / duration
    t_new = np.linspace(0.0, duration, n + 1)
    q_, qd_, qdd_ = sample(time, q, qd, qdd, jerk, t_new * scale)
    qd_, qdd_ = qd_ * scale, qdd_ * scale**2
    s = t_new / duration
    blend = (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None]
    dblend = ((30 * s**2 - 60 * s**3 + 30 * s**4) / duration)[:, None]
    ddblend = ((60 * s - 180 * s**2 + 120 * s**3) / duration**2)[:, None]
    d0, d1 = q0 - q[0], q1 - q[-1]
    q_ = q_ + d0 + blend * (d1 - d0)
    qd_ = qd_ + dblend * (d1 - d0)
    qdd_ = qdd_ + ddblend * (d1 - d0)
    jerk_ = np.diff(qdd_, axis=0) / np.diff(t_new)[:, None]
    return q_, qd_, qdd_, jerk_
