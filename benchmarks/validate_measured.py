"""Validate liftsim against the measured lifts of the Beca-Filip/box-lifting data set.

Run with ``python benchmarks/validate_measured.py DATA_DIR`` where DATA_DIR is a
checkout of https://github.com/Beca-Filip/box-lifting (or its ``raw_data``
folder). The data carry no licence, so they are not in this repository.

For every floor-to-table lift of subjects S1 and S3-S7 (S2 is held out for an
independent check and is never loaded here), the script builds the task from
the measured subject (height, mass), box (0.33 x 0.248 m, 10.5 kg), table,
lift-off and placement postures and duration, solves it with liftsim, and
prints per segment the RMSE and Pearson r of the segment angles over
normalised time, the centre of pressure against the force plate, and the
predicted against the measured peak height of the box centre; then a summary.

The adaptations, each printed with the lift it concerns:

* Range of motion: a squat lift-off needs more ankle dorsiflexion (31-40 deg
  measured), knee and hip flexion (up to 137 and 143 deg) than liftsim's
  clinical defaults (20, 135, 125 deg), so each subject's range is widened to
  the measured extremes of the lift plus ``--rom-margin``.
* Shin rule: liftsim's body has Winter's segment lengths, not the subject's, so
  the measured postures put the box where the measured box was not (at lift-off
  5-17 cm nearer the body and 4-12 cm higher). In a squat lift-off that puts
  the box's rear edge behind the model's knee while the box is below it, which
  liftsim's ``box_shin`` rule (not in the paper) forbids; where an end posture
  breaks it, the rule is turned off for that lift (marked ``*``).
* Continuation (``--continuation auto``, the default): liftsim's first,
  smooth stage keeps the box in front of the knee at every sample, the fixed
  start node included. Where an end posture, on the model, has the box's rear
  edge not in front of the knee plus the tolerance (every ``*`` lift: the knee
  is then above the box, so the paper's box-knee rule itself holds), that stage
  is infeasible by construction (reported as ``layout.box_knee``), so the lift
  is solved without it (marked ``c``); the full problem enforces the paper's
  rule unchanged.
* Balance: where an end posture's static centre of pressure with the load, on
  the model, lies less than the balance margin behind the model's toe (S1's
  placements: 0.1-1.3 cm in front of it, or within 1.1 cm behind it), its
  lower-leg angle is raised by the least multiple of 0.1 deg that brings it
  there (marked ``b``, the change in the last column).
* Body rules at an end posture: where liftsim refuses an end posture because
  the box lies inside another body shape (thigh, trunk, head), that rule is
  turned off for the lift, reported in the last column.
* Edge clearance (``--edge-clearance``, default :data:`EDGE_CLEARANCE`): the
  room the box keeps before the table's edge until it is above the top
  (``Task.edge_clearance``) is the median of what the lifts of S1 and S3-S7
  show (3.7-14.4 cm, median 9.4), in place of the paper's 2 cm tolerance;
  ``measured`` gives each lift its own, ``paper`` the tolerance.
  A lift whose end posture has the box's rear behind the model's knee (the
  ``c`` lifts: every one of S1 and S3, two of S4) keeps the tolerance: its
  box must come forward past the knee as it rises, and with 9 cm before the
  edge 13 of the 15 lifts of S1 and S3 stopped at their iteration limit.
* Table: the measured one (``--table measured``, the default), so the model's
  box ends 2-9 cm above its top. ``--table placed`` moves the table with the
  model's box (top to the box bottom in the end posture, front edge by the
  box's horizontal offset); with it both S4 lifts tried were infeasible
  (box_table, main 8ad0634), so it is not the default.

Kinetics (issue 20): each measured lift is also run through inverse dynamics
(``liftsim.analysis.kinetics``: the model driven by the measured angles,
low-passed at ``--cutoff-hz``), and the predicted joint moments are compared
with those (RMSE in N m and in % of the inverse-dynamics peak, r), as are the
peak L5/S1 compression and moment; the inverse-dynamics centre of pressure is
compared with the force plate beside the predicted one.

Strength: ``--strength paper`` (liftsim's default) or ``population`` (the
subject's age from ``subjects_info.xlsx`` and ``--sex``, which the data set
does not give: an assumption, printed).

Solves are single runs on a shared machine: the times are indicative only.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

import liftsim
from liftsim.analysis.boxlifting import BoxLift, load_dataset, missing_trials
from liftsim.analysis.boxlifting_io import read_subjects
from liftsim.analysis.kinetics import CUTOFF_HZ, compare_kinetics, inverse_dynamics
from liftsim.analysis.measured import SEGMENT_LABELS, compare
from liftsim.body.angles import segment_deg_to_joint
from liftsim.body.anthropometry import GRIP_ALONG_HAND
from liftsim.body.dynamics import Dynamics, dynamics_for
from liftsim.body.model import POINT_NAMES, load_model
from liftsim.body.posture import end_postures, static_cop
from liftsim.errors import InfeasibleError, InputError, LiftsimError
from liftsim.ocp.strategy.solve import solve
from liftsim.options import CONSTRAINT_CLASSES, Constraints, Options
from liftsim.subject import DEFAULT_ROM_LOWER_DEG, DEFAULT_ROM_UPPER_DEG, PerJoint
from liftsim.task import Posture, Table, Task

SUBJECTS = (1, 3, 4, 5, 6, 7)  # never 2: held out
SHORT = ("shank", "thigh", "trunk", "uparm", "forarm")
GRIP, KNEE = POINT_NAMES.index("grip"), POINT_NAMES.index("knee")
#: Room the box keeps before the table's edge until it is above the top [m]: the
#: median of :attr:`BoxLift.measured_edge_clearance` over the 36 squat lifts of S1
#: and S3-S7 (3.7-14.4 cm), in place of the paper's 2 cm tolerance.
EDGE_CLEARANCE = 0.094


def widened_subject(lift: BoxLift, margin_deg: float, extra_rad: np.ndarray | None = None,
                    strength: dict | None = None):
    """The lift's subject with the range of motion widened to the measured extremes.

    Args:
        lift: the measured lift
        margin_deg: added beyond the extremes [deg]
        extra_rad: (k, 5) further joint angles to admit (adapted end postures) [rad]
        strength: Subject fields of the strength (sex, age, ...); none: the paper's
    """
    q = lift.measured.joint_angles_rad
    if extra_rad is not None:
        q = np.vstack([q, extra_rad])
    q = np.degrees(q)
    lo = np.minimum(DEFAULT_ROM_LOWER_DEG.as_array(), np.floor(q.min(axis=0)) - margin_deg)
    hi = np.maximum(DEFAULT_ROM_UPPER_DEG.as_array(), np.ceil(q.max(axis=0)) + margin_deg)
    return lift.subject(rom_lower_deg=PerJoint(*lo), rom_upper_deg=PerJoint(*hi),
                        **(strength or {}))


def _dynamics(lift: BoxLift) -> Dynamics:
    return dynamics_for(load_model(lift.height, lift.mass,
                                   grip_along_hand=lift.grip_along_hand))


def end_joint_angles(task: Task) -> np.ndarray:
    """(2, 5) joint angles of the task's start and end postures [rad]."""
    return np.stack([segment_deg_to_joint(np.array(p.segment_angles_deg))
                     for p in (task.start, task.end)])


