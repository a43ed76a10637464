"""The lifting task: the box, the table, the lift time and the end postures."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from liftsim._validation import check_bool, check_choice, check_range, check_vector
from liftsim.body.anthropometry import ANKLE_FROM_HEEL, GRIP_ALONG_HAND, LANDMARK_HEIGHT, LENGTH
from liftsim.errors import InputError


@dataclass(frozen=True)
class Posture:
    """A start or end posture: five segment angles, or where the box centre is.

    Give exactly one of the two. A box position is turned into a posture by
    :func:`liftsim.posture.posture_for_box`.

    Args:
        segment_angles_deg: the paper's convention: lower leg, upper leg, trunk,
            upper arm, forearm, each with the forward horizontal [deg]
        box_center: box centre (x forward, z up) in the world frame [m]
    """

    segment_angles_deg: tuple[float, ...] | None = None
    box_center: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if (self.segment_angles_deg is None) == (self.box_center is None):
            raise InputError("posture", self, "exactly one of segment_angles_deg or box_center")
        if self.segment_angles_deg is not None:
            angles = check_vector("posture.segment_angles_deg", self.segment_angles_deg, 5)
            object.__setattr__(self, "segment_angles_deg", tuple(float(a) for a in angles))
        else:
            center = check_vector("posture.box_center", self.box_center, 2)
            check_range("posture.box_center.x", center[0], -1.5, 2.5, "m")
            check_range("posture.box_center.z", center[1], 0.0, 2.8, "m")
            object.__setattr__(self, "box_center", (float(center[0]), float(center[1])))


@dataclass(frozen=True)
class Table:
    """The destination table, seen from the side.

    Args:
        front_edge_x: horizontal position of the table's front edge [m]
        top_height: height of the table top above the floor [m]
        open_below: the space under the top is open (only the top slab is an
            obstacle, the paper's case) rather than closed to the floor
        thickness: thickness of the top slab when open below [m]
    """

    front_edge_x: float
    top_height: float
    open_below: bool = True
    thickness: float = 0.04

    def __post_init__(self) -> None:
        check_range("task.table.front_edge_x", self.front_edge_x, -1.0, 2.5, "m")
        check_range("task.table.top_height", self.top_height, 0.05, 2.5, "m")
        check_range("task.table.thickness", self.thickness, 0.0, self.top_height, "m",
                    low_open=True)
        check_bool("task.table.open_below", self.open_below)

#: The longest lift time a task may have [s].
MAX_DURATION = 20.0
#: NIOSH duration categories (Applications Manual, Table 5): <= 1 h, <= 2 h, <= 8 h of lifting.
NIOSH_DURATIONS = ("short", "moderate", "long")
#: NIOSH coupling classes (Applications Manual, Table 6).
NIOSH_COUPLINGS = ("good", "fair", "poor")


@dataclass(frozen=True)
class NioshConditions:
    """How the lift is done at work, as the revised NIOSH lifting equation asks.

    The geometry (H, V, D) comes from the lift's start and end postures; these
    are the rest of the equation's inputs (NIOSH Publication 94-110, pp. 6-18).
    The defaults are the manual's infrequent, short, fair-coupling, symmetric lift.

    Args:
        frequency: lifts per minute averaged over 15 min [lifts/min], in [0, 15];
            below 0.2 counts as 0.2
        duration: ``"short"`` (<= 1 h), ``"moderate"`` (<= 2 h), ``"long"``
            (<= 8 h), or the lifting time in hours [h], in (0, 8]
        coupling: hand-to-box coupling, ``"good"``, ``"fair"`` or ``"poor"``
        asymmetry_origin_deg: trunk twist angle A at the start [deg], in [0, 180]
        asymmetry_destination_deg: A at the end [deg], in [0, 180]
        significant_control: the box must be placed with care (or held, or
            regrasped) at the destination, so the equation is evaluated there too
    """

    frequency: float = 0.2
    duration: str | float = "short"
    coupling: str = "fair"
    asymmetry_origin_deg: float = 0.0
    asymmetry_destination_deg: float = 0.0
    significant_control: bool = False

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: normalise once, here
        set_(self, "frequency", check_range("task.niosh.frequency", self.frequency, 0.0, 15.0,
                                            "lifts/min"))
        if isinstance(self.duration, str):
            check_choice("task.niosh.duration", self.duration, NIOSH_DURATIONS)
        elif isinstance(self.duration, bool):
            raise InputError("task.niosh.duration", self.duration,
                             f"one of {NIOSH_DURATIONS} or hours in (0, 8]")
        else:
            set_(self, "duration", check_range("task.niosh.duration", self.duration, 0.0, 8.0,
                                               "h", low_open=True))
        check_choice("task.niosh.coupling", self.coupling, NIOSH_COUPLINGS)
        for name in ("asymmetry_origin_deg", "asymmetry_destination_deg"):
            set_(self, name, check_range(f"task.niosh.{name}", getattr(self, name), 0.0, 180.0,
                                         "deg"))
        set_(self, "significant_control",
             check_bool("task.niosh.significant_control", self.significant_control))

    def describe(self) -> str:
        """The conditions in words, e.g. ``0.2 lifts/min, <= 1 h, fair coupling, symmetric``."""
        duration = (f"{self.duration:g} h" if isinstance(self.duration, float)
                    else {"short": "<= 1 h", "moderate": "<= 2 h", "long": "<= 8 h"}[self.duration])
        a0, a1 = self.asymmetry_origin_deg, self.asymmetry_destination_deg
        twist = ("symmetric" if a0 == a1 == 0 else f"twist {a0:g} deg" if a0 == a1
                 else f"twist {a0:g} / {a1:g} deg")
        words = [f"{self.frequency:g} lifts/min", duration, f"{self.coupling} coupling", twist]
        if self.significant_control:
            words.append("careful placing")
        return ", ".join(words)

    def settings(self) -> dict[str, object]:
        """The keywords of :func:`liftsim.analysis.niosh.niosh_from_positions`."""
        return {"frequency": self.frequency, "duration": self.duration,
                "coupling": self.coupling, "asymmetry_origin": self.asymmetry_origin_deg,
                "asymmetry_destination": self.asymmetry_destination_deg,
                "significant_control": self.significant_control}


@dataclass(frozen=True)
class Task:
    """A symmetric sagittal lift.

    Args:
        load: mass of the box [kg], in [0, 60]
        box_width: box size along x, in the sagittal plane [m]
        box_height: box size along z [m]
        duration: lift time T [s], in (0, 20]
        start: posture at t = 0
        end: posture at t = T
        table: the destination table, or None for a lift with no table
        tolerance: collision tolerance delta [m], the paper's: how far the box
            stays in front of the knee while level with it, and in front of the
            table's edge until it is above the top (unless ``edge_clearance`` is set)
        niosh: the work conditions the NIOSH lifting equation needs (frequency,
            duration, coupling, asymmetry, control at the destination)
        grip_along_hand: where the box centre (and the load) lies beyond the
            wrist, along the forearm [hand lengths], in [0, 2]. 0.5, the middle
            of the hand, is the paper's hand at the box centre; a box held by
            its sides hangs further out: the measured floor-to-table lifts of
            the Beca-Filip/box-lifting data put its centre 0.75-1.1 hand lengths
            beyond the wrist marker (``docs/validation.md``).
        edge_clearance: how far in front of the table's front edge the box
            stays until its bottom is above the top [m], in [0, 0.5]; None: the
            ``tolerance``, as in the paper. People keep more room there than at
            the knees: in the measured floor-to-table lifts the box front is
            4-14 cm (median 9) before the edge when the box clears the top
            (``docs/validation.md``).
        platform_height: how far the feet stand above the floor the box may
            rest on [m], in [0, 0.5]: a person on a platform or a step can reach
            a box below their soles. 0: both on one floor.
    """

    load: float
    box_width: float
    box_height: float
    duration: float
    start: Posture
    end: Posture
    table: Table | None = None
    tolerance: float = 0.02
    niosh: NioshConditions = field(default_factory=NioshConditions)
    grip_along_hand: float = GRIP_ALONG_HAND
    edge_clearance: float | None = None
    platform_height: float = 0.0

    def __post_init__(self) -> None:
        check_range("task.grip_along_hand", self.grip_along_hand, 0.0, 2.0, "hand lengths")
        check_range("task.load", self.load, 0.0, 60.0, "kg")
        check_range("task.box_width", self.box_width, 0.0, 1.5, "m", low_open=True)
        check_range("task.box_height", self.box_height, 0.0, 1.5, "m", low_open=True)
        check_range("task.duration", self.duration, 0.0, MAX_DURATION, "s", low_open=True)
        check_range("task.tolerance", self.tolerance, 0.0, 0.5, "m")
        if self.edge_clearance is not None:
            check_range("task.edge_clearance", self.edge_clearance, 0.0, 0.5, "m")
        check_range("task.platform_height", self.platform_height, 0.0, 0.5, "m")
        for name in ("start", "end"):
            if not isinstance(getattr(self, name), Posture):
                raise InputError(f"task.{name}", getattr(self, name), "a Posture")
        if self.table is not None and not isinstance(self.table, Table):
            raise InputError("task.table", self.table, "a Table or None")
        if not isinstance(self.niosh, NioshConditions):
            raise InputError("task.niosh", self.niosh, "a NioshConditions")

    @property
    def floor_z(self) -> float:
        """Height of the floor the box may rest on, in the frame of the feet [m]."""
        return -self.platform_height

    @property
    def table_tolerance(self) -> float:
        """How far the box stays in front of the table's edge until it is above the top [m]."""
        return self.tolerance if self.edge_clearance is None else self.edge_clearance

    def box_corners(self, center: np.ndarray) -> np.ndarray:
        """Corners of the level box around ``center`` (x, z), shape (4, 2) [m]."""
        dx, dz = self.box_width / 2, self.box_height / 2
        return np.asarray(center)[None, :] + np.array([[-dx, -dz], [dx, -dz], [dx, dz], [-dx, dz]])


def check_layout(task: Task, height: float) -> None:
    """Check that the task's layout fits a subject of this height, before any solve.

    The table's front edge must lie in front of the toes (otherwise the table
    stands through the feet and shins), a box below ankle height must lie in
    front of the toes (not in the feet), and each box position must lie within
    the fully stretched chain from the ankle to the grip (a necessary condition;
    the inverse kinematics checks the rest, with the range of motion).

    Args:
        task: the lift
        height: body height [m]

    Raises:
        InputError: naming ``task.table.front_edge_x`` or ``task.<start|end>.box_center``.
    """
    toe_x = (1.0 - ANKLE_FROM_HEEL) * LENGTH["foot"] * height
    table = task.table
    if table is not None and not table.front_edge_x > toe_x:
        raise InputError("task.table.front_edge_x", table.front_edge_x,
                         f"a position in front of the subject's toes, > {toe_x:.3f} m",
                         hint="the table would stand through the body")
    ankle_z = LANDMARK_HEIGHT["ankle"] * height
    reach = height * (LENGTH["shank"] + LENGTH["thigh"] + LENGTH["trunk"] + LENGTH["upper_arm"]
                      + LENGTH["forearm"] + task.grip_along_hand * LENGTH["hand"])
    half_w, half_h = task.box_width / 2, task.box_height / 2
    for name in ("start", "end"):
        center = getattr(task, name).box_center
        if center is None:
            continue
        if center[1] - half_h < ankle_z and center[0] - half_w < toe_x:
            # Its lower part would be inside the feet, which no motion can leave.
            raise InputError(f"task.{name}.box_center", center,
                             f"a box clear of the feet: centre x > {toe_x + half_w:.3f} m "
                             f"(rear edge in front of the toes) or centre z > "
                             f"{ankle_z + half_h:.3f} m (bottom above the ankles)")
        distance = math.hypot(center[0], center[1] - ankle_z)
        if distance > reach:
            raise InputError(f"task.{name}.box_center", center,
                             f"a point within the subject's reach, at most {reach:.2f} m from "
                             f"the ankle", hint=f"this one is {distance:.2f} m away")
