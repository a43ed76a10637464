"""Ergonomic ratings of a task: the revised NIOSH lifting equation on liftsim's geometry."""

from __future__ import annotations

from typing import Any

import numpy as np

from liftsim.analysis.niosh import NioshResult, multipliers, niosh_from_positions
from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import model_for
from liftsim.body.posture import end_postures
from liftsim.subject import Subject
from liftsim.task import Task


def hand_positions(subject: Subject, task: Task) -> tuple[np.ndarray, np.ndarray]:
    """Box centre (the hands' grasp midpoint) at the start and the end of the task [m].

    The postures are resolved as :func:`liftsim.solve` does (segment angles, or
    inverse kinematics for box positions), so the geometry is the solved one.
    """
    dynamics = dynamics_for(model_for(subject, task))
    q0, q1 = end_postures(subject, task, dynamics)
    grip = dynamics.positions(("grip",))
    return (np.array(grip(q0)).ravel()[[0, 2]], np.array(grip(q1)).ravel()[[0, 2]])


def niosh_for_task(subject: Subject, task: Task, **settings: Any) -> NioshResult:
    """The revised NIOSH lifting equation for a liftsim task.

    H is the hands' horizontal distance from the ankle (the model's stand-in for
    the midpoint between the inner ankle bones), V their height, D the vertical
    travel, all from the start and end postures.

    Args:
        subject: who lifts (gives the posture geometry)
        task: the lift
        **settings: :func:`liftsim.analysis.niosh.niosh_from_positions` keywords
            (``frequency`` [lifts/min], ``duration``, ``coupling``, asymmetry
            angles [deg], ``significant_control``) that override the task's own
            :class:`~liftsim.task.NioshConditions` (``task.niosh``)

    Returns:
        RWL, LI and every multiplier at origin and destination.
    """
    origin, destination = hand_positions(subject, task)
    return multipliers(niosh_from_positions(task.load, origin, destination,
                                            **(task.niosh.settings() | settings)))


#: The NIOSH settings liftsim assumes when a task says nothing else (the defaults of
#: :class:`liftsim.task.NioshConditions`), and how the geometry is read.
NIOSH_ASSUMPTIONS: dict[str, Any] = {
    "frequency_lifts_per_min": 0.2,
    "duration": "short (<= 1 h of lifting, followed by at least 1.2 times as long a recovery)",
    "coupling": "fair",
    "asymmetry_deg": 0.0,
    "significant_control": False,
    "horizontal": "hands (box centre) to the ankle, the model's stand-in for the midpoint "
                  "between the inner ankle bones",
    "vertical": "box centre above the floor, at the start (origin) and the end (destination)",
    "evaluated_at": "origin only (no significant control at the destination)",
}


def niosh_record(result: NioshResult) -> dict[str, Any]:
    """A JSON-ready summary of a NIOSH evaluation with its stated assumptions.

    Args:
        result: what :func:`niosh_for_task` or :func:`niosh_for_solution` returned

    Returns:
        ``rwl_kg``, ``lifting_index``, ``governing``, the task geometry [m], the
        multipliers at origin and destination and ``assumptions`` (settings used).
    """
    task = result.task
    coupling = getattr(task.coupling, "value", task.coupling)

    def point(p: Any) -> dict[str, float]:
        return {"HM": p.hm, "VM": p.vm, "DM": p.dm, "AM": p.am, "FM": p.fm, "CM": p.cm,
                "rwl_kg": p.rwl, "lifting_index": p.lifting_index}

    assumptions = dict(NIOSH_ASSUMPTIONS)
    assumptions.update(frequency_lifts_per_min=task.frequency, coupling=str(coupling),
                       asymmetry_deg=task.asymmetry_origin,
                       significant_control=task.significant_control)
    if task.asymmetry_destination != task.asymmetry_origin:
        assumptions["asymmetry_deg"] = (f"{task.asymmetry_origin:g} at the origin, "
                                        f"{task.asymmetry_destination:g} at the destination")
    if task.duration != "short":
        assumptions["duration"] = (f"{task.duration:g} h" if isinstance(task.duration, float)
                                   else str(task.duration))
    if task.significant_control:
        assumptions["evaluated_at"] = ("origin and destination (significant control at the "
                                       "destination); the lower RWL governs")
    return {
        "rwl_kg": result.rwl, "lifting_index": result.lifting_index,
        "governing": result.governing, "load_kg": task.load,
        "horizontal_origin_m": task.horizontal_origin,
        "horizontal_destination_m": task.horizontal_destination,
        "vertical_origin_m": task.vertical_origin,
        "vertical_destination_m": task.vertical_destination,
        "origin": point(result.origin), "destination": point(result.destination),
        "assumptions": assumptions,
        "source": "Waters et al. (1993) Ergonomics 36(7); NIOSH Publication 94-110",
    }


def niosh_for_solution(box_center: np.ndarray, load: float, **settings: Any) -> NioshResult:
    """The revised NIOSH equation on a solved lift's own start and end box positions.

    The same geometry as :func:`niosh_for_task` (the solved end postures put the
    box centre where the task asks), read from the solution instead of being
    recomputed by inverse kinematics.

    Args:
        box_center: box centre (x, z) per node [m]
        load: the box's mass [kg]
        **settings: as for :func:`niosh_for_task`
    """
    box = np.asarray(box_center, dtype=float)
    return multipliers(niosh_from_positions(load, box[0], box[-1], **settings))