def _model_points(lift: BoxLift, column: int, q: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    dyn, zero = _dynamics(lift), np.zeros(5)
    if q is None:
        q = lift.measured.joint_angles_rad[[0, -1]]
    return tuple(np.array(dyn.points(q[k], zero, zero)[0])[[0, 2], column] for k in (0, -1))


def model_box(lift: BoxLift, q: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Box centre (x, z) the model's hand holds in the start and end postures [m].

    Args:
        lift: the measured lift
        q: (2, 5) joint angles of the start and end postures [rad]; default
            the measured ones
    """
    return _model_points(lift, GRIP, q)


def knee_clearance(lift: BoxLift, tolerance: float, q: np.ndarray | None = None
                   ) -> tuple[float, float]:
    """How far the box's rear edge lies in front of the model's knee plus the tolerance [m].

    At the start and end postures (``q`` as for :func:`model_box`); negative
    when the box is not "in front of the knee", the first alternative of the
    paper's box-knee rule. The rule itself may still hold there (the knee above
    the box), but liftsim's continuation stage (``smooth``) enforces that first
    alternative at every sample, the fixed start node included, so a negative
    value makes that stage infeasible by construction.
    """
    boxes, knees = model_box(lift, q), _model_points(lift, KNEE, q)
    return tuple(float(box[0] - lift.box_width / 2 - (knee[0] + tolerance))
                 for box, knee in zip(boxes, knees, strict=True))


def broken_shin_rule(lift: BoxLift, tolerance: float, q: np.ndarray | None = None) -> bool:
    """Whether a start or end posture, on liftsim's body, puts the box into the shins.

    liftsim's ``box_shin`` rule (not the paper's) wants a box lower than the knee
    to have its rear edge in front of the knee; the model's shorter reach puts
    the squat lift-off box behind it.
    """
    boxes, knees = model_box(lift, q), _model_points(lift, KNEE, q)
    return any(box[1] - lift.box_height / 2 < knee[1]
               and box[0] - lift.box_width / 2 < knee[0] + tolerance
               for box, knee in zip(boxes, knees, strict=True))


def support(lift: BoxLift) -> tuple[float, float]:
    """Heel and toe x of the model's foot [m]."""
    zero = np.zeros(5)
    p = np.array(_dynamics(lift).points(zero, zero, zero)[0])
    return float(p[0, POINT_NAMES.index("heel")]), float(p[0, POINT_NAMES.index("toe")])


