"""What is known of a task before any solve: its parameters, and the checks that refuse it.

A task is refused here, before the NLP is built, when no motion can exist: a
posture held at rest needs more than the subject's strength, or the box sits
inside the body at an end posture. Both raise
:class:`~liftsim.errors.InfeasibleError` naming the constraint group.
"""

from __future__ import annotations

import numpy as np

from liftsim.body.dynamics import Dynamics
from liftsim.body.model import GRAVITY, JOINT_NAMES, POINT_INDEX
from liftsim.body.strength import strength_at
from liftsim.errors import InfeasibleError
from liftsim.ocp.formulation.rules import obstacle_segments
from liftsim.options import Options
from liftsim.subject import Subject
from liftsim.task import Task

#: How far the fixed end postures may reach into a body obstacle [m].
POSTURE_CLEARANCE_TOLERANCE = 1e-3


def check_static_strength(subject: Subject, task: Task, dynamics: Dynamics,
                           q0: np.ndarray, q1: np.ndarray) -> None:
    """A posture held at rest that needs more than the strength makes the task infeasible."""
    peak_f, peak_e = subject.strengths()
    zero = np.zeros(5)
    for name, q in (("start", q0), ("end", q1)):
        tau = np.array(dynamics.rnea(q, zero, zero, task.load, np.zeros(3))).ravel()
        strengths = strength_at(subject.strength_model, peak_f, peak_e, q, zero)
        s_f, s_e = (s[0] for s in strengths)
        for j, joint in enumerate(JOINT_NAMES):
            limit = s_f[j] if tau[j] >= 0 else s_e[j]
            if abs(tau[j]) > limit:
                raise InfeasibleError(
                    f"{joint} moment {abs(tau[j]):.0f} N m exceeds its strength {limit:.0f} N m "
                    f"in the {name} posture, where the subject is at rest",
                    constraint="kinetic.strength",
                )


def points_at_rest(dynamics: Dynamics, q: np.ndarray) -> np.ndarray:
    """The model's points (x, z) at posture ``q``, (2, points) [m] (columns: POINT_INDEX)."""
    return np.array(dynamics.points(q, np.zeros(5), np.zeros(5))[0])[[0, 2]]


def check_body_clearance(options: Options, task: Task, dynamics: Dynamics,
                          values: dict, q0: np.ndarray, q1: np.ndarray) -> None:
    """An end posture whose box is inside the body makes the task infeasible."""
    half = np.array([task.box_width / 2, task.box_height / 2])
    for name, q in (("start", q0), ("end", q1)):
        p = points_at_rest(dynamics, q)
        points = {k: (p[0, i], p[1, i]) for k, i in POINT_INDEX.items()}
        centre = np.array(points["grip"])
        for shape, (a, b, r) in obstacle_segments(points, values).items():
            if not getattr(options.constraints, f"box_{shape}"):
                continue
            depth = _segment_clearance(np.array(a), np.array(b), centre, half) - r
            if depth < -POSTURE_CLEARANCE_TOLERANCE:
                raise InfeasibleError(
                    f"in the {name} posture the box reaches {100 * -depth:.1f} cm into the "
                    f"{shape}; no motion can start or end there",
                    constraint=f"layout.box_{shape}")


def _segment_clearance(a: np.ndarray, b: np.ndarray, centre: np.ndarray,
                       half: np.ndarray) -> float:
    u = np.linspace(0.0, 1.0, 201)[:, None]
    pts = a[None] + u * (b - a)[None]
    d = np.abs(pts - centre) - half
    sdf = np.linalg.norm(np.maximum(d, 0.0), axis=1) + np.minimum(d.max(axis=1), 0.0)
    return float(sdf.min())


#: The lift time at which the smoothing weights apply as given: the paper's [s].
SMOOTHING_REFERENCE_DURATION = 2.6


def smoothing_scale(duration: float) -> float:
    """What the smoothing weights are multiplied by for a lift of ``duration`` [s].

    Stretching a motion over T multiplies its integral of squared jerk by T^-5
    and its effort by T, so with fixed weights a 4 s lift was smoothed 1/9 as
    much, relative to its effort, as the paper's 2.6 s one, and its joints
    turned three and four times (population benchmark). ``(T / 2.6 s)^4`` keeps
    the smoothing's share of the criterion independent of the lift time.
    """
    return (duration / SMOOTHING_REFERENCE_DURATION) ** 4


#: The held effort rate (:func:`held_effort_rate`) above which the smoothing grows
#: [-]: above every measured lift of the validation (0.47-0.78) and the paper
#: lift's (0.445), below the population lifts whose knee turned three times (>= 1.4).
SMOOTHING_EFFORT_ONSET = 0.8


def held_effort_rate(subject: Subject, task: Task, dynamics: Dynamics, q0: np.ndarray,
                     q1: np.ndarray) -> float:
    """The criterion's integrand held at rest, mean of the start and end postures [-].

    sum over joints of (M / S)^2 with the static moments M of the body and the
    load and the strengths S that resist them: how hard the lift is before it
    moves. Over the population benchmark it follows the solved lifts' effort per
    second (r = 0.81).
    """
    s_f, s_e = subject.strengths()
    zero = np.zeros(5)
    total = 0.0
    for q in (q0, q1):
        moments = np.array(dynamics.rnea(q, zero, zero, task.load, np.zeros(3))).ravel()
        total += float(np.sum((moments / np.where(moments >= 0, s_f, s_e)) ** 2))
    return total / 2


