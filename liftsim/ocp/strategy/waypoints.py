"""Postures a lift must pass through, found before the solve: the way out from under a table.

A box that starts under the top slab of an open table must come back until its
front face is behind the edge (less ``Task.table_tolerance``) before it can rise. At that
instant it is below the underside and in front of the legs, which stand on the
fixed feet. :func:`exit_posture` looks for a posture that holds it there, clear
of the body's obstacles (:mod:`liftsim.body.outline`), within the range of
motion and with the centre of gravity over the feet; when none exists, no lift
does, and :func:`check_exit` refuses the task at once instead of leaving the
solver to find out after hundreds of iterations (or, on a coarse grid, to
tunnel between its samples through the shins).

The search is static: it asks the centre of gravity (load included) to lie
between heel and toe, with no margin, where the solved lift's balance rule asks
the same of the centre of pressure, with a margin. A slow lift's centre of
pressure is near its centre of gravity, so a task refused here is one the
solver could not solve either.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from liftsim.body.dynamics import Dynamics
from liftsim.body.model import POINT_INDEX
from liftsim.errors import InfeasibleError
from liftsim.ocp.formulation.rules import (
    obstacle_segments,
    squared_distance_to_box,
    squared_distance_to_segment,
)
from liftsim.options import Options
from liftsim.subject import Subject
from liftsim.task import Task

#: The points the obstacles are built from, in the order of the IK's function.
_POINTS = ("grip", "ankle", "knee", "hip", "shoulder", "head")
#: How far the found posture may reach into an obstacle, and its centre of gravity
#: beyond heel or toe [m]: the check refuses only what the solver could not do,
#: and the paper's lift leaves the table touching the trunk at the underside.
LENIENCY = 0.005
#: Points along a capsule's core whose distance from the box is kept: 8 pieces,
#: shorter than any box (the trunk's core is about 0.3 H).
_ALONG = tuple(np.linspace(0.0, 1.0, 9))
#: IK starts: squat- and stoop-like branches, leaning back and upright [rad].
_STARTS_DEG = ((10, 60, 60, 30, 20), (0, 10, 90, 10, 10), (15, 110, 110, 50, 30),
               (0, 0, 0, 0, 0), (20, 90, 100, 60, 10), (-10, 20, 40, 80, 60))


@functools.lru_cache(maxsize=8)
def _exit_solver(dynamics: Dynamics, shapes: tuple[str, ...]) -> ca.Function:
    """IK: a posture holding the box at (x, z), z free in a band, clear of ``shapes``."""
    q = ca.SX.sym("q", 5)
    z = ca.SX.sym("z")
    # parameters: x, width, height, load, body height H, head axis, heel, toe, q_ref (5)
    p = ca.SX.sym("p", 13)
    x, w, h, load, height, head_axis, heel, toe = (p[i] for i in range(8))
    q_ref = p[8:13]
    pos = dynamics.positions(_POINTS)(q)
    points = {name: (pos[0, i], pos[2, i]) for i, name in enumerate(_POINTS)}
    _, cg = dynamics.com(q, load)
    rows = [points["grip"][0] - x, points["grip"][1] - z, cg[0] - heel + LENIENCY,
            toe + LENIENCY - cg[0]]
    segments = obstacle_segments(points, {"height": height, "head_axis": head_axis})
    for shape in shapes:
        a, b, r = segments[shape]
        # The OCP's rows (ends and box corners) see no overlap of a segment that
        # crosses the box whole, which no continuous motion from a clear start
        # reaches but a posture search can: points along the core close that gap.
        ends = [a] if shape == "head" else [
            (a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])) for u in _ALONG]
        sq = [squared_distance_to_box(e[0], e[1], x, z, w / 2, h / 2) for e in ends]
        if shape != "head":
            sq += [squared_distance_to_segment(x + sx * w / 2, z + sz * h / 2, a, b)
                   for sx in (-1, 1) for sz in (-1, 1)]
        rows += [(d - r**2) / (2 * r) + LENIENCY for d in sq]
    cost = ca.sumsqr(q - q_ref)
    nlp = {"x": ca.vertcat(q, z), "p": p, "f": cost, "g": ca.vertcat(*rows)}
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-8,
            "ipopt.max_iter": 200, "ipopt.bound_relax_factor": 0.0}
    return ca.nlpsol("exit_ik", "ipopt", nlp, opts)


def exit_posture(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
                 q0: np.ndarray, head_axis: float) -> tuple[np.ndarray, float] | None:
    """A posture holding the box just out from under the table top, if the box starts there.

    Args:
        subject: who lifts (range of motion, height)
        task: the lift
        options: which body obstacles are on
        dynamics: the subject's dynamics
        q0: the start posture [rad]
        head_axis: the hip-to-vertex distance of the upright body [m]

    Returns:
        (posture [rad], box centre height [m]), or None when the box does not
        start under the slab. Raises nothing: :func:`check_exit` judges.

    Raises:
        LookupError: the box starts under the slab and no posture holds it out.
    """
    table = task.table
    if table is None or not table.open_below or not options.constraints.box_table:
        return None
    zero = np.zeros(5)
    grip = np.array(dynamics.points(q0, zero, zero)[0])[[0, 2], POINT_INDEX["grip"]]
    w, h = task.box_width, task.box_height
    # The OCP's underside: contact within the tolerance is contact.
    underside = table.top_height - table.thickness + options.contact_tolerance
    exit_x = table.front_edge_x - task.table_tolerance - w / 2
    if grip[0] <= exit_x or grip[1] + h / 2 > underside + 1e-9:
        return None
    shapes = tuple(s for s in ("head", "trunk", "thigh", "shin")
                   if getattr(options.constraints, f"box_{s}"))
    solver = _exit_solver(dynamics, shapes)
    out = dynamics.feet()
    feet = [float(out["heel_x"]), float(out["toe_x"])]
    lo, hi = subject.rom_rad()
    z_lo, z_hi = h / 2, underside - h / 2
    if z_hi < z_lo:
        raise LookupError("the box is taller than the space under the top")
    params = [exit_x, w, h, task.load, subject.height, head_axis, *feet, *q0]
    n_rows = 4 + sum(1 if s == "head" else len(_ALONG) + 4 for s in shapes)
    # Inside the box's height band a point's distance from it does not depend on the
    # height, so the solver cannot climb out of a low start: start at several heights.
    for z0 in (z_hi, (z_lo + z_hi) / 2, float(np.clip(grip[1], z_lo, z_hi))):
        for start in [q0, *np.radians(_STARTS_DEG)]:
            sol = solver(x0=[*np.clip(start, lo, hi), z0], p=params, lbx=[*lo, z_lo],
                         ubx=[*hi, z_hi], lbg=[0.0] * n_rows,
                         ubg=[0.0, 0.0] + [np.inf] * (n_rows - 2))
            g = np.array(sol["g"]).ravel()
            if np.max(np.abs(g[:2])) <= 1e-6 and np.min(g[2:]) >= -1e-6:
                x = np.array(sol["x"]).ravel()
                return x[:5], float(x[5])
    raise LookupError(f"no posture holds the box centre at x = {exit_x:.2f} m between "
                      f"z = {z_lo:.2f} and {z_hi:.2f} m clear of the {', '.join(shapes)} "
                      "with the CG over the feet")


def check_exit(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
               q0: np.ndarray, head_axis: float) -> tuple[np.ndarray, float] | None:
    """:func:`exit_posture`, or :class:`~liftsim.errors.InfeasibleError` when there is none."""
    try:
        return exit_posture(subject, task, options, dynamics, q0, head_axis)
    except LookupError as exc:
        edge = task.table.front_edge_x
        raise InfeasibleError(
            f"the box starts under the table top and cannot come out: before it can rise, its "
            f"front must be behind the edge at x = {edge:.2f} m (less the "
            f"{task.table_tolerance:g} m edge clearance), and {exc}. Start the box in front "
            "of the edge, move the table back or use a narrower box",
            constraint="layout.box_table") from None


def through(q0: np.ndarray, via: np.ndarray, q1: np.ndarray, duration: float, n: int
            ) -> tuple[np.ndarray, ...]:
    """A start motion from q0 through ``via`` to q1, at rest at all three.

    Two rest-to-rest quintics, timed in proportion to their joint-space lengths:
    a first guess that passes the way out from under the table instead of
    through it, for the mode schedule to be read off.

    Args:
        q0: start posture [rad]
        via: the posture to pass [rad]
        q1: end posture [rad]
        duration: lift time [s]
        n: intervals

    Returns:
        (time, q, qd, qdd, jerk) at n + 1 nodes (jerk per interval).
    """
    first, second = np.linalg.norm(via - q0), np.linalg.norm(q1 - via)
    share = float(np.clip(first / max(first + second, 1e-9), 0.15, 0.85))
    time = np.linspace(0.0, duration, n + 1)
    q, qd, qdd = (np.zeros((n + 1, 5)) for _ in range(3))
    for a, b, t0, t1 in ((q0, via, 0.0, share * duration), (via, q1, share * duration, duration)):
        span = t1 - t0
        on = (time >= t0) & (time <= t1)
        s = (time[on] - t0) / span
        delta = (b - a)[None, :]
        q[on] = a + (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * delta
        qd[on] = ((30 * s**2 - 60 * s**3 + 30 * s**4) / span)[:, None] * delta
        qdd[on] = ((60 * s - 180 * s**2 + 120 * s**3) / span**2)[:, None] * delta
    jerk = np.diff(qdd, axis=0) / np.diff(time)[:, None]
    return time, q, qd, qdd, jerk
