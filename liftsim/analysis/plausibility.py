"""Could a person move like that? Checks of a solved lift on densely sampled motion.

The checks are those of issue 10's "Done when", on the exact motion between the
nodes (:meth:`~liftsim.solution.Solution.dense`):

* body: the box rectangle never more than :data:`BODY_TOLERANCE` inside the head,
  trunk, thighs or shins (:mod:`liftsim.body.outline`, the OCP's obstacles);
* balance: the centre of pressure between heel and toe (:data:`COP_TOLERANCE`);
* smoothness: each joint angle has at most :data:`MAX_TURNS` turning points of more
  than :data:`TURN_AMPLITUDE_DEG`, and the node moments do not zig-zag: the share
  of interior nodes where the moment's second difference flips sign, averaged
  over the joints, is at most :data:`MAX_ZIGZAG` (a smooth curve flips only where
  its curvature changes sign; a node-to-node saw tooth flips at every node);
* and, for the record, the box's peak height.

The thresholds follow the independent checker (``shared/tools/plausibility_check.py``)
so the two can be compared line by line.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from liftsim.body.model import JOINT_NAMES, POINT_INDEX
from liftsim.body.outline import OBSTACLES, clearance, obstacles
from liftsim.ocp.formulation.motion import sample

#: How deep the box may reach into the body outline [m].
BODY_TOLERANCE = 0.01
#: How far the CoP may leave the feet before the check fails [m].
COP_TOLERANCE = 0.005
#: Turning points allowed per joint, and the smallest swing that counts [deg].
MAX_TURNS = 2
TURN_AMPLITUDE_DEG = 3.0
#: Largest mean share of interior nodes where a moment's second difference flips sign.
MAX_ZIGZAG = 0.25


def turning_points(x: np.ndarray, amplitude: float = TURN_AMPLITUDE_DEG) -> int:
    """Count interior turning points of a curve, ignoring swings below ``amplitude``.

    A hysteresis count: a new direction is only taken once the curve has moved
    ``amplitude`` from its last extreme, so sampling noise and tiny wobbles do not
    count, while a true back-and-forth of more than ``amplitude`` does.

    Args:
        x: samples, e.g. an angle [deg]
        amplitude: smallest swing that counts, in the units of x
    """
    x = np.asarray(x, dtype=float)
    turns, trend, extreme = 0, 0, x[0]
    for value in x[1:]:
        if trend == 0:
            if abs(value - extreme) > amplitude:
                trend, extreme = int(np.sign(value - extreme)), value
        elif (value - extreme) * trend > 0:
            extreme = value
        elif abs(value - extreme) > amplitude:
            turns, trend, extreme = turns + 1, -trend, value
    return turns


def zigzag_share(values: np.ndarray) -> np.ndarray:
    """Per column, the share of interior nodes where the second difference flips sign.

    Args:
        values: node values, shape (n, k), e.g. joint moments [N m]

    Returns:
        Shape (k,), in [0, 1].
    """
    d2 = np.diff(np.asarray(values, dtype=float), 2, axis=0)
    if len(d2) < 2:
        return np.zeros(np.shape(values)[1])
    return (np.sign(d2[1:]) * np.sign(d2[:-1]) < 0).mean(axis=0)


@dataclass(frozen=True)
class Smoothness:
    """The smoothness check alone: joint turning points and moment zig-zag.

    Attributes:
        turns: turning points per joint (joint angles on the exact motion)
        zigzag: moment zig-zag share per joint (nodes)
    """

    turns: dict[str, int]
    zigzag: dict[str, float]

    @property
    def passed(self) -> bool:
        """At most :data:`MAX_TURNS` turning points per joint, mean zig-zag :data:`MAX_ZIGZAG`."""
        return (max(self.turns.values()) <= MAX_TURNS
                and float(np.mean(list(self.zigzag.values()))) <= MAX_ZIGZAG)


def smoothness(solution: object, per_interval: int = 10) -> Smoothness:
    """The smoothness check of :func:`check`, in about a millisecond.

    The joint angles come from the exact motion between the nodes
    (:func:`liftsim.ocp.formulation.motion.sample`), without the dense kinematics
    the other checks need, so a solve can run it on every answer.

    Args:
        solution: a :class:`~liftsim.solution.Solution`
        per_interval: samples per node interval
    """
    time = np.asarray(solution.time, dtype=float)
    t = np.linspace(time[0], time[-1], (len(time) - 1) * per_interval + 1)
    q, _, _ = sample(time, solution.q, solution.qd, solution.qdd, solution.jerk, t)
    return _smoothness(q, solution.moments)


def _smoothness(q: np.ndarray, moments: np.ndarray) -> Smoothness:
    """Turning points of the sampled joint angles ``q`` [rad] and the node moments' zig-zag."""
    q_deg = np.degrees(q)
    turns = {j: turning_points(q_deg[:, k]) for k, j in enumerate(JOINT_NAMES)}
    zig = dict(zip(JOINT_NAMES, (float(z) for z in zigzag_share(moments)), strict=True))
    return Smoothness(turns, zig)