def balanced_angles(lift: BoxLift, angles_deg: tuple[float, ...], margin: float,
                    step_deg: float = 0.1, max_deg: float = 10.0
                    ) -> tuple[tuple[float, ...], float]:
    """The posture leant back at the ankle until, on the model, it balances with a margin.

    The model's segment lengths are Winter's, not the subject's, so a measured
    posture that stands on the subject's feet may hold its static centre of
    pressure (with the load) in front of the model's toe; the OCP's balance rule
    wants it ``margin`` behind the toe at every sample, and the samples next to
    the fixed end node are nearly at rest there. Only the lower-leg angle is
    changed, the least (in ``step_deg`` steps) that brings the CoP behind the
    toe by ``margin``: it moves the body above the knees back without changing
    any other segment's orientation.

    Args:
        lift: gives the model (height, mass) and the load
        angles_deg: the five segment angles [deg]
        margin: distance the static CoP keeps behind the toe [m]
        step_deg: search step [deg]
        max_deg: largest change tried [deg]

    Returns:
        The segment angles [deg] and the change of the lower-leg angle [deg]
        (0 when the posture already balances; then the angles are unchanged).

    Raises:
        InputError: no change up to ``max_deg`` balances it.
    """
    dyn = _dynamics(lift)
    heel, toe = support(lift)
    angles = np.array(angles_deg, dtype=float)
    for k in range(int(round(max_deg / step_deg)) + 1):
        trial = angles + np.array([k * step_deg, 0, 0, 0, 0])
        cop = static_cop(dyn, segment_deg_to_joint(trial), lift.load)
        if cop <= toe - margin and cop >= heel + margin:
            return (tuple(float(a) for a in trial) if k else tuple(angles_deg)), k * step_deg
    raise InputError("validate.balanced_angles", angles_deg,
                     f"a posture that balances after leaning back by at most {max_deg:g} deg",
                     hint=lift.name)


def adapt_task(lift: BoxLift, task: Task, margin: float) -> tuple[Task, list[str]]:
    """Lean back the end postures whose static CoP the model's balance rule refuses.

    Returns:
        The task and one note per changed posture, e.g. ``"end shank +1.9 deg"``.
    """
    notes, changes = [], {}
    for name in ("start", "end"):
        angles, delta = balanced_angles(lift, getattr(task, name).segment_angles_deg, margin)
        if delta:
            changes[name] = Posture(segment_angles_deg=angles)
            notes.append(f"{name} shank {delta:+.1f} deg")
    return replace(task, **changes), notes


def _clearance(text: str) -> str:
    if text in ("measured", "paper"):
        return text
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: a length [m], 'measured' or 'paper'") from None
    if not 0.0 <= value <= 0.5:
        raise argparse.ArgumentTypeError(f"{text}: accepted [0, 0.5] m")
    return text


def fitted_grip(lift: BoxLift, table_mode: str, margin: float, rom_margin: float,
                strength: dict | None, contact_tolerance: float, step: float = 0.01
                ) -> tuple[BoxLift, Task, list[str]]:
    """The lift's task, its grip brought nearer the hand until the end boxes clear floor and table.

    On the model's body (Winter's segment lengths, not the subject's) the
    measured end postures put a box held at its measured place beyond the wrist
    up to about a centimetre into the floor or the table top. The grip is then
    moved towards the paper's 0.5 hand lengths in ``step`` steps, to the first
    place where liftsim accepts both end postures, and the change is noted.

    Returns:
        The lift with that grip, its task (end postures leant back as
        :func:`adapt_task` does) and the notes.
    """
    measured = lift.grip_along_hand
    places = np.arange(measured, min(measured, GRIP_ALONG_HAND) - 1e-9, -step)
    for k, place in enumerate(places):
        fitted = replace(lift, grip_along_hand=round(float(place), 4))
        task, notes = adapt_task(fitted, fitted.task(table=task_table(fitted, table_mode)),
                                 margin)
        subject = widened_subject(fitted, rom_margin, end_joint_angles(task), strength)
        try:
            end_postures(subject, task, _dynamics(fitted), contact_tolerance)
        except InputError:
            if k == len(places) - 1:
                raise
            continue
        if k:
            notes.append(f"grip {fitted.grip_along_hand:.2f} (measured {measured:.2f})")
        return fitted, task, notes
    raise AssertionError("unreachable: the last place raises")


def task_table(lift: BoxLift, mode: str) -> Table | None:
    """The table of the task, see the module docstring."""
    if mode == "none":
        return None
    if mode == "measured":
        return lift.table
    _, end = model_box(lift)
    shift = end[0] - lift.box_center[-1, 0]
    return replace(lift.table, front_edge_x=lift.table.front_edge_x + shift,
                   top_height=end[1] - lift.box_height / 2)