def effort_scale(rate: float) -> float:
    """What the smoothing weights are multiplied by for a lift of held effort ``rate``.

    The effort of a heavy or weak-jointed lift is several times the paper's, so
    with the same weights its smoothing's share of the criterion is a few times
    smaller, and its joints turned again: the knee three times in 9 of the 14
    population lifts the plausibility check refused, each with a held rate of
    1.4-1.9. ``(rate / 0.8)^2`` above :data:`SMOOTHING_EFFORT_ONSET` gives them
    3-6 times the weight; lifts below it, the validation's measured ones among
    them, keep the weights as given (``docs/smoothing.md``).
    """
    return max(1.0, rate / SMOOTHING_EFFORT_ONSET) ** 2


#: How far the box may sink into the floor, the table top or the slab's
#: underside while it moves [m] (at most ``Options.contact_tolerance``). The
#: fixed start node sits on its surface, and an interior-point solver needs a
#: little room there; 1 micrometre served on the floor. With the whole 1 mm
#: contact tolerance the box slid along the top 1.0-1.16 mm deep on 30 of 143
#: population lifts (checked densely between the nodes): half of it keeps them
#: within 0.7 mm.
MOTION_CONTACT_SLACK = 0.5e-3


def contact_slacks(task: Task, options: Options, dynamics: Dynamics, q0: np.ndarray,
                   q1: np.ndarray) -> dict[str, float]:
    """How far the box may overlap each surface during the lift [m], by surface.

    :data:`MOTION_CONTACT_SLACK` (capped at ``options.contact_tolerance``), or
    more where an end posture's box already overlaps that surface within the
    contact tolerance (a centre typed to the millimetre, an IK posture's
    rounding), so that the fixed end nodes keep every rule.
    """
    tol = options.contact_tolerance
    hh = task.box_height / 2
    heights = [float(points_at_rest(dynamics, q)[1, POINT_INDEX["grip"]]) for q in (q0, q1)]
    bottoms = [z - hh for z in heights]
    tops = [z + hh for z in heights]

    def overlap(depths: list[float]) -> float:
        # Only a box resting against the surface counts; one far from it, none.
        return max([0.0] + [d for d in depths if 0.0 < d <= tol + 1e-12])

    overlaps = {"floor": overlap([task.floor_z - b for b in bottoms])}
    table = task.table
    if table is not None:
        overlaps["top"] = overlap([table.top_height - b for b in bottoms])
        overlaps["underside"] = overlap([t - (table.top_height - table.thickness)
                                         for t in tops])
    else:
        overlaps["top"] = overlaps["underside"] = 0.0
    return {name: max(min(tol, MOTION_CONTACT_SLACK), depth)
            for name, depth in overlaps.items()}


def parameter_values(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
                     q0: np.ndarray, q1: np.ndarray) -> dict:
    """The task's and the body's parameters by name.

    The names are those of :data:`liftsim.ocp.formulation.parameters.PARAMS`.
    """
    s_f, s_e = subject.strengths()
    table = task.table
    cg0 = np.array(dynamics.com(q0, task.load)[1]).ravel()
    cg1 = np.array(dynamics.com(q1, task.load)[1]).ravel()
    upright = np.array(dynamics.points(np.zeros(5), np.zeros(5), np.zeros(5))[0])
    head_axis = float(np.linalg.norm(upright[:, POINT_INDEX["head"]]
                                     - upright[:, POINT_INDEX["hip"]]))
    slack = contact_slacks(task, options, dynamics, q0, q1)
    top = (table.top_height - slack["top"]) if table else 0.0
    smoothing = smoothing_scale(task.duration) * effort_scale(
        held_effort_rate(subject, task, dynamics, q0, q1))
    # A table closed below has no "below the slab": the slab reaches the floor.
    underside = ((table.top_height - table.thickness + slack["underside"])
                 if table and table.open_below else -1e3)
    return {
        "step": task.duration / options.intervals, "load": task.load, "box_width": task.box_width,
        "box_height": task.box_height,
        "table_edge": table.front_edge_x if table else 0.0, "table_top": top,
        "table_underside": underside,
        "tolerance": task.tolerance, "edge_clearance": task.table_tolerance,
        "floor": task.floor_z - slack["floor"],
        "strength_flexion": s_f, "strength_extension": s_e,
        "cg_margin": options.cg_margin, "mgh": subject.mass * GRAVITY * subject.height,
        "stability_margin": options.stability_margin, "cg_start_x": cg0[0], "cg_end_z": cg1[2],
        "height": subject.height, "head_axis": head_axis,
        "jerk_weight": options.jerk_weight * smoothing,
        "jerk_change_weight": options.jerk_change_weight * smoothing,
        # By the lift time only: scaled by the held effort too (up to 11 on the
        # population benchmark), the term took over heavy lifts' criteria and
        # their starts ran out of their budgets; people hold a heavy load close.
        "box_path_weight": options.box_path_weight * smoothing_scale(task.duration),
        "body": dynamics.numbers.values,
    }
