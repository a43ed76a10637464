"""Postures: from the paper's segment angles or from where the box is (inverse kinematics)."""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from liftsim.body.angles import segment_deg_to_joint
from liftsim.body.dynamics import Dynamics
from liftsim.body.model import JOINT_NAMES, POINT_INDEX
from liftsim.errors import InputError
from liftsim.subject import Subject
from liftsim.task import Posture, Task

#: What the inverse kinematics prefers when many postures reach the box: the
#: deviation from upright standing with the elbows a little flexed, weighted so
#: that knees and shoulders move more freely than the ankle, plus a cost on the
#: trunk's lean from the vertical (so floor lifts come out as the semi-squat that
#: untrained lifters choose rather than a straight-legged stoop where the reach
#: allows it), with the whole-body CG (load included) drawn to the quiet-stance
#: centre of pressure and kept inside the feet with a margin (see below).
NATURAL_POSTURE = np.radians([0.0, 0.0, 0.0, 0.0, 20.0])
POSTURE_WEIGHTS = np.array([8.0, 0.1, 0.5, 0.3, 0.5])
TRUNK_WEIGHT = 2.0
#: Weight on the CG's distance from the quiet-stance CoP, per (foot length)^2:
#: a CG one tenth of a foot length off costs as much as about 18 deg of trunk
#: lean. The ankle weight (8, was 2 before the CG target) keeps the shank from
#: tilting back to move the hips behind the heels: for the paper's floor box the
#: posture is a stoop with the knees a little bent (ankle -9, knee 15 deg)
#: rather than straight legs tilted back 18 deg at the ankle.
COM_WEIGHT = 20.0
REACH_TOLERANCE = 1e-6  # [m]

#: Where the static CoP (= the CG of body and load, at rest) is drawn to: the
#: centre of pressure of quiet standing, "about 5 cm anterior to the ankle joint
#: (under the navicular bone)" (C. Kirtley, *Clinical Gait Analysis: Theory and
#: Practice*, Elsevier 2006, ch. 4 "Biomechanics of standing"). 5 cm is 0.19 of
#: a 0.27 m adult foot (0.152 H at H = 1.75 m, Winter); with the ankle at 0.25 of
#: the foot length from the heel (anthropometry.ANKLE_FROM_HEEL) the target is
#: 0.44 of the foot length from the heel, scaled so it fits every body size.
QUIET_STANCE_COP = 0.44  # fraction of the heel-toe length, from the heel [-]

#: The end postures keep their static CoP at least this far inside heel and toe:
#: a tenth of the foot length (2.7 cm at H = 1.8 m), never less than 2 cm. A CoP
#: on the very edge of the foot is a posture one is about to fall out of; the
#: margin leaves room for the OCP's own balance rule and for sway.
SUPPORT_MARGIN_FRACTION = 0.10  # of the heel-toe length [-]
SUPPORT_MARGIN_MIN = 0.02  # [m]


def support_margin(heel: float, toe: float) -> float:
    """Margin the end postures keep from heel and toe [m].

    Args:
        heel: heel x [m]
        toe: toe x [m]
    """
    return max(SUPPORT_MARGIN_MIN, SUPPORT_MARGIN_FRACTION * (toe - heel))


def _support_x(dynamics: Dynamics) -> tuple[float, float]:
    """Heel and toe x [m]; they sit on the fixed base, so any q gives them."""
    zero = np.zeros(5)
    p = np.array(dynamics.points(zero, zero, zero)[0])
    return float(p[0, POINT_INDEX["heel"]]), float(p[0, POINT_INDEX["toe"]])


def static_cop(dynamics: Dynamics, q: np.ndarray, load: float) -> float:
    """Centre of pressure x of a posture held at rest [m]: the CG of body and load.

    At rest the ground reaction balances the weight alone, so its line of action
    passes through the whole-body centre of gravity (feet and load included).

    Args:
        dynamics: the subject's dynamics
        q: joint angles [rad]
        load: box mass at the grip [kg]
    """
    return float(np.array(dynamics.com(np.asarray(q, dtype=float), load)[1]).ravel()[0])


