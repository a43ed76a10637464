"""Measured lifts from the Beca-Filip/box-lifting data set, in liftsim's frame.

Each trial of the data set (OptiTrack markers at 100 Hz, an AMTI force plate;
file formats in :mod:`liftsim.analysis.boxlifting_io`) holds several
repetitions of a floor-to-table lift of one box. :func:`load_trial` turns each
repetition into a :class:`BoxLift`: the five segment angles from lift-off to
placement as a :class:`~liftsim.analysis.measured.MeasuredLift`, with the
subject, box, table and centre of pressure that a validation needs.

The sagittal frame is liftsim's: x forward, z up, the origin on the floor below
the ankle. From the capture frame (+Y up): z = Y (the force-plate surface, where
the feet stand, is Y = 0) and x = s (X - X_ankle), with X_ankle the ankle
marker's mean over the lift and s = -1 when the subject faces -X (subjects 2-7)
or +1 when facing +X (subject 1); s is read from where the table lies. The
markers are skin markers on the right side (lateral malleolus, lateral knee,
greater trochanter, acromion, lateral elbow, wrist), taken as the joint
landmarks; subject 1's trial names them ``ANKLE``, ``KNEE``, ``GTROC``,
``SHOULDER``, ``ELBOW``, ``WRIST`` and has ``METATARSAL`` for the toe.

Lift-off and placement are found from the box markers (:func:`detect_lifts`):
lift-off is the last frame with the box bottom within :data:`REST_TOLERANCE` of
its rest on the floor, placement the first frame with it back within that
distance of its rest on the table, over the table. The segmentation files'
``t2`` and ``t3`` are kept for comparison (subject 1 has none).

The box sizes and mass are the data set's own defaults
(``model/@LiftingEnvironment/defaultBoxParameters.m``: 0.33 m, 0.248 m,
10.5 kg). The box markers sit inset from the box faces, so the box bottom is
placed from the box at rest on the table: there its bottom is the table top,
the mean height of the three table markers.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from liftsim.analysis.boxlifting_io import (
    ForcePlateTrial,
    MarkerTrial,
    SubjectInfo,
    read_forceplate,
    read_markers,
    read_segmentation,
    read_subjects,
)
from liftsim.analysis.measured import MARKERS, MeasuredLift, task_from_measured
from liftsim.body.anthropometry import GRIP_ALONG_HAND, LENGTH
from liftsim.errors import InputError
from liftsim.subject import Subject
from liftsim.task import Table, Task

#: The data set's box: sagittal width, height [m] and mass [kg] (defaultBoxParameters.m).
BOX_WIDTH, BOX_HEIGHT, BOX_MASS = 0.33, 0.248, 10.5
#: Subject 2 is held out for an independent check; nothing here loads it by default.
HELD_OUT = (2,)
#: Marker names per landmark, the names of subjects 2-7 first, then subject 1's.
LANDMARKS: dict[str, tuple[str, ...]] = {
    "ankle": ("BODY:RANK", "BODY:ANKLE"), "knee": ("BODY:RKNE", "BODY:KNEE"),
    "hip": ("BODY:RGTR", "BODY:GTROC"), "shoulder": ("BODY:RSHO", "BODY:SHOULDER"),
    "elbow": ("BODY:RELB", "BODY:ELBOW"), "wrist": ("BODY:RWRI", "BODY:WRIST"),
    "heel": ("BODY:RHEE", "BODY:HEEL"), "toe": ("BODY:RTOE", "BODY:METATARSAL"),
    "box_near": ("BOX:NEADR", "BOX:NEAR"), "box_far": ("BOX:FARDR", "BOX:FARR"),
    "table_near": ("TABLE:NEAR",), "table_far_right": ("TABLE:FARR",),
    "table_far_left": ("TABLE:FARL",),
}
#: How close to its resting height the box bottom counts as resting [m].
REST_TOLERANCE = 0.003
#: Longest body-marker gap filled by linear interpolation [frames] (0.2 s at 100 Hz).
MAX_GAP = 20
#: Longest box-marker gap filled, anywhere in a trial [frames] (1 s at 100 Hz).
BOX_MAX_GAP = 100
log = logging.getLogger(__name__)
#: The file kinds of one trial, ``<stem>_<kind>``.
TRIAL_FILES = ("Markers.csv", "Forceplate.csv", "Segmentation.xlsx", "Segmentation.txt")
_BODY = ("ankle", "knee", "hip", "shoulder", "elbow", "wrist")


@dataclass(frozen=True, eq=False)
class BoxLift:
    """One measured floor-to-table lift, in liftsim's sagittal frame.

    Args:
        measured: segment angles and landmark positions from lift-off to
            placement; time from 0 at lift-off [s]
        subject_id: ``"S<k>"``
        trial: the file stem, e.g. ``"SquatLifting"``
        set: set number (a lift the segmentation does not list gets the last set's)
        repetition: repetition number in the set (a lift the segmentation does not
            list, or one of a trial without segmentation: its order in the trial)
        height: body height [m]
        mass: body mass [kg]
        table: the table, front edge and top from the markers
        box_center: (n, 2) box centre (x, z) on ``measured.time`` [m]
        cop_x: (n,) force-plate centre of pressure x, NaN where unloaded, or
            None without a force-plate file [m]
        heel_x: heel marker x, mean over the lift [m]
        toe_x: toe marker x (subject 1: the metatarsal marker) [m]
        frames: capture frames of lift-off and placement
        segmentation: the segmentation file's events of this repetition (frames),
            empty when there is none
        floor_rest_z: height of the box bottom at lift-off [m]; about 0 when the
            box starts level with the feet
        facing: s, +1 if the subject faces capture +X, -1 if -X
        box_width, box_height, load: the box [m, m, kg]
        grip_along_hand: where the model holds the box centre beyond the wrist
            [hand lengths] (``Task.grip_along_hand``); the paper's 0.5 unless set,
            for example to :attr:`measured_grip_along_hand`
        edge_clearance: ``Task.edge_clearance`` of the task [m]; None: the
            tolerance, as in the paper (for example
            :attr:`measured_edge_clearance`, or a median of it)
    """

    measured: MeasuredLift
    subject_id: str
    trial: str
    set: int
    repetition: int
    height: float
    mass: float
    table: Table
    box_center: np.ndarray
    cop_x: np.ndarray | None
    heel_x: float
    toe_x: float
    frames: tuple[int, int]
    segmentation: dict[str, int] = field(default_factory=dict)
    floor_rest_z: float = 0.0
    facing: int = -1
    box_width: float = BOX_WIDTH
    box_height: float = BOX_HEIGHT
    load: float = BOX_MASS
    grip_along_hand: float = GRIP_ALONG_HAND
    edge_clearance: float | None = None

    @property
    def name(self) -> str:
        """``S4/SquatLifting/set1/rep2``."""
        return f"{self.subject_id}/{self.trial}/set{self.set}/rep{self.repetition}"

    @property
    def duration(self) -> float:
        """Lift-off to placement [s]."""
        return self.measured.duration

    @property
    def box_peak_z(self) -> float:
        """Highest box-centre height during the lift [m]."""
        return float(np.max(self.box_center[:, 1]))

    @property
    def measured_grip_along_hand(self) -> float:
        """Where the measured box centre lies beyond the wrist marker [hand lengths].

        Its distance along the forearm (elbow to wrist marker), averaged over the
        lift, in units of the model's hand length (Winter's 0.108 of height).
        The box of these lifts hangs below the hands: its centre lies 0.75-1.1
        hand lengths beyond the wrist, where the paper's hand holds it at 0.5.
        """
        points = self.measured.joint_positions
        if points is None:
            raise InputError("measured.joint_positions", None,
                             "the landmark positions (the grip is measured from them)")
        elbow, wrist = points[:, MARKERS.index("elbow")], points[:, MARKERS.index("wrist")]
        along = wrist - elbow
        along /= np.linalg.norm(along, axis=1, keepdims=True)
        reach = np.sum((self.box_center - wrist) * along, axis=1)
        return float(np.mean(reach) / (LENGTH["hand"] * self.height))

    @property
    def measured_edge_clearance(self) -> float:
        """How far before the table's edge the box front was when it rose above the top [m].

        At the first sample where the box bottom reaches the table top's
        height, the front edge's distance to the table's front edge (positive
        in front of it). In the squat lifts of S1 and S3-S7 it is 4-14 cm,
        median 9 (the paper's tolerance, which the model keeps, is 2 cm).
        """
        bottom = self.box_center[:, 1] - self.box_height / 2
        above = np.flatnonzero(bottom >= self.table.top_height)
        if above.size == 0:
            raise InputError("box_center", float(bottom.max()), "a box that rises above "
                             f"the table top at {self.table.top_height:.3f} m")
        front = self.box_center[above[0], 0] + self.box_width / 2
        return float(self.table.front_edge_x - front)

    def subject(self, **kwargs: object) -> Subject:
        """The liftsim subject of this height and mass (other fields from ``kwargs``)."""
        return Subject(height=self.height, mass=self.mass, **kwargs)

    def task(self, table: Table | None = None, tolerance: float = 0.02) -> Task:
        """The task this lift performs: end postures, duration, box, table and floor.

        The floor is where the box rests at lift-off (``Task.platform_height``:
        how far below the soles).

        Args:
            table: another table (say, one moved to where the model's end
                posture puts the box); default the measured one
            tolerance: collision tolerance [m]
        """
        # The feet stand on the force plate; where the box starts below its surface
        # (S1: 8 cm, a plate laid on the floor), the model's floor is there too.
        return task_from_measured(self.measured, self.load, self.box_width, self.box_height,
                                  self.table if table is None else table, tolerance,
                                  self.grip_along_hand, self.edge_clearance,
                                  round(max(0.0, -self.floor_rest_z), 4))


def _marker(trial: MarkerTrial, landmark: str) -> np.ndarray:
    for name in LANDMARKS[landmark]:
        if name in trial.markers:
            return trial.markers[name]
    raise InputError(f"boxlifting.markers.{landmark}", sorted(trial.markers),
                     f"one of the markers {LANDMARKS[landmark]}", hint=trial.take)


def fill_gaps(values: np.ndarray, max_gap: int = MAX_GAP, field_name: str = "marker",
              hint: str = "") -> np.ndarray:
    """Fill NaN runs of at most ``max_gap`` samples by linear interpolation, per column.

    Args:
        values: (n, ...) samples along the first axis, NaN in the gaps
        max_gap: longest run of NaN filled [samples]
        field_name: names the input in an error (``boxlifting.<field_name>``)
        hint: added to an error, e.g. which lift

    Raises:
        InputError: a longer gap, or one at either end of the series.
    """
    out = np.array(values, dtype=float)
    flat = out.reshape(len(out), -1)
    for col in flat.T:
        bad = np.isnan(col)
        if not bad.any():
            continue
        edges = np.diff(np.r_[0, bad.astype(int), 0])
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        longest = int(np.max(stops - starts))
        if longest > max_gap or starts[0] == 0 or stops[-1] == len(col):
            raise InputError(f"boxlifting.{field_name}", f"a gap of {longest} frames",
                             f"gaps of at most {max_gap} frames, not at an end", hint=hint)
        good = ~bad
        col[bad] = np.interp(np.flatnonzero(bad), np.flatnonzero(good), col[good])
    return out


def detect_lifts(bottom_z: np.ndarray, center_x: np.ndarray, table: Table,
                 tolerance: float = REST_TOLERANCE) -> list[tuple[int, int]]:
    """Floor-to-table transfers of the box, from its bottom height and centre x.

    A transfer is an upward crossing of the level halfway between the floor
    and the table top. Lift-off is the last frame before it with the box bottom
    within ``tolerance`` of its lowest height since the previous downward
    crossing; placement is the first frame after it with the box centre past
    the table's front edge and the bottom within ``tolerance`` of its lowest
    height over the table before the next downward crossing.

    Args:
        bottom_z: (n,) box bottom height; any constant offset is allowed [m]
        center_x: (n,) box centre x in the sagittal frame [m]
        table: gives the front edge and top
        tolerance: resting band [m]

    Returns:
        (lift-off, placement) sample indices, in order.
    """
    z = np.asarray(bottom_z, float)
    low, high = np.nanmin(z), np.nanmax(z)
    middle = low + 0.5 * min(table.top_height, high - low)
    above = z > middle
    ups = np.flatnonzero(~above[:-1] & above[1:]) + 1
    downs = np.flatnonzero(above[:-1] & ~above[1:]) + 1
    lifts = []
    for up in ups:
        before = downs[downs < up]
        start = before[-1] if before.size else 0
        after = downs[downs > up]
        stop = after[0] if after.size else len(z)
        rest = np.min(z[start:up])
        lift_off = start + int(np.flatnonzero(z[start:up] <= rest + tolerance)[-1])
        over = np.flatnonzero(center_x[up:stop] > table.front_edge_x) + up
        if over.size == 0:
            continue  # the box went up but never over the table
        rest_table = np.min(z[over])
        placed = over[z[over] <= rest_table + tolerance]
        lifts.append((lift_off, int(placed[0])))
    return lifts


def load_trial(markers_path: str | Path, subject: SubjectInfo,
               segmentation_path: str | Path | None = None,
               forceplate_path: str | Path | None = None,
               events: str = "markers") -> list[BoxLift]:
    """Every floor-to-table lift of one trial.

    Args:
        markers_path: the ``*_Markers.csv`` file
        subject: the subject's height and mass
        segmentation_path: the ``*_Segmentation.xlsx`` or ``.txt`` file, or None;
            it numbers the repetitions and, with ``events="segmentation"``,
            gives lift-off and placement
        forceplate_path: the ``*_Forceplate.csv`` file, or None
        events: ``"markers"`` (lift-off and placement from the box markers) or
            ``"segmentation"`` (the xlsx file's ``t2`` and ``t3``)

    Returns:
        The lifts in time order.
    """
    if events not in ("markers", "segmentation"):
        raise InputError("boxlifting.events", events, "'markers' or 'segmentation'")
    trial = read_markers(markers_path)
    reps = [] if segmentation_path is None else read_segmentation(segmentation_path)
    if events == "segmentation" and not any(r.events for r in reps):
        raise InputError("boxlifting.segmentation_path", segmentation_path,
                         "an .xlsx segmentation with t2 and t3 for events='segmentation'")
    plate = None if forceplate_path is None else read_forceplate(forceplate_path)
    ankle_X = _marker(trial, "ankle")[:, 0]
    table_markers = np.stack([_marker(trial, k) for k in
                              ("table_near", "table_far_right", "table_far_left")])
    facing = 1 if np.nanmedian(table_markers[0, :, 0]) > np.nanmedian(ankle_X) else -1
    top = float(np.nanmedian(table_markers[:, :, 1]))
    near = fill_gaps(_marker(trial, "box_near"), BOX_MAX_GAP, "box_near", trial.take)
    far = fill_gaps(_marker(trial, "box_far"), BOX_MAX_GAP, "box_far", trial.take)
    box_X, box_D = 0.5 * (near[:, 0] + far[:, 0]), 0.5 * (near[:, 1] + far[:, 1])
    edge_X = float(np.nanmedian(table_markers[0, :, 0]))
    trial_ankle = float(np.nanmedian(ankle_X))
    coarse_table = Table(front_edge_x=facing * (edge_X - trial_ankle), top_height=top)
    found = detect_lifts(box_D, facing * (box_X - trial_ankle), coarse_table)
    if events == "segmentation":
        found = [(r.events["t2"], r.events["t3"]) for r in reps if r.events]
    # The box markers sit inset from its bottom face; at rest on the table that face is the top.
    inset = float(np.median([box_D[p] for _, p in found])) - top if found else 0.0
    stem = Path(markers_path).stem.removesuffix("_Markers")
    lifts = []
    for k, (t2, t3) in enumerate(found):
        rep = next((r for r in reps if r.window[0] <= t2 <= r.window[1]), None)
        set_no = rep.set if rep else (reps[-1].set if reps else 1)
        rep_no = rep.repetition if rep else k + 1
        window = slice(t2, t3 + 1)
        name = f"S{subject.number}/{stem}/set{set_no}/rep{rep_no}"
        x0 = float(np.mean(fill_gaps(ankle_X[window], MAX_GAP, "ankle", name)))

        def sagittal(points: np.ndarray, x0: float = x0) -> np.ndarray:
            return np.stack([facing * (points[..., 0] - x0), points[..., 1]], axis=-1)

        body = np.stack([fill_gaps(_marker(trial, m)[window], MAX_GAP, m, name)
                         for m in _BODY], axis=1)
        time = (trial.frame[window] - trial.frame[t2]) / trial.rate
        measured = MeasuredLift.from_markers(time, sagittal(body), name)
        cop_x = None
        if plate is not None:
            rows = np.searchsorted(plate.frame, trial.frame[window])
            rows = np.minimum(rows, len(plate.frame) - 1)
            if np.any(plate.frame[rows] != trial.frame[window]):
                raise InputError("boxlifting.forceplate_path", str(forceplate_path),
                                 "a force plate sampled at every capture frame of the lift")
            cop_x = facing * (plate.cop[rows, 0] - x0)
        feet = {k: float(np.nanmean(sagittal(_marker(trial, k)[window])[:, 0]))
                for k in ("heel", "toe")}
        lifts.append(BoxLift(
            measured=measured, subject_id=f"S{subject.number}", trial=stem,
            set=set_no, repetition=rep_no,
            height=subject.height, mass=subject.mass,
            table=Table(front_edge_x=facing * (edge_X - x0), top_height=top),
            box_center=np.column_stack([facing * (box_X[window] - x0),
                                        box_D[window] - inset + BOX_HEIGHT / 2]),
            cop_x=cop_x, heel_x=feet["heel"], toe_x=feet["toe"], frames=(int(t2), int(t3)),
            segmentation=dict(rep.events) if rep else {},
            floor_rest_z=float(box_D[t2] - inset), facing=facing))
    return lifts


def _folder(data_dir: Path) -> Path:
    return data_dir / "raw_data" if (data_dir / "raw_data").is_dir() else data_dir


def find_trials(data_dir: str | Path, subject: int) -> list[tuple[Path, Path | None, Path | None]]:
    """(markers, segmentation, force plate) paths of a subject's lifting trials.

    The calibration trial is left out; a segmentation ``.xlsx`` is preferred to
    the ``.txt``; a missing file is None.
    """
    folder = _folder(Path(data_dir)) / f"S{subject}"
    out = []
    for markers in sorted(folder.glob("*_Markers.csv")):
        stem = markers.name.removesuffix("_Markers.csv")
        if stem.lower().startswith("calibration"):
            continue
        seg = next((p for p in (folder / f"{stem}_Segmentation.xlsx",
                                folder / f"{stem}_Segmentation.txt") if p.is_file()), None)
        plate = folder / f"{stem}_Forceplate.csv"
        out.append((markers, seg, plate if plate.is_file() else None))
    return out


def missing_trials(data_dir: str | Path, subject: int) -> list[str]:
    """Messages naming a subject's trials that have other files but no marker file.

    A trial is known by any of its files (``<stem>_Segmentation.xlsx`` or
    ``.txt``, ``<stem>_Forceplate.csv``); without ``<stem>_Markers.csv`` it
    cannot be read, so :func:`load_dataset` skips it (some snapshots of the
    data set lack the large marker files of the stoop trials, ``Lifting``).
    The calibration trial is not a lift and is never reported.
    """
    folder = _folder(Path(data_dir)) / f"S{subject}"
    stems: dict[str, list[str]] = {}
    for path in sorted(folder.glob("*_*.*")):
        stem, _, kind = path.name.rpartition("_")
        if kind in TRIAL_FILES and not stem.lower().startswith("calibration"):
            stems.setdefault(stem, []).append(kind)
    return [f"S{subject}/{stem}: no {stem}_Markers.csv (found {', '.join(kinds)}), trial skipped"
            for stem, kinds in stems.items() if "Markers.csv" not in kinds]


def load_dataset(data_dir: str | Path, subjects: tuple[int, ...] = (1, 3, 4, 5, 6, 7),
                 events: str = "markers", include_held_out: bool = False) -> list[BoxLift]:
    """Every lift of the given subjects found under ``data_dir``.

    Args:
        data_dir: the repository checkout or its ``raw_data`` folder
        subjects: subject numbers
        events: see :func:`load_trial`
        include_held_out: allow the held-out subjects (:data:`HELD_OUT`)

    A trial without its marker file is skipped with a logged warning
    (:func:`missing_trials` lists them).

    Raises:
        InputError: a held-out subject asked for, or no subjects_info.xlsx.
    """
    held = sorted(set(subjects) & set(HELD_OUT))
    if held and not include_held_out:
        raise InputError("boxlifting.subjects", tuple(subjects),
                         f"subjects other than the held-out {HELD_OUT}",
                         hint="pass include_held_out=True for the independent check")
    info_path = _folder(Path(data_dir)) / "subjects_info.xlsx"
    if not info_path.is_file():
        raise InputError("boxlifting.data_dir", str(data_dir),
                         "a folder holding raw_data/subjects_info.xlsx")
    info = read_subjects(info_path)
    lifts = []
    for number in subjects:
        if number not in info:
            raise InputError("boxlifting.subjects", number, f"one of {sorted(info)}")
        for message in missing_trials(data_dir, number):
            log.warning(message)
        for markers, seg, plate in find_trials(data_dir, number):
            use = events if seg is not None and seg.suffix == ".xlsx" else "markers"
            lifts += load_trial(markers, info[number], seg, plate, use)
    return lifts


__all__ = ["BOX_HEIGHT", "BOX_MASS", "BOX_WIDTH", "HELD_OUT", "BoxLift", "ForcePlateTrial",
           "SubjectInfo", "detect_lifts", "fill_gaps", "find_trials", "load_dataset",
           "load_trial", "missing_trials"]
