"""The constraint rules of the lift, stage by stage: each one builds named groups with bounds.

The NLP is stage-ordered (:mod:`liftsim.ocp.formulation.problem`): stage k holds the state
x_k at node k and the controls u_k of interval k, and every constraint is a row
of one stage, written in that stage's symbols only. A rule sees one stage, a
:class:`StageView`: the motion at the node, at the midpoint and at the layout
samples of the exact motion, the moments and strengths there, the body points
and the task parameters. It returns :class:`Group` objects (rows, bounds) and
may declare per-stage variables of its own (:meth:`StageView.declare`:
a control or a state), which is how the "there exists" rules and the separating
lines stay stage-wise.

Forms of the paper's if-then layout rules (box-table, box-knee), both exact at
every sample:

* ``"modes"``: each alternative is its own row; a mode schedule (which
  alternative holds at which sample, :mod:`liftsim.ocp.formulation.schedule`) switches rows
  on through their lower bound (0, or -inf when off). Smooth inequalities: few
  iterations when the schedule is known.
* ``"disjunction"``: convex weights per sample, ``sum_i lambda_i g_i >= 0``
  with ``lambda`` in the simplex, which holds exactly when ``max_i g_i >= 0``
  (a convex combination never exceeds the largest term). Bilinear: more
  iterations, but it finds the schedule itself.

The body the box may not pass through (head circle; trunk, thigh and shin
capsules) is stated by distances: the capsule's end points from the box and
the box corners from the capsule's core segment, each at least the radius
(:class:`_BodyObstacle`); no extra variables, continuously differentiable.

The "there exists a node" CG rules use accumulator states,
``a_{k+1} = a_k + lambda_k g_k``, ``s_{k+1} = s_k + lambda_k``, with
``a_N + lambda_N g_N >= 0`` and ``s_N + lambda_N = 1`` at the last node: convex
weights over the nodes, carried forward one stage at a time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import ClassVar

import casadi as ca
import numpy as np

from liftsim.body import outline
from liftsim.body.strength import StrengthModel
from liftsim.options import Constraints
from liftsim.subject import Subject

#: A bound: one number for every row of a group, or one per row.
Bound = float | np.ndarray
INF = float("inf")

#: Obstacles of the body (:mod:`liftsim.body.outline`, sizes and sources there):
#: a head circle and trunk, thigh and shin capsules, as fractions of height H.
HEAD_RADIUS = outline.HEAD_RADIUS
HEAD_CENTRE_BELOW_VERTEX = outline.HEAD_CENTRE_OFFSET
CAPSULES: dict[str, tuple[str, str, float]] = {
    name: (*outline.CAPSULE_ENDS[name], outline.CAPSULE_RADIUS[name])
    for name in ("trunk", "thigh", "shin")
}
#: Alternatives of the paper's two if-then rules, in row order.
TABLE_ALTERNATIVES = ("in_front", "above", "below")
KNEE_ALTERNATIVES = ("in_front", "knee_above", "knee_below")


@dataclass(frozen=True)
class Structure:
    """What fixes the shape of the NLP (and so the cache key of a built problem).

    Attributes:
        intervals: N
        samples_between_nodes: layout samples inside each interval
        constraints: the constraint switches
        table: whether the task has a table
        open_below: whether the table is open below its top slab
        strength_model: the strength model
        criterion: what the lift minimises
        layout_form: ``"modes"`` or ``"disjunction"`` for the paper's if-then rules
        box_path: whether the criterion has the box-path term
            (``Options.box_path_weight`` > 0); its kernels are built only then
    """

    intervals: int
    samples_between_nodes: int
    constraints: Constraints
    table: bool
    open_below: bool
    strength_model: StrengthModel = StrengthModel()
    criterion: str = "effort"
    layout_form: str = "disjunction"
    box_path: bool = False

    @property
    def stage_shape(self) -> Structure:
        """The structure without N: all that one stage's kernels depend on.

        The interval length is a parameter (``step``), so a problem of any N
        shares the compiled stage kernels of its shape.
        """
        return replace(self, intervals=0)


@dataclass(frozen=True)
class Group:
    """One block of rows of a stage, ``lower <= expr <= upper``.

    Attributes:
        name: dotted ``class.rule`` name, e.g. ``"layout.box_table"``; the class
            prefix is the paper's constraint class (``transcription`` for the
            formulation's own bookkeeping)
        expr: the rows (a column)
        lower: lower bound, when it is the same for every task (else the
            rule's :meth:`Rule.bounds` gives it)
        upper: upper bound, likewise
        at_node: the rows are evaluated at the node; at the fixed first node they
            are dropped (set free) unless ``keep_at_fixed``
        keep_at_fixed: keep the rows at the fixed first node too
        sample: the layout sample the rows belong to (0 = node), or -1
        labels: one label per row (the alternative's name for mode rows)
        scheduled: mode rows: the mode schedule switches them on
        rule: the rule that built the group (set by the stage's expressions)
    """

    name: str
    expr: ca.SX
    lower: float = 0.0
    upper: float = INF
    at_node: bool = False
    keep_at_fixed: bool = False
    sample: int = -1
    labels: tuple[str, ...] = ()
    scheduled: bool = False
    rule: Rule | None = None

    @property
    def size(self) -> int:
        """Number of rows."""
        return int(self.expr.numel())

    @property
    def bookkeeping(self) -> bool:
        """Whether the group is the transcription's own (not a rule a person acts on)."""
        return self.name.startswith("transcription")


@dataclass
class Variable:
    """A per-stage decision block a rule declares (a control, or a state with a transition).

    Attributes:
        name: unique name
        size: number of entries
        lower, upper: bounds of every entry
        kind: ``"control"`` (one per interval), ``"state"`` (one per node, with
            ``next`` its value at the next node) or ``"terminal"`` (a control of
            the last node only)
        start: the state's fixed value at the first node (states only)
        symbol: the entries (filled by the stage)
        next: the state at the next node (states only)
        init: initial values from the guess's probes, shape (stages, size)
    """

    name: str
    size: int
    lower: float = -INF
    upper: float = INF
    kind: str = "control"
    start: float | None = None
    symbol: ca.SX | None = None
    next: ca.SX | None = None
    init: Callable[[dict], np.ndarray] | None = None


@dataclass
class StageView:
    """What a rule sees of one stage (or of the last node, ``terminal``).

    Attributes:
        structure: the shape of the problem
        par: task parameters by name (:data:`liftsim.ocp.formulation.parameters.PARAMS`)
        h: interval length [s]
        terminal: whether this is the last node (no interval, no midpoint)
        node, mid: kinetic samples, dicts with ``q``, ``qd``, ``qdd``, ``tau``,
            ``s_f``, ``s_e`` and ``balance`` (the CoP rows); ``mid`` is None at
            the last node
        samples: layout samples (node first), dicts with ``q`` and ``points``
            (name -> (x, z)); one at the last node
        cg: the system CG (x, z) at the node
        jerk: the interval's jerk (None at the last node)
        variables: declared so far
        probes: numeric quantities the initial guess needs, by name (SX of the
            state and jerk, and of the motion inside the interval, which the
            stage's functions substitute)
    """

    structure: Structure
    par: dict[str, ca.SX]
    h: ca.SX
    terminal: bool
    node: dict
    mid: dict | None
    samples: list[dict]
    cg: ca.SX
    jerk: ca.SX | None
    variables: list[Variable] = field(default_factory=list)
    probes: dict[str, ca.SX] = field(default_factory=dict)

    def declare(self, var: Variable) -> ca.SX:
        """Declare a variable of this stage; returns its symbol."""
        var.symbol = ca.SX.sym(var.name, var.size)
        self.variables.append(var)
        return var.symbol

    def box(self, sample: dict) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
        """Box centre (x, z) and half width and height at a layout sample."""
        bx, bz = sample["points"]["grip"]
        return bx, bz, self.par["box_width"] / 2, self.par["box_height"] / 2


class Rule:
    """A constraint rule: a switch of :class:`Constraints` and the groups it builds."""

    #: the :class:`Constraints` switch that turns the rule on
    switch: ClassVar[str] = ""

    def applies(self, structure: Structure) -> bool:
        """Whether the rule is part of a problem of this structure."""
        return getattr(structure.constraints, self.switch)

    def groups(self, s: StageView) -> list[Group]:
        """The rule's rows in one stage (``s.terminal``: the last node)."""
        raise NotImplementedError

    def bounds(self, group: Group, subject: Subject, schedule: dict | None,
               sample: int) -> tuple[Bound, Bound]:
        """Lower and upper bounds of one of the rule's groups for one task.

        Args:
            group: one of the groups :meth:`groups` built
            subject: the person (their joint limits)
            schedule: the mode schedule, ``{rule: bool array (alternatives,
                samples)}``, or None
            sample: the group's layout sample over the whole grid,
                k (m + 1) + ``group.sample``
        """
        return group.lower, group.upper


class RangeOfMotion(Rule):
    """Joint angles within the range of motion at the midpoints (nodes: variable bounds)."""

    switch = "range_of_motion"

    def groups(self, s: StageView) -> list[Group]:
        if s.terminal:
            return []
        return [Group("kinematic.range_of_motion", s.mid["q"])]

    def bounds(self, group: Group, subject: Subject, schedule: dict | None,
               sample: int) -> tuple[Bound, Bound]:
        return subject.rom_rad()


class Velocity(Rule):
    """Joint speeds within their limits at the midpoints (nodes: variable bounds)."""

    switch = "velocity"

    def groups(self, s: StageView) -> list[Group]:
        if s.terminal:
            return []
        return [Group("kinematic.velocity", s.mid["qd"])]

    def bounds(self, group: Group, subject: Subject, schedule: dict | None,
               sample: int) -> tuple[Bound, Bound]:
        vel = subject.velocity_limit.as_array()
        return -vel, vel


def _kinetic_samples(s: StageView) -> list[tuple[dict, bool]]:
    # The last node is fixed at rest and checked before the solve.
    return [] if s.terminal else [(s.node, True), (s.mid, False)]


class Strength(Rule):
    """|moment| <= strength, as the flexion and extension ratios, at nodes and midpoints."""

    switch = "strength"

    def groups(self, s: StageView) -> list[Group]:
        return [Group("kinetic.strength", ca.vertcat(k["tau"] / k["s_f"], -k["tau"] / k["s_e"]),
                      -INF, 1.0, at_node=node) for k, node in _kinetic_samples(s)]


class Stability(Rule):
    """The centre of pressure between heel and toe with a margin, at nodes and midpoints.

    The fixed end postures are checked when the task is validated.
    """

    switch = "stability"

    def groups(self, s: StageView) -> list[Group]:
        return [Group("balance.stability", k["balance"], at_node=node)
                for k, node in _kinetic_samples(s)]


def _layout_samples(s: StageView) -> list[tuple[int, dict]]:
    # The last node is fixed and checked before the solve.
    return [] if s.terminal else list(enumerate(s.samples))


class BoxFloor(Rule):
    """The box stays above the floor (resting on it within the contact tolerance)."""

    switch = "box_floor"

    def groups(self, s: StageView) -> list[Group]:
        out = []
        for j, smp in _layout_samples(s):
            _, bz, _, hh = s.box(smp)
            out.append(Group("layout.box_floor", bz - hh - s.par["floor"], at_node=j == 0,
                             sample=j))
        return out


class _IfThen(Rule):
    """A paper if-then rule in the structure's form (modes or convex weights)."""

    name: ClassVar[str] = ""
    alternatives_names: ClassVar[tuple[str, ...]] = ()

    def alternatives(self, s: StageView, smp: dict) -> ca.SX:
        raise NotImplementedError

    def groups(self, s: StageView) -> list[Group]:
        out = []
        samples = _layout_samples(s)
        if not samples:
            return out
        weights = None
        n_alt = len(self.alternatives_names)
        if s.structure.layout_form == "disjunction":
            weights = s.declare(Variable(f"lam_{self.name}", n_alt * len(samples), 0.0, 1.0,
                                         init=self._initial_weights))
        for j, smp in samples:
            alts = self.alternatives(s, smp)
            s.probes[f"alt_{self.name}_{j}"] = alts
            if weights is None:
                out.append(Group(f"layout.{self.name}", alts, -INF, INF, at_node=j == 0,
                                 sample=j, labels=self.alternatives_names, scheduled=True))
            else:
                lam = weights[n_alt * j:n_alt * (j + 1)]
                out.append(Group(f"layout.{self.name}", ca.dot(lam, alts), at_node=j == 0,
                                 sample=j))
                out.append(Group(f"transcription.simplex_{self.name}", ca.sum1(lam), 1.0, 1.0,
                                 sample=j))
        return out

    def bounds(self, group: Group, subject: Subject, schedule: dict | None,
               sample: int) -> tuple[Bound, Bound]:
        # A mode row is on (at least 0) where the schedule enforces its alternative,
        # else free; a rule missing from the schedule has all its rows free.
        on = None if schedule is None else schedule.get(self.name)
        if not group.scheduled or on is None:
            return group.lower, group.upper
        return np.where(on[:, sample], 0.0, -INF), group.upper

    def _initial_weights(self, probes: dict) -> np.ndarray:
        # Start on the alternatives that hold best at the guess; soft (a softmax over
        # two centimetres), so the interior point is not on a bound.
        per_sample = []
        j = 0
        while f"alt_{self.name}_{j}" in probes:
            alts = probes[f"alt_{self.name}_{j}"]  # (stages, n_alt)
            e = np.exp((alts - alts.max(axis=1, keepdims=True)) / 0.02)
            per_sample.append(e / e.sum(axis=1, keepdims=True))
            j += 1
        return np.hstack(per_sample)


class BoxTable(_IfThen):
    """The paper's first rule: the box does not cut the table top.

    In front of the edge (less ``Task.table_tolerance``), above the top, or, for
    a table open below, wholly below the slab. For a closed table the third alternative
    is kept but can never hold (the slab reaches the floor), so one NLP serves both.
    """

    switch = "box_table"
    name = "box_table"
    alternatives_names = TABLE_ALTERNATIVES

    def applies(self, structure: Structure) -> bool:
        return structure.constraints.box_table and structure.table

    def alternatives(self, s: StageView, smp: dict) -> ca.SX:
        bx, bz, hw, hh = s.box(smp)
        p = s.par
        return ca.vertcat(p["table_edge"] - p["edge_clearance"] - (bx + hw),
                          bz - hh - p["table_top"],
                          p["table_underside"] - (bz + hh))


class BoxKnee(_IfThen):
    """The paper's second rule: if the knee is level with the box, the box is in front."""

    switch = "box_knee"
    name = "box_knee"
    alternatives_names = KNEE_ALTERNATIVES

    def alternatives(self, s: StageView, smp: dict) -> ca.SX:
        bx, bz, hw, hh = s.box(smp)
        kx, kz = smp["points"]["knee"]
        return ca.vertcat(bx - hw - (kx + s.par["tolerance"]), kz - (bz + hh), (bz - hh) - kz)


def obstacle_segments(points: dict, par: dict) -> dict[str, tuple]:
    """Core segment (a, b) and radius of each body obstacle, from the layout points.

    Works on CasADi symbols and numbers alike; ``par`` needs ``height`` and
    ``head_axis`` (the hip-to-vertex distance [m]).
    """
    H = par["height"]
    hip, vertex = points["hip"], points["head"]
    f = HEAD_CENTRE_BELOW_VERTEX * H / par["head_axis"]
    centre = (vertex[0] + f * (hip[0] - vertex[0]), vertex[1] + f * (hip[1] - vertex[1]))
    out = {"head": (centre, centre, HEAD_RADIUS * H)}
    for name, (first, second, r) in CAPSULES.items():
        out[name] = (points[first], points[second], r * H)
    return out


def squared_distance_to_box(px: ca.SX, pz: ca.SX, bx: ca.SX, bz: ca.SX, hw: ca.SX,
                            hh: ca.SX) -> ca.SX:
    """Squared distance of a point from a level box, zero inside it (C1 everywhere) [m^2]."""
    return (ca.fmax(ca.fabs(px - bx) - hw, 0) ** 2 + ca.fmax(ca.fabs(pz - bz) - hh, 0) ** 2)


def squared_distance_to_segment(px: ca.SX, pz: ca.SX, a: tuple, b: tuple) -> ca.SX:
    """Squared distance of a point from the segment a-b (C1 away from the segment) [m^2]."""
    dx, dz = b[0] - a[0], b[1] - a[1]
    t = ((px - a[0]) * dx + (pz - a[1]) * dz) / (dx**2 + dz**2 + 1e-12)
    t = ca.fmin(ca.fmax(t, 0), 1)
    return (px - a[0] - t * dx) ** 2 + (pz - a[1] - t * dz) ** 2


class _BodyObstacle(Rule):
    """The box rectangle keeps a body shape's radius from its core segment.

    Two convex shapes that do not overlap are closest at a vertex of one of
    them, so the distance between the box and the segment a-b is the least of
    the distances of a and b from the box and of the four box corners from the
    segment. Each row is (d^2 - r^2) / (2 r), which is d - r at contact and has
    the same sign; the squared distance of a point from a convex set is
    continuously differentiable outside it, so the rows are smooth where they
    matter, with no extra variables. (Overlap with every one of these distances
    above the radius would need the segment to cross the 0.3 m box between two
    samples, tens of milliseconds apart.)
    """

    shape: ClassVar[str] = ""

    def groups(self, s: StageView) -> list[Group]:
        out = []
        for j, smp in _layout_samples(s):
            bx, bz, hw, hh = s.box(smp)
            a, b, r = obstacle_segments(smp["points"], s.par)[self.shape]
            ends = [a] if self.shape == "head" else [a, b]
            sq = [squared_distance_to_box(e[0], e[1], bx, bz, hw, hh) for e in ends]
            if self.shape != "head":
                sq += [squared_distance_to_segment(bx + sx * hw, bz + sz * hh, a, b)
                       for sx in (-1, 1) for sz in (-1, 1)]
            rows = ca.vertcat(*[(d - r**2) / (2 * r) for d in sq])
            out.append(Group(f"layout.{self.switch}", rows, at_node=j == 0, sample=j))
        return out


class BoxHead(_BodyObstacle):
    """The box does not pass through the head (a circle)."""

    switch = "box_head"
    shape = "head"


class BoxTrunk(_BodyObstacle):
    """The box does not pass through the trunk (a capsule from hip to shoulder)."""

    switch = "box_trunk"
    shape = "trunk"


class BoxThigh(_BodyObstacle):
    """The box does not pass through the thighs (a capsule from knee to hip)."""

    switch = "box_thigh"
    shape = "thigh"


class BoxShin(_BodyObstacle):
    """The box does not pass through the shins (a capsule from ankle to knee)."""

    switch = "box_shin"
    shape = "shin"


class _Exists(Rule):
    """A "there exists a node" rule ``g_k >= 0``, with stage-wise accumulators."""

    name: ClassVar[str] = ""

    def value(self, s: StageView) -> ca.SX:
        raise NotImplementedError

    def groups(self, s: StageView) -> list[Group]:
        g = self.value(s)
        s.probes[f"exists_{self.name}"] = g
        if s.terminal:
            acc = s.declare(Variable(f"acc_{self.name}", 2, kind="state", start=0.0))
            lam = s.declare(Variable(f"lam_{self.name}", 1, 0.0, 1.0, kind="terminal",
                                     init=self._initial_last))
            return [Group(f"other.{self.name}", acc[0] + lam * g),
                    Group(f"transcription.simplex_{self.name}", acc[1] + lam, 1.0, 1.0)]
        acc = s.declare(Variable(f"acc_{self.name}", 2, kind="state", start=0.0))
        lam = s.declare(Variable(f"lam_{self.name}", 1, 0.0, 1.0, init=self._initial))
        acc_var = s.variables[-2]
        acc_var.next = ca.vertcat(acc[0] + lam * g, acc[1] + lam)
        return []

    def _weights(self, probes: dict) -> np.ndarray:
        # Soft weights on the nodes where the rule comes closest to holding (2 cm).
        g = np.concatenate([probes[f"exists_{self.name}"][:, 0],
                            probes[f"exists_{self.name}_last"][:, 0]])
        e = np.exp((g - g.max()) / 0.02)
        return e / e.sum()

    def _initial(self, probes: dict) -> np.ndarray:
        return self._weights(probes)[:-1, None]

    def _initial_last(self, probes: dict) -> np.ndarray:
        return self._weights(probes)[-1:, None]


class CgBehind(_Exists):
    """The paper's first CG rule: at some node the CG is behind its start position."""

    switch = "cg_behind"
    name = "cg_behind"

    def value(self, s: StageView) -> ca.SX:
        return s.par["cg_start_x"] - s.cg[0] - s.par["cg_margin"]


class CgAbove(_Exists):
    """The paper's second CG rule: at some node the CG is above its final height."""

    switch = "cg_above"
    name = "cg_above"

    def value(self, s: StageView) -> ca.SX:
        return s.cg[1] - s.par["cg_end_z"] - s.par["cg_margin"]


class Minimax(Rule):
    """The minimax criterion's epigraph: a constant state ``peak`` bounds every |M/S|."""

    def applies(self, structure: Structure) -> bool:
        return structure.criterion == "minimax"

    def groups(self, s: StageView) -> list[Group]:
        peak = s.declare(Variable("peak", 1, kind="state",
                                  init=lambda probes: np.ones((len(probes["_stages"]), 1))))
        s.probes["_peak"] = peak  # the objective's term at the last node
        if s.terminal:
            return []
        s.variables[-1].next = peak
        return [Group("criterion.minimax", ca.vertcat(k["tau"] / k["s_f"] - peak,
                                                      -k["tau"] / k["s_e"] - peak), -INF, 0.0,
                      at_node=node) for k, node in _kinetic_samples(s)]


#: Every rule, in the order its groups appear in a stage's rows.
RULES: tuple[Rule, ...] = (
    RangeOfMotion(), Velocity(), Strength(), Stability(), BoxFloor(), BoxTable(), BoxKnee(),
    BoxHead(), BoxTrunk(), BoxThigh(), BoxShin(), CgBehind(), CgAbove(), Minimax(),
)