def check_balanced(dynamics: Dynamics, q: np.ndarray, load: float, field: str,
                   value: object, margin: float = 0.0) -> float:
    """Check that a posture's static CoP lies on the feet, ``margin`` inside heel and toe.

    Args:
        dynamics: the subject's dynamics
        q: joint angles [rad]
        load: box mass [kg]
        field: input name for the error, e.g. ``"task.start.segment_angles_deg"``
        value: the input value to report
        margin: distance kept from heel and toe [m]

    Returns:
        The static CoP x [m].

    Raises:
        InputError: the CoP lies outside [heel + margin, toe - margin].
    """
    heel, toe = _support_x(dynamics)
    cop = static_cop(dynamics, q, load)
    if heel + margin - 1e-9 <= cop <= toe - margin + 1e-9:
        return cop
    where = (f"{cop - toe:.3f} m in front of the toe" if cop > toe else
             f"{heel - cop:.3f} m behind the heel" if cop < heel else
             f"within {margin:.3f} m of the {'toe' if cop > (heel + toe) / 2 else 'heel'}")
    posture = field.split(".")[1] if field.startswith("task.") else field
    raise InputError(
        field, value,
        f"a posture whose static centre of pressure lies on the feet, between the heel "
        f"at x = {heel + margin:.3f} m and the toe at x = {toe - margin:.3f} m"
        + (f" (a margin of {margin:.3f} m)" if margin > 0 else ""),
        hint=f"held at rest, the {posture} posture with the {load:g} kg load has its CoP at "
             f"x = {cop:.3f} m, "
             f"{where}; the person would fall {'forward' if cop > toe - margin else 'backward'}",
    )


@functools.lru_cache(maxsize=32)
def _ik_solver(dynamics: Dynamics) -> ca.Function:
    q = ca.SX.sym("q", 5)
    target = ca.SX.sym("target", 2)
    m_load = ca.SX.sym("m_load")
    zero = ca.SX.zeros(5)
    p, _, _ = dynamics.points(q, zero, zero)

    grip = p[[0, 2], POINT_INDEX["grip"]]
    _, cg = dynamics.com(q, m_load)
    heel, toe = p[0, POINT_INDEX["heel"]], p[0, POINT_INDEX["toe"]]
    foot = toe - heel
    target_cop = heel + QUIET_STANCE_COP * foot
    cost = ca.sumsqr(ca.DM(np.sqrt(POSTURE_WEIGHTS)) * (q - ca.DM(NATURAL_POSTURE)))
    trunk_lean = -q[0] + q[1] - q[2]  # trunk angle from the vertical [rad]
    cost += TRUNK_WEIGHT * trunk_lean**2
    cost += COM_WEIGHT * ((cg[0] - target_cop) / foot) ** 2
    # At rest the CoP is the CG's projection; both its distances to the feet's
    # edges must exceed the margin (the feet are the fixed base, so heel and toe
    # are constants here).
    margin = support_margin(*_support_x(dynamics))
    g = ca.vertcat(grip - target, cg[0] - heel - margin, toe - margin - cg[0])
    # The range of motion enters as the solver's lbx/ubx, per call.
    nlp = {"x": q, "p": ca.vertcat(target, m_load), "f": cost, "g": g}
    # No bound relaxation: the posture must lie inside the range of motion exactly,
    # since it is checked against it again when given back as segment angles.
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
            "ipopt.bound_relax_factor": 0.0}
    return ca.nlpsol("posture_ik", "ipopt", nlp, opts)


def posture_for_box(
    dynamics: Dynamics, subject: Subject, box_center: tuple[float, float], load: float,
    field: str = "task.posture.box_center",
) -> np.ndarray:
    """Find the natural posture that holds the box centre at a point.

    Args:
        dynamics: the subject's dynamics
        subject: gives the range of motion
        box_center: (x, z) of the box centre in the world frame [m]
        load: box mass [kg], it moves the CG that must stay over the feet
        field: input name used in error messages

    Returns:
        Joint angles [rad] within the range of motion whose static centre of
        pressure (the CG of body and load) lies within :func:`support_margin` of
        neither heel nor toe, drawn towards :data:`QUIET_STANCE_COP`.

    Raises:
        InputError: no such posture reaches the point.
    """
    solver = _ik_solver(dynamics)
    lo, hi = subject.rom_rad()
    best: tuple[float, np.ndarray] | None = None
    # A few starts: the problem has a squat-like and a stoop-like branch.
    for guess in (np.radians([10, 60, 60, 30, 20]), np.radians([0, 10, 90, 10, 10]),
                  np.radians([15, 110, 110, 50, 30]), np.zeros(5),
                  np.radians([20, 90, 100, 60, 10])):
        sol = solver(x0=np.clip(guess, lo, hi), lbx=lo, ubx=hi, lbg=[0, 0, 0, 0],
                     ubg=[0, 0, np.inf, np.inf], p=[*box_center, load])
        q = np.array(sol["x"]).ravel()
        residual = float(np.max(np.abs(np.array(sol["g"]).ravel()[:2])))
        if residual > REACH_TOLERANCE or np.any(np.array(sol["g"]).ravel()[2:] < -1e-8):
            continue
        if best is None or float(sol["f"]) < best[0]:
            best = (float(sol["f"]), q)
    if best is None:
        heel, toe = _support_x(dynamics)
        margin = support_margin(heel, toe)
        raise InputError(field, tuple(box_center),
                         "a point the subject can reach within the range of motion while "
                         f"the CG (load included) stays between x = {heel + margin:.3f} and "
                         f"{toe - margin:.3f} m, {margin:.3f} m inside heel and toe")
    return best[1]


