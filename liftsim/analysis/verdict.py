"""One answer per lift: acceptable, investigate or redesign, with its reason and limiting measure.

Each measure is rated against published limits, and the lift takes the worst
rating; the limiting measure is the one furthest into its band. The bands:

========================  ==========================  ============================
measure                   investigate above           redesign above
========================  ==========================  ============================
NIOSH lifting index       1                           3
L5/S1 compression         3400 N (action limit)       6400 N (max. permissible)
L5/S1 shear               1000 N (suggested)          (never: not a standard)
women capable             below 75 %                  below 1 %
men capable               below 99 %                  below 25 %
joint at its strength     98 % of strength            (never: the subject's model)
centre of pressure        5 mm outside the feet       (never: a plausibility check)
========================  ==========================  ============================

Sources: the lifting index bands are those of Waters et al. (1993) and the NIOSH
Applications Manual (Publication 94-110); the compression limits and the
capability shares are the NIOSH (1981) Work Practices Guide's action limit
(designed so that 99 % of men and 75 % of women can lift it) and maximum
permissible limit (25 % of men, 1 % of women); the shear value is a suggestion
(Gallagher & Marras 2012). The last two rows are liftsim's own flags: a joint
at its strength leaves this subject no reserve, and a centre of pressure
outside the feet means the predicted motion needs a step or a hand hold.

Peaks are read on the exact motion between the nodes
(:mod:`liftsim.analysis.peaks`). An unconverged solve has no verdict: its level
is ``"not_valid"`` and its reason names the status and the blocking rule.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

from liftsim.analysis.balance import support
from liftsim.analysis.lowback import ACTION_LIMIT, MAX_PERMISSIBLE_LIMIT, SHEAR_LIMIT
from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import JOINT_NAMES, model_for
from liftsim.errors import LiftsimError

#: The three answers for a converged lift, mildest first; ``NOT_VALID`` for a failed solve.
LEVELS = ("acceptable", "investigate", "redesign")
NOT_VALID = "not_valid"
#: Lifting index bands (Waters et al. 1993; NIOSH 94-110).
LI_INVESTIGATE, LI_REDESIGN = 1.0, 3.0
#: Percent capable at the NIOSH 1981 action limit and maximum permissible limit [%].
CAPABLE_AL = {"male": 99.0, "female": 75.0}
CAPABLE_MPL = {"male": 25.0, "female": 1.0}
#: |moment| / strength from which a joint counts as at its strength [-].
AT_STRENGTH = 0.98
#: How far the centre of pressure may leave the feet [m] (the plausibility check's tolerance).
COP_TOLERANCE = 0.005

SOURCES = {
    "lifting_index": "Waters et al. (1993) Ergonomics 36(7):749-776; NIOSH Publication 94-110: "
                     "LI > 1 raises the risk for some workers, LI > 3 for many",
    "l5s1_compression": "NIOSH (1981) Work Practices Guide for Manual Lifting, Publication "
                        "81-122: action limit 3400 N, maximum permissible limit 6400 N",
    "l5s1_shear": "Gallagher & Marras (2012) Clin Biomech 27(10):973-978: about 1000 N "
                  "suggested (a lead, not a standard, so it never asks for a redesign alone)",
    "capable": "NIOSH (1981) Work Practices Guide: the action limit is lifted by 99 % of men "
               "and 75 % of women, the maximum permissible limit by 25 % of men and 1 % of "
               "women; strength distribution of Anderson, Madigan & Nussbaum (2007)",
    "joint_strength": "liftsim: at 98 % of the subject's model strength the lift leaves no "
                      "reserve (no published limit; strengths are model values)",
    "balance": "liftsim plausibility check: centre of pressure more than 5 mm outside the "
               "feet means a step or a hand hold",
}

#: What each kind of measure answers, for the sentence that explains a disagreement.
_QUESTION = {
    "lifting_index": "the lifting index rates the task's hand positions, frequency and "
                     "coupling for a working population",
    "l5s1": "the L5/S1 forces are this subject's back load along the predicted motion",
    "capable": "percent capable counts the women and men strong enough at every joint",
    "joint_strength": "joint strength compares this subject's moments with its model strengths",
    "balance": "balance asks whether this subject's predicted motion stays over the feet",
}


@dataclass(frozen=True)
class Measure:
    """One measure of a lift against its limits.

    Attributes:
        name: ``lifting_index``, ``l5s1_compression``, ``l5s1_shear``,
            ``capable_women``, ``capable_men``, ``joint_strength`` or ``balance``
        label: the measure in words, e.g. ``"NIOSH lifting index"``
        value: the measure [unit]
        unit: its unit (``"-"``, ``"N"``, ``"%"``, ``"m"``)
        level: ``acceptable``, ``investigate`` or ``redesign``
        investigate: the limit past which it asks for an investigation [unit]
        redesign: the limit past which it asks for a redesign [unit], or None
        higher_is_worse: False for percent capable (fewer capable is worse)
        severity: where it lies: [0, 1) acceptable, [1, 2) investigate, >= 2 redesign
        detail: where or when, e.g. ``"at 0.84 s"`` or ``"ankle"``
        source: the citation of the limits
    """

    name: str
    label: str
    value: float
    unit: str
    level: str
    investigate: float
    redesign: float | None
    higher_is_worse: bool
    severity: float
    detail: str
    source: str

    def text(self) -> str:
        """The value with its unit and detail, e.g. ``"6376 N at 0.84 s"``."""
        digits = {"-": 2, "N": 0, "%": 0, "m": 3}.get(self.unit, 2)
        unit = "" if self.unit == "-" else (" %" if self.unit == "%" else f" {self.unit}")
        return f"{self.value:.{digits}f}{unit}" + (f" ({self.detail})" if self.detail else "")


def _band(value: float, investigate: float, redesign: float | None,
          higher_is_worse: bool = True) -> tuple[str, float]:
    """The level of a value and its severity on the common scale (see :class:`Measure`)."""
    if math.isnan(value):
        return "acceptable", math.nan
    if not higher_is_worse:  # mirror around 100 % so that larger means worse
        value, investigate = 100.0 - value, 100.0 - investigate
        redesign = None if redesign is None else 100.0 - redesign
    if value <= investigate:
        return "acceptable", value / investigate if investigate > 0 else 0.0
    if redesign is None:
        # No redesign limit: investigation, ranked by how far past the limit, below 2.
        over = (value - investigate) / max(investigate, 1e-9)
        return "investigate", 1.0 + (0.999 if math.isinf(over) else over / (1.0 + over))
    if value <= redesign:
        return "investigate", 1.0 + (value - investigate) / (redesign - investigate)
    return "redesign", 2.0 + (value - redesign) / max(redesign, 1e-9)


def measure(name: str, label: str, value: float, unit: str, investigate: float,
            redesign: float | None, source_key: str, detail: str = "",
            higher_is_worse: bool = True) -> Measure:
    """Rate one value against its limits (see the module's table)."""
    level, severity = _band(value, investigate, redesign, higher_is_worse)
    return Measure(name, label, float(value), unit, level, investigate, redesign,
                   higher_is_worse, severity, detail, SOURCES[source_key])


@dataclass(frozen=True)
class Verdict:
    """One answer for a lift.

    Attributes:
        level: ``acceptable``, ``investigate`` or ``redesign``; ``not_valid``
            when the solve did not converge (then there is no lift to judge)
        reason: one sentence: the answer, the limiting measure and its limit
        limiting: name of the limiting measure (empty when not valid)
        measures: every measure rated, worst first
        disagreement: one sentence on why measures land in different classes,
            empty when they agree
    """

    level: str
    reason: str
    limiting: str
    measures: tuple[Measure, ...]
    disagreement: str = ""

    @property
    def valid(self) -> bool:
        """Whether the lift converged, so the level is one of :data:`LEVELS`."""
        return self.level != NOT_VALID

    def measure(self, name: str) -> Measure:
        """The measure called ``name``; KeyError if it was not rated."""
        for m in self.measures:
            if m.name == name:
                return m
        raise KeyError(name)

    def text(self) -> str:
        """The verdict for people: the reason, then the disagreement if any."""
        return self.reason + (f" {self.disagreement}" if self.disagreement else "")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: level, reason, limiting, disagreement and the measures."""
        return {"level": self.level, "reason": self.reason, "limiting": self.limiting,
                "disagreement": self.disagreement,
                "measures": [asdict(m) for m in self.measures],
                "levels": list(LEVELS)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Verdict:
        """Inverse of :meth:`to_dict`."""
        return cls(level=str(data["level"]), reason=str(data["reason"]),
                   limiting=str(data["limiting"]), disagreement=str(data.get("disagreement", "")),
                   measures=tuple(Measure(**m) for m in data.get("measures", ())))


def _reason(worst: Measure, measures: Sequence[Measure]) -> str:
    if worst.level == "acceptable":
        return (f"acceptable: every measure is within its limit; the closest is the "
                f"{worst.label}, {worst.text()}, against {_limit_text(worst, worst.investigate)}.")
    limit = worst.investigate if worst.level == "investigate" else worst.redesign
    side = "above" if worst.higher_is_worse else "below"
    bound = ""
    if worst.level == "investigate" and worst.redesign is not None:
        bound = f", not yet {_limit_text(worst, worst.redesign)} (redesign)"
    others = [m.label for m in measures if m is not worst and m.level == worst.level]
    also = f"; also {worst.level}: {', '.join(others)}" if others else ""
    return (f"{worst.level}: the {worst.label}, {worst.text()}, is {side} "
            f"{_limit_text(worst, limit)}{bound}{also}.")


def _limit_text(m: Measure, limit: float | None) -> str:
    if limit is None:
        return "its limit"
    unit = "" if m.unit == "-" else (" %" if m.unit == "%" else f" {m.unit}")
    digits = 3 if m.unit == "m" else (2 if m.unit == "-" else 0)
    return f"{limit:.{digits}f}{unit}"


def _kind(name: str) -> str:
    return ("l5s1" if name.startswith("l5s1") else "capable" if name.startswith("capable")
            else name)


#: The measures most reports quote; a disagreement among them is explained.
_HEADLINE = ("lifting_index", "l5s1_compression", "capable_women", "capable_men")


def _names(labels: Sequence[str]) -> str:
    return labels[0] if len(labels) == 1 else ", ".join(labels[:-1]) + " and " + labels[-1]


def _disagreement(measures: Sequence[Measure]) -> str:
    """One sentence when a headline measure lands milder than the verdict, and why it can.

    The headline measures (lifting index, compression, percent capable) are the ones
    an ergonomist quotes; a milder shear or balance needs no explanation.
    """
    worst = max((m.level for m in measures), key=LEVELS.index)
    milder = [m for m in measures if m.name in _HEADLINE and m.level != worst]
    if not milder:
        return ""
    groups = []
    for level in reversed(LEVELS):
        labels = [m.label for m in measures if m.level == level
                  and (level == worst or m.name in _HEADLINE)]
        if labels:
            groups.append(f"{_names(labels)} {'says' if len(labels) == 1 else 'say'} {level}")
    kinds = [_kind(m.name) for m in measures if m.level == worst]
    kinds = list(dict.fromkeys(kinds[:1] + [_kind(m.name) for m in milder]))
    why = _QUESTION[kinds[0]] + ("" if len(kinds) == 1 else ", whereas "
                                 + " and ".join(_QUESTION[k] for k in kinds[1:]))
    return f"The measures disagree ({'; '.join(groups)}): {why}."


def judge(measures: Sequence[Measure], *, status: str = "success",
          blocking: str = "") -> Verdict:
    """Combine rated measures into a verdict: the worst level, the most severe measure.

    Args:
        measures: the rated measures (see :func:`measure`)
        status: the solve's status; anything but ``"success"`` gives ``not_valid``
        blocking: the constraint group that blocked a failed solve
    """
    rated = sorted((m for m in measures if not math.isnan(m.severity)),
                   key=lambda m: -m.severity)
    if status != "success":
        rule = blocking or "no single rule"
        return Verdict(NOT_VALID, f"NOT A VALID LIFT: {status}, {rule}", "", tuple(rated))
    if not rated:
        return Verdict("investigate", "investigate: no measure could be rated", "", ())
    worst = rated[0]
    return Verdict(worst.level, _reason(worst, rated), worst.name, tuple(rated),
                   _disagreement(rated))


def lift_measures(*, lifting_index: float, compression: float, compression_time: float,
                  shear: float, shear_time: float, capable: dict[str, float],
                  ratios: Sequence[float], ratio_times: Sequence[float],
                  cop_outside: float) -> list[Measure]:
    """Rate the numbers of one lift.

    Args:
        lifting_index: NIOSH LI [-] (NaN when the equation does not apply)
        compression: peak L5/S1 compression [N]
        compression_time: when [s]
        shear: peak |L5/S1 shear| [N]
        shear_time: when [s]
        capable: whole-lift percent capable, ``{"female": %, "male": %}``
        ratios: peak |moment| / strength per joint, JOINT_NAMES order [-]
        ratio_times: when, per joint [s]
        cop_outside: how far the centre of pressure leaves the feet at worst [m]
    """
    out = [
        measure("lifting_index", "NIOSH lifting index", lifting_index, "-", LI_INVESTIGATE,
                LI_REDESIGN, "lifting_index"),
        measure("l5s1_compression", "L5/S1 compression", compression, "N", ACTION_LIMIT,
                MAX_PERMISSIBLE_LIMIT, "l5s1_compression", f"at {compression_time:.2f} s"),
        measure("l5s1_shear", "L5/S1 shear", shear, "N", SHEAR_LIMIT, None, "l5s1_shear",
                f"at {shear_time:.2f} s"),
        measure("capable_women", "share of women capable", capable["female"], "%",
                CAPABLE_AL["female"], CAPABLE_MPL["female"], "capable", higher_is_worse=False),
        measure("capable_men", "share of men capable", capable["male"], "%",
                CAPABLE_AL["male"], CAPABLE_MPL["male"], "capable", higher_is_worse=False),
    ]
    k = max(range(len(ratios)), key=lambda j: ratios[j])
    at = [JOINT_NAMES[j] for j, r in enumerate(ratios) if r >= AT_STRENGTH]
    detail = (", ".join(at) if at else JOINT_NAMES[k]) + f"; peak at {ratio_times[k]:.2f} s"
    out.append(measure("joint_strength", "peak moment / strength", ratios[k], "-", AT_STRENGTH,
                       None, "joint_strength", detail))
    if not math.isnan(cop_outside):
        out.append(measure("balance", "centre of pressure outside the feet", cop_outside, "m",
                           COP_TOLERANCE, None, "balance"))
    return out


def verdict(solution: Any) -> Verdict:
    """The verdict on a solved lift, its peaks read on the exact motion.

    Args:
        solution: a :class:`~liftsim.solution.Solution`

    Returns:
        The :class:`Verdict`; ``not_valid`` when the solve did not converge.
    """
    peaks = solution.exact_peaks
    try:
        lifting_index = float(solution.niosh().lifting_index)
    except LiftsimError:  # e.g. a failed solve with the box below the floor
        lifting_index = math.nan
    heel, toe = support(dynamics_for(model_for(solution.subject, solution.task)))
    low, high = peaks.cop_range
    outside = (math.inf if peaks.cop_unloaded else max(0.0, high - toe, heel - low))
    measures = lift_measures(
        lifting_index=lifting_index, compression=peaks.compression,
        compression_time=peaks.compression_time, shear=peaks.shear,
        shear_time=peaks.shear_time, capable=solution.percent_capable().whole_lift,
        ratios=peaks.ratio, ratio_times=peaks.ratio_time, cop_outside=outside)
    return judge(measures, status=solution.status, blocking=solution.blocking)
