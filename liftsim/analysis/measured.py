"""A measured lift: load it, resample it, compare a prediction with it, build its task.

A measured lift is five segment angles over time in the paper's convention
(:mod:`liftsim.angles`), optionally with the sagittal positions of the ankle,
knee, hip, shoulder, elbow and wrist. Angles from markers, and angles read
from a file, are put on the branch liftsim uses itself: each segment's first
sample is the chained sum of joint angles in (-180, 180] deg (what
:func:`~liftsim.angles.joint_to_segment_deg` gives), and ``np.unwrap`` keeps the
rest continuous.

CSV files (:func:`load_measured_csv`, :func:`write_measured_csv`) hold a time
column and either the five angles or the landmark positions; the accepted
column names are listed in :data:`ANGLE_COLUMNS` and :func:`load_measured_csv`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from liftsim._validation import read_text_file
from liftsim.analysis.derived import derived
from liftsim.body.angles import joint_to_segment_deg, segment_deg_to_joint
from liftsim.body.anthropometry import GRIP_ALONG_HAND
from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import JOINT_NAMES, POINT_NAMES, model_for
from liftsim.errors import InputError
from liftsim.task import Posture, Table, Task

#: The paper's segments, in the order of every segment-angle vector.
SEGMENT_LABELS: tuple[str, ...] = ("lower_leg", "upper_leg", "trunk", "upper_arm", "forearm")
#: The landmarks of a measured lift; segment i points from MARKERS[i] to MARKERS[i + 1].
MARKERS: tuple[str, ...] = ("ankle", "knee", "hip", "shoulder", "elbow", "wrist")
#: Durations that differ by less than this fraction are taken as equal [-].
DURATION_RTOL = 1e-9


def canonical_angles(angles_deg: np.ndarray) -> np.ndarray:
    """Make segment-angle series continuous and put them on liftsim's branch.

    Args:
        angles_deg: segment angles, one row per instant, any branch mod 360 [deg]

    Returns:
        The same angles, unwrapped along time, each column shifted by whole turns
        so that its first value equals :func:`joint_to_segment_deg` of the first
        posture's joint angles [deg].
    """
    angles = np.unwrap(np.asarray(angles_deg, dtype=float), period=360.0, axis=0)
    first = joint_to_segment_deg(segment_deg_to_joint(angles[0]))
    return angles + 360.0 * np.round((first - angles[0]) / 360.0)


def angles_from_markers(positions: np.ndarray) -> np.ndarray:
    """Segment angles from the sagittal positions of the six landmarks.

    Args:
        positions: (n, 6, 2) positions (x forward, z up) of :data:`MARKERS` [m]

    Returns:
        (n, 5) segment angles with the forward horizontal, via atan2 and
        :func:`canonical_angles` [deg].

    Raises:
        InputError: two neighbouring landmarks coincide.
    """
    step = np.diff(np.asarray(positions, dtype=float), axis=1)
    short = np.argwhere(np.hypot(step[..., 0], step[..., 1]) < 1e-6)
    if short.size:  # atan2(0, 0) = 0 would pass for an angle
        row, seg = (int(i) for i in short[0])
        raise InputError("measured.joint_positions", positions[row, seg].tolist(),
                         "distinct landmarks (segments longer than 1 um)",
                         hint=f"{MARKERS[seg]} and {MARKERS[seg + 1]} coincide at row {row}")
    return canonical_angles(np.degrees(np.arctan2(step[..., 1], step[..., 0])))


def _array(field: str, value: Any, shape: tuple[int | None, ...], what: str) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(field, value, what) from None
    if array.ndim != len(shape) or any(s is not None and s != a for s, a in
                                       zip(shape, array.shape, strict=True)):
        raise InputError(field, f"an array of shape {array.shape}", what)
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        raise InputError(field, float(array[tuple(bad[0])]), f"{what}, all finite",
                         hint=f"first bad value at row {int(bad[0][0])}")
    array.setflags(write=False)  # frozen all the way down
    return array


@dataclass(frozen=True, eq=False)
class MeasuredLift:
    """A lift as measured.

    Args:
        time: sample instants, strictly increasing; need not start at 0 [s]
        segment_angles_deg: (n, 5) the paper's segment angles (lower leg, upper
            leg, trunk, upper arm, forearm) with the forward horizontal [deg]
        joint_positions: optional (n, 6, 2) positions (x forward, z up) of the
            ankle, knee, hip, shoulder, elbow and wrist [m]; kept for stick
            figures, not checked against the angles
        name: a label for plots and tables
    """

    time: np.ndarray
    segment_angles_deg: np.ndarray
    joint_positions: np.ndarray | None = None
    name: str = "measured"

    def __post_init__(self) -> None:
        time = _array("measured.time", self.time, (None,), "a 1-D array of at least 2 instants")
        if time.size < 2:
            raise InputError("measured.time", time.tolist(), "at least 2 instants")
        steps = np.diff(time)
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0))
            raise InputError("measured.time", float(time[k + 1]), "strictly increasing instants",
                             hint=f"row {k + 1} is not after row {k} ({time[k]!r} s)")
        n = time.size
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "segment_angles_deg", _array(
            "measured.segment_angles_deg", self.segment_angles_deg, (n, 5),
            f"an ({n}, 5) array: one row per instant, five segment angles [deg]"))
        if self.joint_positions is not None:
            object.__setattr__(self, "joint_positions", _array(
                "measured.joint_positions", self.joint_positions, (n, 6, 2),
                f"an ({n}, 6, 2) array: (x, z) of {', '.join(MARKERS)} per instant [m]"))

    @classmethod
    def from_markers(cls, time: np.ndarray, joint_positions: np.ndarray,
                     name: str = "measured") -> MeasuredLift:
        """Build a measured lift from landmark positions, see :func:`angles_from_markers`."""
        positions = _array("measured.joint_positions", joint_positions, (None, 6, 2),
                           f"an (n, 6, 2) array: (x, z) of {', '.join(MARKERS)} [m]")
        return cls(time, angles_from_markers(positions), positions, name)

    @property
    def duration(self) -> float:
        """Time from the first to the last sample [s]."""
        return float(self.time[-1] - self.time[0])

    @property
    def joint_angles_rad(self) -> np.ndarray:
        """URDF joint angles (ankle, knee, hip, shoulder, elbow), (n, 5) [rad]."""
        return segment_deg_to_joint(self.segment_angles_deg)


def resample(measured: MeasuredLift, times: np.ndarray) -> MeasuredLift:
    """Interpolate a measured lift linearly onto other instants.

    Args:
        measured: the lift
        times: strictly increasing instants within the measured span [s]

    Returns:
        A new :class:`MeasuredLift` at ``times`` (positions too, if present).
    """
    t = _array("times", times, (None,), "a 1-D array of instants [s]")
    t0, t1 = measured.time[0], measured.time[-1]
    slack = 1e-9 * max(1.0, abs(t0), abs(t1))  # float noise from rescaled time bases
    if t.size and (t.min() < t0 - slack or t.max() > t1 + slack):
        raise InputError("times", (float(t.min()), float(t.max())),
                         f"instants within the measured span [{t0:g}, {t1:g}] s")
    t = np.clip(t, t0, t1)

    def interp(values: np.ndarray) -> np.ndarray:
        flat = values.reshape(len(measured.time), -1)
        out = np.column_stack([np.interp(t, measured.time, col) for col in flat.T])
        return out.reshape((t.size, *values.shape[1:]))

    positions = measured.joint_positions
    return MeasuredLift(t, interp(measured.segment_angles_deg),
                        None if positions is None else interp(positions), measured.name)


def _pearson(a: np.ndarray, b: np.ndarray) -> float:
    da, db = a - a.mean(), b - b.mean()
    denominator = np.sqrt(np.sum(da**2) * np.sum(db**2))
    # A segment that does not move has no defined correlation.
    return float(np.sum(da * db) / denominator) if denominator > 1e-12 else float("nan")


def _scores(predicted: np.ndarray, measured: np.ndarray,
            names: tuple[str, ...]) -> tuple[dict[str, float], dict[str, float]]:
    err = measured - predicted
    rmse = {n: float(np.sqrt(np.mean(err[:, j] ** 2))) for j, n in enumerate(names)}
    corr = {n: _pearson(predicted[:, j], measured[:, j]) for j, n in enumerate(names)}
    rmse["overall"] = float(np.sqrt(np.mean(err**2)))
    values = [v for v in corr.values() if np.isfinite(v)]
    corr["overall"] = float(np.mean(values)) if values else float("nan")
    return rmse, corr


@dataclass(frozen=True, eq=False)
class Comparison:
    """A predicted lift against a measured one, on the prediction's time base.

    Attributes:
        time: the prediction's instants [s]
        phase: the same instants as a fraction of the lift's duration [-]
        predicted_deg, measured_deg: (n, 5) segment angles [deg]
        predicted_joint_deg, measured_joint_deg: (n, 5) joint angles [deg]
        rmse_deg: RMSE per segment (:data:`SEGMENT_LABELS`) and ``"overall"``
            (over every segment and instant) [deg]
        correlation: Pearson r per segment (NaN for a segment that does not
            move) and ``"overall"`` (the mean of the finite ones) [-]
        joint_rmse_deg, joint_correlation: the same per joint (JOINT_NAMES)
        predicted_duration, measured_duration: the two lift times [s]
        time_normalised: the durations differ, so both were mapped onto phase
        turns: whole turns added to each measured segment angle to match the
            prediction's branch [-]
    """

    time: np.ndarray
    phase: np.ndarray
    predicted_deg: np.ndarray
    measured_deg: np.ndarray
    predicted_joint_deg: np.ndarray
    measured_joint_deg: np.ndarray
    rmse_deg: dict[str, float]
    correlation: dict[str, float]
    joint_rmse_deg: dict[str, float]
    joint_correlation: dict[str, float]
    predicted_duration: float
    measured_duration: float
    time_normalised: bool
    turns: tuple[int, ...]

    def rows(self) -> list[dict[str, Any]]:
        """One row per segment and joint, then the overall rows (tidy, for pandas)."""
        out = []
        for kind, rmse, corr in (("segment", self.rmse_deg, self.correlation),
                                 ("joint", self.joint_rmse_deg, self.joint_correlation)):
            out += [{"kind": kind, "name": name, "rmse_deg": rmse[name],
                     "correlation": corr[name]} for name in rmse]
        return out

    def to_dict(self) -> dict[str, Any]:
        """The scores and the time mapping, JSON-ready (arrays left out)."""
        return {"rmse_deg": self.rmse_deg, "correlation": self.correlation,
                "joint_rmse_deg": self.joint_rmse_deg,
                "joint_correlation": self.joint_correlation,
                "predicted_duration": self.predicted_duration,
                "measured_duration": self.measured_duration,
                "time_normalised": self.time_normalised, "turns": list(self.turns)}

    def table(self) -> str:
        """The rows as a small fixed-width text table."""
        lines = [f"{'kind':8} {'name':10} {'RMSE [deg]':>10} {'r [-]':>7}"]
        lines += [f"{r['kind']:8} {r['name']:10} {r['rmse_deg']:10.3f} {r['correlation']:7.3f}"
                  for r in self.rows()]
        return "\n".join(lines)


def compare(solution: Any, measured: MeasuredLift, samples: int | None = None) -> Comparison:
    """Score a predicted lift against a measured one.

    The measured lift is interpolated linearly onto the prediction's instants.
    Both are put on phase, time from the start over duration: when the
    durations agree this is a plain shift of the measured clock to start at 0;
    when they differ, the measured lift is also stretched to the predicted
    duration (``time_normalised`` says which). Each measured segment angle is
    moved by whole turns to the prediction's branch before scoring.

    Args:
        solution: a :class:`~liftsim.solution.Solution`
        measured: the measured lift
        samples: None to compare at the prediction's nodes; else this many evenly
            spaced instants sampled exactly from the prediction's polynomials

    Returns:
        The :class:`Comparison`.
    """
    if samples is None:
        time, predicted, q = solution.time, solution.segment_angles_deg, solution.q
    else:
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
            raise InputError("samples", samples, "None or an integer >= 2")
        dense = solution.sample(np.linspace(solution.time[0], solution.time[-1], samples))
        time, predicted, q = dense["time"], dense["segment_angles_deg"], dense["q"]
    t_pred = float(solution.time[-1] - solution.time[0])
    phase = (time - solution.time[0]) / t_pred
    normalised = abs(measured.duration - t_pred) > DURATION_RTOL * t_pred
    # Unnormalised, shift rather than rescale, so equal clocks map exactly.
    offset = time - solution.time[0]
    at = measured.time[0] + (phase * measured.duration if normalised else offset)
    observed = resample(measured, at).segment_angles_deg
    turns = np.round(np.mean(predicted - observed, axis=0) / 360.0)
    observed = observed + 360.0 * turns
    predicted_joint, observed_joint = np.degrees(q), np.degrees(segment_deg_to_joint(observed))
    rmse, corr = _scores(predicted, observed, SEGMENT_LABELS)
    joint_rmse, joint_corr = _scores(predicted_joint, observed_joint, JOINT_NAMES)
    return Comparison(
        time=np.asarray(time), phase=phase, predicted_deg=np.asarray(predicted),
        measured_deg=observed, predicted_joint_deg=predicted_joint,
        measured_joint_deg=observed_joint, rmse_deg=rmse, correlation=corr,
        joint_rmse_deg=joint_rmse, joint_correlation=joint_corr, predicted_duration=t_pred,
        measured_duration=measured.duration, time_normalised=bool(normalised),
        turns=tuple(int(k) for k in turns))


def task_from_measured(measured: MeasuredLift, load: float, box_width: float,
                       box_height: float, table: Table | None = None,
                       tolerance: float = 0.02,
                       grip_along_hand: float = GRIP_ALONG_HAND,
                       edge_clearance: float | None = None,
                       platform_height: float = 0.0) -> Task:
    """The task a measured lift performs: its first and last postures and its duration.

    The OCP starts and ends at rest, so a measured lift that is still moving at
    its ends is predicted from rest to rest between the same postures.

    Args:
        measured: the lift
        load: box mass [kg]
        box_width: box size along x [m]
        box_height: box size along z [m]
        table: the destination table, or None
        tolerance: collision tolerance [m]
        grip_along_hand: where the box centre lies beyond the wrist [hand lengths]
        edge_clearance: room kept before the table's edge [m] (``Task.edge_clearance``)
        platform_height: how far the feet stand above the box's floor [m]

    Returns:
        A :class:`~liftsim.task.Task` with segment-angle postures.
    """
    start, end = measured.segment_angles_deg[0], measured.segment_angles_deg[-1]
    return Task(load=load, box_width=box_width, box_height=box_height,
                duration=measured.duration, table=table, tolerance=tolerance,
                grip_along_hand=grip_along_hand, edge_clearance=edge_clearance,
                platform_height=platform_height,
                start=Posture(segment_angles_deg=tuple(float(a) for a in start)),
                end=Posture(segment_angles_deg=tuple(float(a) for a in end)))


def _marker_positions(points: np.ndarray) -> np.ndarray:
    """(3, n, len(POINT_NAMES)) model points -> (n, 6, 2) landmark positions [m]."""
    cols = [POINT_NAMES.index(m) for m in MARKERS]
    return np.transpose(points[[0, 2]][:, :, cols], (1, 2, 0))


def measured_from_solution(solution: Any, samples: int | None = None,
                           name: str = "liftsim") -> MeasuredLift:
    """A measured lift made from a prediction (to test the comparison, or to export).

    Args:
        solution: a :class:`~liftsim.solution.Solution`
        samples: None for the nodes; else this many evenly spaced instants
            sampled exactly from the prediction's polynomials
        name: the label

    Returns:
        A :class:`MeasuredLift` with the prediction's segment angles and the
        positions of its ankle, knee, hip, shoulder, elbow and wrist.
    """
    if samples is None:
        # The node values themselves, not the polynomials evaluated at the nodes.
        dyn = dynamics_for(model_for(solution.subject, solution.task))
        d = derived(dyn, solution.task, solution.q, solution.qd, solution.qdd)
        time = solution.time
    else:
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
            raise InputError("samples", samples, "None or an integer >= 2")
        time = np.linspace(solution.time[0], solution.time[-1], samples)
        d = solution.sample(time)
    return MeasuredLift(np.array(time), d["segment_angles_deg"], _marker_positions(d["points"]),
                        name)


# -- CSV files ------------------------------------------------------------------------
#: Accepted names per segment-angle column (after normalisation, unit suffix removed);
#: ``segment_<joint>`` reads the CSV that :meth:`Solution.to_csv` writes.
ANGLE_COLUMNS: dict[str, tuple[str, ...]] = {
    "lower_leg": ("lower_leg", "lowerleg", "shank", "shin", "leg", "segment_ankle"),
    "upper_leg": ("upper_leg", "upperleg", "thigh", "femur", "segment_knee"),
    "trunk": ("trunk", "torso", "back", "segment_hip"),
    "upper_arm": ("upper_arm", "upperarm", "arm", "humerus", "segment_shoulder"),
    "forearm": ("forearm", "lower_arm", "lowerarm", "segment_elbow"),
}
TIME_COLUMNS = ("time", "t", "timestamp")
_UNITS = {"time": {"s": 1.0, "sec": 1.0, "ms": 1e-3},
          "angle": {"deg": 1.0, "degree": 1.0, "degrees": 1.0, "rad": 180 / math.pi},
          "marker": {"m": 1.0, "cm": 1e-2, "mm": 1e-3}}
_ALL_UNITS = {u for units in _UNITS.values() for u in units}
_DEFAULT_UNIT = {"time": "s", "angle": "deg", "marker": "m"}


def _parse_header(raw: str) -> tuple[str, str, str | None]:
    """'Trunk (deg)' -> (key 'trunk', kind 'angle', unit 'deg'); unknown -> kind ''."""
    name = re.sub(r"[\s\-.\[\]()/]+", "_", raw.strip().lower()).strip("_")
    parts = name.split("_")
    unit = parts.pop() if len(parts) > 1 and parts[-1] in _ALL_UNITS else None
    base = "_".join(parts)
    if base in TIME_COLUMNS:
        return "time", "time", unit
    for key, names in ANGLE_COLUMNS.items():
        if base in names:
            return key, "angle", unit
    marker = re.fullmatch(rf"({'|'.join(MARKERS)})_([xyz])", base)
    return (base, "marker", unit) if marker else (base, "", unit)


def _label(key: str, kind: str) -> str:
    """The canonical column name used in error fields: ``time_s``, ``trunk_deg``, ``knee_x``."""
    return {"time": "time_s", "angle": f"{key}_deg"}.get(kind, key)


def load_measured_csv(path: str | Path, name: str | None = None) -> MeasuredLift:
    """Read a measured lift from a CSV file.

    The file has a header row and one row per instant; ``#`` lines and blank
    lines are skipped; the delimiter is a comma, semicolon or tab. Headers are
    case-insensitive, spaces and brackets count as underscores, and a unit may
    end the name (``trunk_deg``, ``Trunk [rad]``, ``ankle_x_mm``, ``time_ms``).
    Other columns are ignored. Needed:

    * time: ``time_s`` (or ``time``, ``t``, ``timestamp``; s or ms)
    * either the five segment angles in the paper's convention (deg or rad):
      ``lower_leg_deg, upper_leg_deg, trunk_deg, upper_arm_deg, forearm_deg``
      (synonyms in :data:`ANGLE_COLUMNS`, e.g. ``shank``, ``thigh``, ``torso``),
    * or the sagittal positions (m, cm or mm) ``ankle_x, ankle_z, knee_x, ...,
      wrist_z`` of the six landmarks, from which the angles are computed with
      atan2; ``_y`` is read as the vertical when a file has no ``_z`` columns.

    When both are present the angles are read as given and the positions kept
    for stick figures (an incomplete set of positions is then ignored). Angles
    are unwrapped and put on liftsim's branch.

    Args:
        path: the CSV file
        name: the label; default the file's stem

    Returns:
        The :class:`MeasuredLift`.

    Raises:
        InputError: a missing or duplicated column, a cell that is not a finite
            number, too few or non-increasing instants; ``field`` names the column.
    """
    path = Path(path)
    lines = read_text_file("measured.path", path, "CSV file").splitlines()
    rows = [(k + 1, line) for k, line in enumerate(lines)
            if line.strip() and not line.lstrip().startswith("#")]
    if len(rows) < 3:
        raise InputError("measured.path", str(path), "a header row and at least 2 data rows")
    header = rows[0][1]
    delimiter = next((d for d in ",;\t" if d in header), None)
    headers = [h.strip() for h in header.split(delimiter)]
    found: dict[str, tuple[int, str, str | None]] = {}
    for col, raw in enumerate(headers):
        key, kind, unit = _parse_header(raw)
        if not kind:
            continue
        if key in found:
            raise InputError(f"measured.{_label(key, kind)}", raw, "one column per quantity",
                             hint=f"also given as {headers[found[key][0]]!r}")
        unit = unit or _DEFAULT_UNIT[kind]
        if unit not in _UNITS[kind]:
            raise InputError(f"measured.{_label(key, kind)}", raw,
                             f"a unit among {sorted(_UNITS[kind])}")
        found[key] = (col, kind, unit)

    def column(key: str, label: str) -> np.ndarray:
        col, kind, unit = found[key]
        values = np.empty(len(rows) - 1)
        for r, (lineno, line) in enumerate(rows[1:]):
            cells = line.split(delimiter)
            cell = cells[col].strip() if col < len(cells) else ""
            try:
                values[r] = float(cell)
            except ValueError:
                values[r] = math.nan
            if not math.isfinite(values[r]):
                raise InputError(f"measured.{label}", cell, "a finite number",
                                 hint=f"line {lineno} of {path.name}")
        return values * _UNITS[kind][unit]

    def missing(key: str, accepted: str) -> InputError:
        return InputError(f"measured.{key}", tuple(headers), accepted,
                          hint=f"no such column in {path.name}")

    if "time" not in found:
        raise missing("time_s", f"a time column named one of {TIME_COLUMNS} (s or ms)")
    time = column("time", _label("time", "time"))
    angles = positions = None
    if any(k in found for k in ANGLE_COLUMNS):
        for key, names in ANGLE_COLUMNS.items():
            if key not in found:
                raise missing(f"{key}_deg", f"a column for the {key} angle named one of {names}")
        angles = np.column_stack([column(k, _label(k, "angle")) for k in ANGLE_COLUMNS])
    vertical = "z" if any(k.endswith("_z") for k in found) else "y"
    marker_keys = [f"{m}_{a}" for m in MARKERS for a in ("x", vertical)]
    # With the angles complete, a partial set of landmarks (say the knee_x_m of
    # Solution.to_csv) is not a stick figure: it is ignored, not an error.
    if angles is None or all(k in found for k in marker_keys):
        for key in marker_keys:
            if key not in found:
                raise missing(key, "time and five angles (lower_leg_deg, ...), or the x and z "
                                   f"positions of {', '.join(MARKERS)} (ankle_x, ankle_z, ...)")
        positions = np.stack([column(k, k) for k in marker_keys], axis=1).reshape(-1, 6, 2)
    label = path.stem if name is None else name
    if angles is None:
        return MeasuredLift.from_markers(time, positions, label)
    return MeasuredLift(time, canonical_angles(angles), positions, label)


def write_measured_csv(measured: MeasuredLift, path: str | Path, *, angles: bool = True,
                       markers: bool = True) -> Path:
    """Write a measured lift as CSV that :func:`load_measured_csv` reads back exactly.

    Args:
        measured: the lift
        path: the file to write
        angles: write the five segment-angle columns [deg]
        markers: write the landmark columns (``ankle_x_m``, ...), if the lift has them [m]

    Returns:
        The path.
    """
    markers = markers and measured.joint_positions is not None
    if not (angles or markers):
        raise InputError("angles", angles, "angles or markers (with joint_positions) to write")
    columns = {"time_s": measured.time}
    if angles:
        columns |= {f"{k}_deg": measured.segment_angles_deg[:, j]
                    for j, k in enumerate(SEGMENT_LABELS)}
    if markers:
        columns |= {f"{m}_{a}_m": measured.joint_positions[:, i, c]
                    for i, m in enumerate(MARKERS) for c, a in enumerate("xz")}
    path = Path(path)
    body = [",".join(columns)] + [",".join(repr(float(v)) for v in row)
                                  for row in np.column_stack(list(columns.values()))]
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text("\n".join(body) + "\n")
    tmp.replace(path)  # never leave half a file behind
    return path