def resolve_posture(
    posture: Posture, dynamics: Dynamics, subject: Subject, load: float, field: str
) -> np.ndarray:
    """Turn a :class:`Posture` into joint angles; check the range of motion and balance.

    Postures from a box position come from :func:`posture_for_box`, statically
    balanced with the margin of :func:`support_margin`; given segment angles must
    have their static centre of pressure on the feet.

    Args:
        posture: segment angles or a box position
        dynamics: the subject's dynamics
        subject: gives the range of motion
        load: box mass [kg]
        field: input name used in error messages, e.g. ``"task.start"``

    Returns:
        Joint angles [rad].

    Raises:
        InputError: the angles leave the range of motion, or their static CoP lies
            outside the feet (the message names the posture, the CoP and heel/toe).
    """
    if posture.box_center is not None:
        return posture_for_box(dynamics, subject, posture.box_center, load, f"{field}.box_center")
    q = segment_deg_to_joint(np.array(posture.segment_angles_deg))
    lo, hi = subject.rom_rad()
    for k, joint in enumerate(JOINT_NAMES):
        if not lo[k] - 1e-9 <= q[k] <= hi[k] + 1e-9:
            raise InputError(
                f"{field}.segment_angles_deg", posture.segment_angles_deg,
                f"a posture within the range of motion: {joint} angle "
                f"[{np.degrees(lo[k]):g}, {np.degrees(hi[k]):g}] deg",
                hint=f"these angles put the {joint} at {np.degrees(q[k]):.1f} deg",
            )
    q = np.clip(q, lo, hi)  # only rounding noise (1e-9 rad) is removed here
    # Given angles need only stand on the feet; the margin is the IK's own choice.
    check_balanced(dynamics, q, load, f"{field}.segment_angles_deg", posture.segment_angles_deg)
    return q


def end_postures(subject: Subject, task: Task, dynamics: Dynamics,
                 contact_tolerance: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles of the start and end postures [rad], validated against the task.

    Args:
        subject: who lifts
        task: the lift
        dynamics: the subject's dynamics
        contact_tolerance: how far a box resting on the floor or the table may sink
            into it [m]: contact within it is contact (a centre typed to the
            millimetre, or an IK posture rounded, is not refused)
    """
    q0 = resolve_posture(task.start, dynamics, subject, task.load, "task.start")
    q1 = resolve_posture(task.end, dynamics, subject, task.load, "task.end")
    zero = np.zeros(5)
    for name, q in (("start", q0), ("end", q1)):
        grip = np.array(dynamics.points(q, zero, zero)[0])[[0, 2], POINT_INDEX["grip"]]
        bottom, top = grip[1] - task.box_height / 2, grip[1] + task.box_height / 2
        if bottom < task.floor_z - contact_tolerance:
            raise InputError(f"task.{name}", tuple(np.round(grip, 4)),
                             f"a posture that keeps the box above the floor at "
                             f"{task.floor_z:g} m (within the contact tolerance, "
                             f"{1000 * contact_tolerance:g} mm)",
                             hint=f"the box bottom is at {bottom:.4f} m")
        table = task.table
        if table is None:
            continue
        front = grip[0] + task.box_width / 2
        on_top = bottom >= table.top_height - contact_tolerance
        in_front = front <= table.front_edge_x + contact_tolerance
        below = (table.open_below
                 and top <= table.top_height - table.thickness + contact_tolerance)
        if not (on_top or in_front or below):
            raise InputError(
                f"task.{name}", tuple(np.round(grip, 4)),
                "a box position on the table top, in front of its edge or under its top",
                hint=f"the box ({bottom:.3f}-{top:.3f} m high, front at {front:.3f} m) "
                     f"cuts the table top at {table.top_height:.3f} m past its edge at "
                     f"{table.front_edge_x:.3f} m",
            )
    return q0, q1