@dataclass(frozen=True)
class Plausibility:
    """What the checks found on one lift.

    Attributes:
        clearance: per obstacle, the smallest box clearance [m] (negative = inside)
        clearance_time: per obstacle, when it occurs [s]
        cop_range: smallest and largest centre of pressure x [m]
        feet: heel and toe x [m]
        cop_outside: how far the CoP leaves the feet at worst, 0 if never [m]
        turns: turning points per joint (joint angles, dense)
        zigzag: moment zig-zag share per joint (nodes)
        box_peak: highest box centre z [m]
        box_top_peak: highest box top z [m]
        failed: names of the failed checks (``body``, ``cop``, ``smooth``)
    """

    clearance: dict[str, float]
    clearance_time: dict[str, float]
    cop_range: tuple[float, float]
    feet: tuple[float, float]
    cop_outside: float
    turns: dict[str, int]
    zigzag: dict[str, float]
    box_peak: float
    box_top_peak: float
    failed: tuple[str, ...] = field(default=())

    @property
    def passed(self) -> bool:
        """Whether every check holds."""
        return not self.failed

    @property
    def deepest(self) -> tuple[str, float]:
        """The obstacle the box enters deepest and the depth [m] (0 if none)."""
        name = min(self.clearance, key=self.clearance.get)
        return name, max(0.0, -self.clearance[name])

    def report(self) -> str:
        """A few lines for people: one per check, then the verdict."""
        body = ", ".join(f"{k} {100 * v:+.1f} cm at {self.clearance_time[k]:.2f} s"
                         for k, v in self.clearance.items())
        mean_zig = float(np.mean(list(self.zigzag.values())))
        lines = [
            f"body clearance (negative = box inside): {body}",
            f"centre of pressure {self.cop_range[0]:.3f}..{self.cop_range[1]:.3f} m, feet "
            f"{self.feet[0]:.3f}..{self.feet[1]:.3f} m, outside by {100 * self.cop_outside:.1f} cm",
            "turning points per joint: "
            + ", ".join(f"{k} {v}" for k, v in self.turns.items()),
            "moment zig-zag share: " + ", ".join(f"{k} {v:.2f}" for k, v in self.zigzag.items())
            + f" (mean {mean_zig:.2f})",
            f"box peak: centre {self.box_peak:.3f} m, top {self.box_top_peak:.3f} m",
            "plausibility: " + ("all hold" if self.passed else "fails: " + ", ".join(self.failed)),
        ]
        return "\n".join(lines)


def check(solution: object, per_interval: int = 10) -> Plausibility:
    """Run every check on a solved lift.

    Args:
        solution: a :class:`~liftsim.solution.Solution`
        per_interval: samples per node interval for the dense checks

    Returns:
        The findings; ``failed`` names the checks that do not hold.
    """
    dense = solution.dense(per_interval)
    task, height = solution.task, solution.subject.height
    t, points, box = dense["time"], dense["points"], dense["box_center"]
    size = (task.box_width, task.box_height)
    worst, when = {}, {}
    for shape in obstacles(points, height):
        c = clearance(shape, box, size)
        k = int(np.argmin(c))
        worst[shape.name], when[shape.name] = float(c[k]), float(t[k])
    heel = float(points[0, 0, POINT_INDEX["heel"]])
    toe = float(points[0, 0, POINT_INDEX["toe"]])
    cop = np.asarray(dense["cop_x"], dtype=float)
    cop_range = (float(np.nanmin(cop)), float(np.nanmax(cop)))
    # An unloaded instant (NaN CoP) means the feet lift off: as bad as leaving them.
    outside = np.inf if np.isnan(cop).any() else max(0.0, cop_range[1] - toe, heel - cop_range[0])
    smooth = _smoothness(dense["q"], solution.moments)
    turns, zig = smooth.turns, smooth.zigzag
    failed = []
    if min(worst.values()) < -BODY_TOLERANCE:
        failed.append("body")
    if outside > COP_TOLERANCE:
        failed.append("cop")
    if not smooth.passed:
        failed.append("smooth")
    peak = float(np.max(box[:, 1]))
    return Plausibility(
        clearance={k: worst[k] for k in OBSTACLES}, clearance_time={k: when[k] for k in OBSTACLES},
        cop_range=cop_range, feet=(heel, toe), cop_outside=float(outside), turns=turns,
        zigzag=zig, box_peak=peak, box_top_peak=peak + task.box_height / 2,
        failed=tuple(failed),
    )
