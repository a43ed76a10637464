"""What a one-page lift report says, as plain data: peaks, limits, NIOSH, balance, constraints.

Kept apart from the HTML so that the numbers can be tested without a browser and
reused by other front ends.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from liftsim.analysis.balance import support
from liftsim.analysis.ergonomics import niosh_record
from liftsim.analysis.lowback import ACTION_LIMIT, MAX_PERMISSIBLE_LIMIT, SHEAR_LIMIT
from liftsim.analysis.sensitivity import ActiveGroup, Saving, active_groups, objective_of, savings
from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import JOINT_NAMES, model_for
from liftsim.errors import LiftsimError
from liftsim.solution import Solution

#: Why the lifting index and the biomechanical limit can disagree (stated in every report).
NIOSH_VERSUS_BIOMECHANICS = (
    "The NIOSH equation and the L5/S1 limit answer different questions, so they can "
    "disagree. The lifting index rates the task for a working population from the hands' "
    "static positions at the origin (and the frequency, duration and coupling assumed), "
    "combining psychophysical, physiological and biomechanical criteria; its biomechanical "
    "criterion, 3400 N, was applied to typical static postures. The L5/S1 compression here "
    "is computed for this subject along this predicted motion, with inertial forces and a "
    "single equivalent extensor 0.05 m behind the disc, which is known to be conservative "
    "(it ignores the abdominal and ligament contributions that share the moment). A deep "
    "stoop or a fast lift can load the back above 3400 N while the hands' start and end "
    "positions give a lifting index below 1, and a long reach at high frequency can give a "
    "lifting index above 1 with a modest compression."
)


@dataclass(frozen=True)
class JointPeak:
    """The largest |moment|/strength of one joint over the nodes.

    Attributes:
        joint: joint name
        ratio: peak |moment| / strength [-]
        moment: the moment at that instant [N m], positive = flexion
        strength: the strength of that direction at that instant [N m]
        time: when [s]
        percent: when, as a share of the lift [%]
    """

    joint: str
    ratio: float
    moment: float
    strength: float
    time: float
    percent: float


@dataclass(frozen=True)
class LimitCheck:
    """A peak force against a limit.

    Attributes:
        name: what is checked, e.g. ``"compression vs action limit"``
        value: the peak [N]
        limit: the limit [N]
        time: when the peak occurs [s]
        passed: value <= limit
    """

    name: str
    value: float
    limit: float
    time: float
    passed: bool


def joint_peaks(solution: Solution) -> list[JointPeak]:
    """Peak |moment|/strength per joint with its moment, strength and time.

    Read on the exact motion between the nodes (:attr:`Solution.exact_peaks`).
    """
    exact = solution.exact_peaks
    duration = float(solution.time[-1])
    return [JointPeak(joint, exact.ratio[j], exact.ratio_moment[j], exact.ratio_strength[j],
                      exact.ratio_time[j], 100.0 * exact.ratio_time[j] / duration)
            for j, joint in enumerate(JOINT_NAMES)]


def low_back_checks(solution: Solution) -> list[LimitCheck]:
    """Peak L5/S1 compression against 3400 N and 6400 N, peak |shear| against 1000 N.

    Sources: NIOSH (1981) Work Practices Guide (action limit 3400 N, maximum
    permissible limit 6400 N); the shear limit of about 1000 N is a suggestion
    from the literature (``lowback.SHEAR_LIMIT``), not a standard. Peaks are read
    on the exact motion between the nodes.
    """
    if not solution.l5s1_compression.size:
        return []
    exact = solution.exact_peaks
    comp, shear = exact.compression, exact.shear
    tc, ts = exact.compression_time, exact.shear_time
    return [
        LimitCheck("compression vs NIOSH action limit", comp, ACTION_LIMIT, tc,
                   comp <= ACTION_LIMIT),
        LimitCheck("compression vs maximum permissible limit", comp, MAX_PERMISSIBLE_LIMIT, tc,
                   comp <= MAX_PERMISSIBLE_LIMIT),
        LimitCheck("|shear| vs suggested shear limit", shear, SHEAR_LIMIT, ts,
                   shear <= SHEAR_LIMIT),
    ]


def feet(solution: Solution) -> tuple[float, float]:
    """Heel and toe x of the subject's feet [m]."""
    return support(dynamics_for(model_for(solution.subject, solution.task)))


def balance_summary(solution: Solution) -> dict[str, float]:
    """Centre of pressure range against the feet [m] and the share of the lift inside [-]."""
    heel, toe = feet(solution)
    cop = solution.cop_x
    if not cop.size:
        return {"heel_x": heel, "toe_x": toe}
    inside = (cop >= heel) & (cop <= toe)
    return {"heel_x": heel, "toe_x": toe, "cop_min": float(cop.min()),
            "cop_max": float(cop.max()), "inside_share": float(inside.mean()),
            "margin_min": float(np.minimum(cop - heel, toe - cop).min())}


def niosh_summary(solution: Solution) -> dict[str, Any]:
    """The NIOSH record of :meth:`Solution.niosh` (an ``error`` entry when it cannot apply)."""
    try:
        return niosh_record(solution.niosh())
    except LiftsimError as exc:
        return {"error": str(exc)}


def top_constraints(solution: Solution, per_unit: int = 3) -> list[ActiveGroup]:
    """The most valuable active constraint groups, at most ``per_unit`` of each unit."""
    out: list[ActiveGroup] = []
    for g in active_groups(solution.sensitivity):
        if sum(o.unit == g.unit for o in out) < per_unit:
            out.append(g)
    return out


def lift_savings(solution: Solution) -> list[Saving]:
    """What a step a reader can picture would save, per active group, largest first.

    Empty when the solve left no usable objective (e.g. NaN after a solver error).
    """
    objective = objective_of(solution)
    if not (np.isfinite(objective) and objective > 0):
        return []
    return savings(solution.sensitivity, objective)