def _score(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    rmse = float(np.sqrt(np.mean((a - b) ** 2))) if a.size else float("nan")
    moving = a.size > 2 and a.std() > 0 and b.std() > 0
    r = float(np.corrcoef(a, b)[0, 1]) if moving else float("nan")
    return rmse, r


def blend_rmse(lift: BoxLift) -> dict[str, float]:
    """RMSE of a minimum-jerk blend between the measured end postures, per segment [deg].

    A reference that needs no model: what "the same postures, smoothly joined"
    scores, so a prediction's RMSE can be read against it.
    """
    angles, s = lift.measured.segment_angles_deg, lift.measured.time / lift.duration
    blend = angles[0] + (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * (angles[-1] - angles[0])
    rmse = np.sqrt(np.mean((blend - angles) ** 2, axis=0))
    return dict(zip(SEGMENT_LABELS, map(float, rmse), strict=True))


def validate(lift: BoxLift, options: Options, table_mode: str, rom_margin: float,
             samples: int, continuation: str = "auto", strength: dict | None = None,
             cutoff_hz: float = CUTOFF_HZ, figures: Path | None = None,
             clearance_behind_knee: bool = False) -> dict:
    """Solve one lift and score it; a failure is reported, not raised.

    Args:
        lift: the measured lift
        options: the solve's options (constraints may be turned off per lift, see below)
        table_mode: ``"measured"``, ``"placed"`` or ``"none"``
        rom_margin: range-of-motion widening beyond the measured extremes [deg]
        samples: instants of the angle comparison
        continuation: ``"auto"`` (off where an end posture has the box not in
            front of the knee, which makes liftsim's smooth stage infeasible),
            ``"on"`` or ``"off"``
        strength: Subject fields of the strength (none: the paper's)
        cutoff_hz: low-pass cut-off of the inverse dynamics [Hz]
        figures: a folder for each solved lift's figures (:func:`save_figures`), or None
        clearance_behind_knee: keep the edge clearance on a lift whose box starts
            or ends behind the model's knee (by default those keep the tolerance)

    Returns:
        The row: ``relaxed`` lists the rules turned off, ``adapted`` every other
        change to the task or the solve (all shown in the table).
    """
    row = {"lift": lift.name, "duration_s": lift.duration, "frames": list(lift.frames),
           "height_m": lift.height, "mass_kg": lift.mass, "blend_rmse_deg": blend_rmse(lift),
           "relaxed": [], "adapted": []}
    try:
        margin = options.stability_margin if options.constraints.stability else 0.0
        lift, task, notes = fitted_grip(lift, table_mode, margin, rom_margin, strength,
                                        options.contact_tolerance)
        row["adapted"] += notes
        row["grip_along_hand"] = lift.grip_along_hand
        row["edge_clearance"] = lift.edge_clearance
        q = end_joint_angles(task)
        subject = widened_subject(lift, rom_margin, q, strength)
        row["strength"] = subject.strength_label()
        if options.constraints.box_shin and broken_shin_rule(lift, task.tolerance, q):
            row["relaxed"].append("box_shin")
            options = replace(options, constraints=options.constraints.without("box_shin"))
        clearance = knee_clearance(lift, task.tolerance, q)
        row["knee_clearance_m"] = list(clearance)
        if options.constraints.box_knee and options.continuation and (
                continuation == "off" or (continuation == "auto" and min(clearance) < 0)):
            # Not a relaxation: the full problem still enforces the paper's rule.
            row["adapted"].append("no continuation")
            options = replace(options, continuation=False)
        if task.edge_clearance is not None and min(clearance) < 0 and not clearance_behind_knee:
            # The model's box starts (or ends) with its rear behind the model's knee,
            # 10-13 cm nearer the body than the measured box (S1, S3): it must come
            # forward past the knee as it rises, which leaves no room before the edge.
            row["adapted"].append("edge clearance: the tolerance (box behind the knee)")
            task = replace(task, edge_clearance=None)
            row["edge_clearance"] = None
        row["table"] = None if task.table is None else {
            "front_edge_x": task.table.front_edge_x, "top_height": task.table.top_height}
        row["start_deg"] = list(task.start.segment_angles_deg)
        row["end_deg"] = list(task.end.segment_angles_deg)
        start = time.perf_counter()
        while True:
            try:
                sol = solve(subject, task, options)
                break
            except InfeasibleError as exc:
                # The pre-solve check of a body obstacle (liftsim's, not the paper's) at
                # a fixed end posture: the same body-geometry mismatch as the shin rule.
                rule = exc.constraint.removeprefix("layout.")
                if rule not in CONSTRAINT_CLASSES["body"] or not getattr(
                        options.constraints, rule):
                    raise
                row["relaxed"].append(rule)
                row.setdefault("relaxed_why", {})[rule] = str(exc).split(";")[0]
                options = replace(options, constraints=options.constraints.without(rule))
        row["wall_s"] = time.perf_counter() - start
    except LiftsimError as exc:
        row.update(status="error", error=f"{type(exc).__name__}: {exc}")
        return row
    row.update(status=sol.status, solve_s=sol.solve_time_s, iterations=sol.iterations,
               blocking=sol.blocking, effort=sol.effort,
               stages=[f"{st.name}:{st.status}" for st in sol.stages])
    if not sol.success:
        return row
    cmp = compare(sol, lift.measured, samples=samples)
    if figures is not None:
        save_figures(sol, lift, subject, cmp, figures)
    row["rmse_deg"] = {k: cmp.rmse_deg[k] for k in (*SEGMENT_LABELS, "overall")}
    row["r"] = {k: cmp.correlation[k] for k in SEGMENT_LABELS}
    # Centre of pressure at the nodes against the force plate on the same phase.
    phase = (sol.time - sol.time[0]) / (sol.time[-1] - sol.time[0])
    if lift.cop_x is not None:
        measured_cop = np.interp(phase * lift.duration, lift.measured.time, lift.cop_x)
        rmse, r = _score(np.asarray(sol.cop_x), measured_cop)
        row["cop"] = {"rmse_m": rmse, "r": r,
                      "predicted_range_m": [float(np.min(sol.cop_x)), float(np.max(sol.cop_x))],
                      "measured_range_m": [float(np.nanmin(lift.cop_x)),
                                           float(np.nanmax(lift.cop_x))]}
    kin = inverse_dynamics(lift.measured, subject, task, cutoff_hz)
    row["kinetics"] = compare_kinetics(sol, kin, samples=samples).to_dict()
    if lift.cop_x is not None:
        rmse, r = _score(np.asarray(kin["cop_x"]), np.asarray(lift.cop_x))
        row["cop_inverse_dynamics"] = {"rmse_m": rmse, "r": r}
    dense = sol.dense(10)
    box_z = dense["box_center"][:, 1]
    dense_phase = (dense["time"] - dense["time"][0]) / (dense["time"][-1] - dense["time"][0])
    meas_phase = lift.measured.time / lift.duration
    meas_z = lift.box_center[:, 1]
    row["box"] = {
        "peak_predicted_m": float(box_z.max()), "peak_measured_m": float(meas_z.max()),
        "overshoot_predicted_m": float(box_z.max() - box_z[-1]),
        "overshoot_measured_m": float(meas_z.max() - meas_z[-1]),
        "rise_at_20pct_predicted_m": float(np.interp(0.2, dense_phase, box_z) - box_z[0]),
        "rise_at_20pct_measured_m": float(np.interp(0.2, meas_phase, meas_z) - meas_z[0]),
    }
    return row


def save_figures(sol: Any, lift: BoxLift, subject: Any, cmp: Any, folder: Path) -> None:
    """The predicted lift beside the measured one: stick figures, and the five angles.

    ``<lift>_sticks.png``: the predicted stick diagram with the measured figures
    (dashed, on the subject's model) at the same instants of normalised time;
    ``<lift>_angles.png``: predicted (solid) and measured (dashed) segment angles.
    """
    from liftsim.plots import plot_comparison, stick_diagram
    from liftsim.plots._pyplot import pyplot
    from liftsim.plots.measured import draw_measured_sticks

    plt = pyplot()
    folder.mkdir(parents=True, exist_ok=True)
    stem = lift.name.replace("/", "_")
    instants = 6
    fig = stick_diagram(sol, labels=[f"{lift.name}: predicted (solid), measured (dashed)"],
                        instants=instants, width=6.0)
    m = lift.measured
    times = m.time[0] + np.linspace(0.0, 1.0, instants) * (m.time[-1] - m.time[0])
    draw_measured_sticks(fig.axes[0], m, subject=subject, times=times, label="measured")
    fig.savefig(folder / f"{stem}_sticks.png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    axes = plot_comparison(cmp)
    fig = np.ravel(axes)[0].figure
    fig.suptitle(lift.name)
    fig.savefig(folder / f"{stem}_angles.png", dpi=110, bbox_inches="tight")
    plt.close(fig)


def marks(row: dict) -> str:
    """The lift's marks: ``*`` box_shin off, ``c`` solved without continuation, ``b`` an
    end posture leant back to balance on the model; other relaxed rules by name."""
    adapted = row.get("adapted", [])
    out = "*" if "box_shin" in row.get("relaxed", []) else ""
    out += "c" if "no continuation" in adapted else ""
    out += "b" if any("shank" in a for a in adapted) else ""
    return out + "".join(f" -{r}" for r in row.get("relaxed", []) if r != "box_shin")


def adaptations(row: dict) -> str:
    """Every relaxation and adaptation of the lift, in words."""
    why = row.get("relaxed_why", {})
    relaxed = [f"{r} off" + (f" ({why[r]})" if r in why else "") for r in row.get("relaxed", [])]
    return "; ".join(relaxed + row.get("adapted", [])) or "-"


def print_row(row: dict) -> None:
    mark = marks(row)
    head = f"{row['lift'] + mark:<28s}{row['duration_s']:6.2f}"
    if "rmse_deg" not in row:
        why = row.get("error", row.get("blocking", ""))
        print(f"{head}  {row['status']}: {why} {row.get('stages', '')}", flush=True)
        return
    rm, r = row["rmse_deg"], row["r"]
    cells = "".join(f"{rm[k]:7.1f}" for k in SEGMENT_LABELS) + f"{rm['overall']:7.1f}  "
    cells += "".join(f"{r[k]:6.2f}" for k in SEGMENT_LABELS)
    cop = row.get("cop")
    cop_cell = f"{cop['rmse_m'] * 100:7.1f}{cop['r']:6.2f}" if cop else f"{'-':>7s}{'-':>6s}"
    box = row["box"]
    print(f"{head}{cells}{cop_cell}{box['peak_predicted_m']:7.3f}{box['peak_measured_m']:7.3f}"
          f"{row['solve_s']:7.1f}  {adaptations(row)}", flush=True)


HEADER = (f"{'lift':<28s}{'T s':>6s}" + "".join(f"{s:>7s}" for s in SHORT) + f"{'all':>7s}  "
          + "".join(f"{'r ' + s[:3]:>6s}" for s in SHORT)
          + f"{'CoP cm':>7s}{'CoP r':>6s}{'peak':>7s}{'meas':>7s}{'solve':>7s}  adaptations")


def summary(rows: list[dict]) -> str:
    """Mean and largest RMSE per segment over the solved lifts, and the failures."""
    done = [r for r in rows if "rmse_deg" in r]
    lines = [f"lifts: {len(rows)}, solved: {len(done)}, failed: {len(rows) - len(done)}"]
    relaxed = sorted({r for row in rows for r in row.get("relaxed", [])})
    for rule in relaxed:
        n = [row for row in rows if rule in row.get("relaxed", [])]
        lines.append(f"{rule} off: {len(n)} lifts ({sum('rmse_deg' in r for r in n)} solved)")
    for what, key in (("no continuation", "no continuation"), ("shank leant back", "shank")):
        n = [row for row in rows if any(key in a for a in row.get("adapted", []))]
        if n:
            lines.append(f"{what}: {len(n)} lifts ({sum('rmse_deg' in r for r in n)} solved)")
    if done:
        rm = np.array([[r["rmse_deg"][k] for k in SEGMENT_LABELS] for r in done])
        cc = np.array([[r["r"][k] for k in SEGMENT_LABELS] for r in done])
        lines.append("RMSE [deg]   " + "".join(f"{s:>8s}" for s in SHORT) + f"{'mean':>8s}")
        lines.append("  mean       " + "".join(f"{v:8.1f}" for v in rm.mean(0))
                     + f"{rm.mean():8.1f}")
        lines.append("  max        " + "".join(f"{v:8.1f}" for v in rm.max(0)))
        lines.append("r mean       " + "".join(f"{v:8.2f}" for v in np.nanmean(cc, 0)))
        blend = np.array([[r["blend_rmse_deg"][k] for k in SEGMENT_LABELS] for r in done])
        lines.append("min-jerk     " + "".join(f"{v:8.1f}" for v in blend.mean(0))
                     + f"{blend.mean():8.1f}   (blend of the measured end postures, no model)")
        cop = [r["cop"]["rmse_m"] for r in done if "cop" in r]
        if cop:
            lines.append(f"CoP RMSE mean {np.mean(cop) * 100:.1f} cm over {len(cop)} lifts")
        cop_id = [r["cop_inverse_dynamics"]["rmse_m"] for r in done
                  if "cop_inverse_dynamics" in r]
        if cop_id:
            lines.append(f"CoP of inverse dynamics vs force plate: RMSE mean "
                         f"{np.mean(cop_id) * 100:.1f} cm over {len(cop_id)} lifts")
        lines += kinetic_summary(done)
        peak = np.array([[r["box"]["peak_predicted_m"], r["box"]["peak_measured_m"]] for r in done])
        lines.append(f"box peak predicted - measured: mean {np.mean(peak[:, 0] - peak[:, 1]):+.3f}"
                     f" m, range [{np.min(peak[:, 0] - peak[:, 1]):+.3f}, "
                     f"{np.max(peak[:, 0] - peak[:, 1]):+.3f}] m")
        times = [r["solve_s"] for r in done]
        lines.append(f"solve time median {np.median(times):.1f} s, max {np.max(times):.1f} s")
        mean, worst = rm.mean(), rm.mean(0).max()
        verdict = "met" if mean <= 10 and worst <= 15 else "missed"
        lines.append(f"goal (mean <= 10 deg, no segment mean > 15 deg): mean {mean:.1f}, "
                     f"worst segment {worst:.1f} -> {verdict}")
    for r in rows:
        if "rmse_deg" not in r:
            why = r.get("error", r.get("blocking", ""))
            stages = ", ".join(r.get("stages", []))
            lines.append(f"failed {r['lift']}: {r['status']} {why}"
                         + (f" (stages {stages})" if stages else ""))
    return "\n".join(lines)


def kinetic_summary(done: list[dict]) -> list[str]:
    """Predicted moments against inverse dynamics of the measured motion, per joint."""
    rows = [r["kinetics"] for r in done if "kinetics" in r]
    if not rows:
        return []
    joints = list(rows[0]["rmse_nm"])
    lines = [f"moments vs inverse dynamics ({len(rows)} lifts)"
             + "".join(f"{j:>9s}" for j in joints)]
    for label, key, fmt in (("  RMSE [N m] mean", "rmse_nm", "9.1f"),
                            ("  RMSE [% of peak]", "rmse_pct_of_peak", "9.0f"),
                            ("  r mean", "r", "9.2f"),
                            ("  peak predicted [N m]", "peak_predicted_nm", "9.0f"),
                            ("  peak inv. dyn. [N m]", "peak_inverse_dynamics_nm", "9.0f")):
        values = np.array([[r[key][j] for j in joints] for r in rows], dtype=float)
        lines.append(f"{label:<31s}" + "".join(f"{v:{fmt}}" for v in np.nanmean(values, 0)))
    comp = np.array([r["l5s1_compression_peak_n"] for r in rows])
    moment = np.array([r["l5s1_moment_peak_nm"] for r in rows])
    diff = comp[:, 0] - comp[:, 1]
    lines.append(f"L5/S1 peak compression predicted / inverse dynamics: mean "
                 f"{comp[:, 0].mean():.0f} / {comp[:, 1].mean():.0f} N (predicted - ID "
                 f"{diff.mean():+.0f} N, range [{diff.min():+.0f}, {diff.max():+.0f}])")
    lines.append(f"L5/S1 peak |moment| predicted / inverse dynamics: mean "
                 f"{moment[:, 0].mean():.0f} / {moment[:, 1].mean():.0f} N m")
    return lines


def kinetic_markdown(rows: list[dict]) -> str:
    """Per-lift moment RMSE [N m] and r, and the L5/S1 peaks (for docs/validation.md)."""
    from liftsim.body.model import JOINT_NAMES

    head = ("| lift | " + " | ".join(f"RMSE {j} [N m] (%)" for j in JOINT_NAMES) + " | "
            + " | ".join(f"r {j}" for j in JOINT_NAMES)
            + " | L5/S1 comp. peak pred / ID [N] | CoP ID vs plate [cm] |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for row in rows:
        k = row.get("kinetics")
        if not k:
            continue
        cells = [f"{k['rmse_nm'][j]:.0f} ({k['rmse_pct_of_peak'][j]:.0f})" for j in JOINT_NAMES]
        cells += [f"{k['r'][j]:.2f}" for j in JOINT_NAMES]
        cells.append(f"{k['l5s1_compression_peak_n'][0]:.0f} / "
                     f"{k['l5s1_compression_peak_n'][1]:.0f}")
        cop = row.get("cop_inverse_dynamics")
        cells.append(f"{cop['rmse_m'] * 100:.1f}" if cop else "-")
        lines.append(f"| {row['lift']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def markdown(rows: list[dict]) -> str:
    """The per-lift table in Markdown (for docs/validation.md)."""
    head = ("| lift | T [s] | " + " | ".join(f"RMSE {s}" for s in SHORT) + " | RMSE all | "
            + " | ".join(f"r {s}" for s in SHORT)
            + " | CoP RMSE [cm] | CoP r | box peak pred / meas [m] | solve [s] | adaptations |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for row in rows:
        name = row["lift"] + (" " + marks(row) if marks(row) else "")
        if "rmse_deg" not in row:
            why = row.get("error", row.get("blocking", ""))
            lines.append(f"| {name} | {row['duration_s']:.2f} | {row['status']}: {why} "
                         f"({', '.join(row.get('stages', []))}) |" + " |" * 14
                         + f" {adaptations(row)} |")
            continue
        rm, r, cop, box = row["rmse_deg"], row["r"], row.get("cop"), row["box"]
        cells = [f"{rm[k]:.1f}" for k in SEGMENT_LABELS] + [f"{rm['overall']:.1f}"]
        cells += [f"{r[k]:.2f}" for k in SEGMENT_LABELS]
        cells += [f"{cop['rmse_m'] * 100:.1f}", f"{cop['r']:.2f}"] if cop else ["-", "-"]
        cells += [f"{box['peak_predicted_m']:.3f} / {box['peak_measured_m']:.3f}",
                  f"{row['solve_s']:.1f}", adaptations(row)]
        lines.append(f"| {name} | {row['duration_s']:.2f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("data_dir", type=Path)
    parser.add_argument("--subjects", type=int, nargs="+", default=list(SUBJECTS))
    parser.add_argument("--limit", type=int, default=None, help="only the first N lifts")
    parser.add_argument("--events", choices=("markers", "segmentation"), default="markers")
    parser.add_argument("--table", choices=("measured", "placed", "none"), default="measured")
    parser.add_argument("--rom-margin", type=float, default=2.0, help="[deg]")
    parser.add_argument("--intervals", type=int, default=50)
    parser.add_argument("--samples", type=int, default=101,
                        help="instants of the angle comparison over normalised time")
    parser.add_argument("--without", nargs="*", default=[], metavar="SWITCH",
                        help="constraint switches or classes to turn off (liftsim.Constraints)")
    parser.add_argument("--clearance-behind-knee", action="store_true",
                        help="keep the edge clearance on lifts whose box starts or ends "
                             "behind the model's knee (default: those keep the tolerance)")
    parser.add_argument("--continuation", choices=("auto", "on", "off"), default="auto",
                        help="liftsim's smooth first stage: auto = off where an end posture "
                             "has the box not in front of the knee (the stage is then "
                             "infeasible by construction)")
    parser.add_argument("--jerk-weight", type=float, default=None,
                        help="Options.jerk_weight (default: liftsim's)")
    parser.add_argument("--jerk-change-weight", type=float, default=None,
                        help="Options.jerk_change_weight (default: liftsim's)")
    parser.add_argument("--box-path-weight", type=float, default=None,
                        help="Options.box_path_weight (default: liftsim's)")
    parser.add_argument("--criterion", default=None,
                        help="Options.criterion (default: liftsim's, the paper's effort)")
    parser.add_argument("--strength", choices=("paper", "population"), default="paper",
                        help="the subject's strength: liftsim's paper strengths, or a "
                             "population's (age from subjects_info.xlsx, sex from --sex)")
    parser.add_argument("--sex", choices=("female", "male"), default="male",
                        help="assumed sex for --strength population (the data give none)")
    parser.add_argument("--percentile", type=float, default=50.0,
                        help="strength percentile for --strength population")
    parser.add_argument("--grip", choices=("paper", "measured"), default="measured",
                        help="where the model holds the box centre: each lift's measured "
                             "place beyond the wrist (Task.grip_along_hand, brought nearer "
                             "the hand where the model's body puts the box into the floor "
                             "or table), or the paper's middle of the hand")
    parser.add_argument("--edge-clearance", type=_clearance, default=str(EDGE_CLEARANCE),
                        metavar="M|measured|paper",
                        help="room kept before the table edge until the box is above the top "
                             f"(Task.edge_clearance) [m]: default {EDGE_CLEARANCE}, the median "
                             "of S1 and S3-S7; 'measured': each lift's own; 'paper': the "
                             "tolerance (0.02 m)")
    parser.add_argument("--cutoff-hz", type=float, default=CUTOFF_HZ,
                        help="low-pass cut-off of the inverse dynamics [Hz]")
    parser.add_argument("--json", type=Path, default=None, help="write every row here")
    parser.add_argument("--figures", type=Path, default=None,
                        help="save each solved lift's stick figures and angle curves, "
                             "predicted beside measured, in this folder")
    parser.add_argument("--markdown", type=Path, default=None,
                        help="write the per-lift table and the summary here")
    args = parser.parse_args(argv)
    if 2 in args.subjects:
        parser.error("subject 2 is held out for an independent check")
    skipped = [m for number in args.subjects for m in missing_trials(args.data_dir, number)]
    for message in skipped:
        print(f"skipped: {message}")
    # Printed above and in the summary; a handler keeps the loader's own warning quiet.
    logging.getLogger("liftsim.analysis.boxlifting").addHandler(logging.NullHandler())
    lifts = load_dataset(args.data_dir, tuple(args.subjects), events=args.events)
    if args.limit:
        lifts = lifts[: args.limit]
    if args.grip == "measured":
        lifts = [replace(lift, grip_along_hand=round(lift.measured_grip_along_hand, 3))
                 for lift in lifts]
        grips = [lift.grip_along_hand for lift in lifts]
        print(f"grip: measured, {min(grips):.2f}-{max(grips):.2f} hand lengths beyond the "
              f"wrist (median {float(np.median(grips)):.2f})")
    if args.edge_clearance != "paper":
        clearances = [lift.measured_edge_clearance for lift in lifts]
        lifts = [replace(lift, edge_clearance=(round(max(c, 0.0), 3)
                                               if args.edge_clearance == "measured"
                                               else float(args.edge_clearance)))
                 for lift, c in zip(lifts, clearances, strict=True)]
        print(f"edge clearance: {args.edge_clearance} m; these lifts' box fronts were "
              f"{min(clearances):.3f}-{max(clearances):.3f} m before the table edge when the "
              f"box rose above the top (median {float(np.median(clearances)):.3f})")
    weights = {k: v for k, v in (("jerk_weight", args.jerk_weight),
                                 ("jerk_change_weight", args.jerk_change_weight),
                                 ("box_path_weight", args.box_path_weight),
                                 ("criterion", args.criterion)) if v is not None}
    options = Options(intervals=args.intervals,
                      constraints=Constraints().without(*args.without), **weights)
    off = ", ".join(args.without) or "none"
    print(f"{len(lifts)} lifts; table {args.table}; ROM widened to the measured extremes "
          f"+ {args.rom_margin:g} deg; N = {args.intervals}; constraints off: {off}; "
          f"continuation {args.continuation}; jerk weight {options.jerk_weight:g}, "
          f"jerk change weight {options.jerk_change_weight:g}, "
          f"box path weight {options.box_path_weight:g}; liftsim from "
          f"{Path(liftsim.__file__).parent}")
    print(HEADER)
    ages = {}
    if args.strength == "population":
        info = args.data_dir / "subjects_info.xlsx"
        if not info.is_file():
            info = args.data_dir / "raw_data" / "subjects_info.xlsx"
        # Only the validated subjects' rows are used (S2 stays held out).
        ages = {f"S{k}": v.age for k, v in read_subjects(info).items() if k in args.subjects}
        print(f"strength: population, assumed sex {args.sex}, percentile {args.percentile:g}, "
              f"ages {ages}")
    rows = []
    for lift in lifts:
        strength = ({"sex": args.sex, "age": ages[lift.subject_id],
                     "strength_percentile": args.percentile} if ages else None)
        rows.append(validate(lift, options, args.table, args.rom_margin, args.samples,
                             args.continuation, strength, args.cutoff_hz, args.figures,
                             args.clearance_behind_knee))
        print_row(rows[-1])
    text = summary(rows) + "".join(f"\nskipped {m}" for m in skipped)
    print(text)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    if args.markdown:
        args.markdown.write_text(markdown(rows) + "\n\n" + kinetic_markdown(rows)
                                 + "\n\n```\n" + text + "\n```\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
