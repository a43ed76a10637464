"""How the lift is computed: discretisation, constraint switches, solver settings."""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

from liftsim._validation import check_bool, check_choice, check_int, check_range
from liftsim.errors import InputError

#: The paper's four constraint classes and the switches that belong to each.
CONSTRAINT_CLASSES: dict[str, tuple[str, ...]] = {
    "kinematic": ("range_of_motion", "velocity", "acceleration", "jerk"),
    "kinetic": ("strength",),
    "layout": ("box_table", "box_knee", "box_floor"),
    "body": ("box_head", "box_trunk", "box_thigh", "box_shin"),
    "other": ("cg_behind", "cg_above"),
    "balance": ("stability",),
}
#: fatrop (in CasADi's wheel) exploits the stage-ordered NLP; IPOPT (MUMPS) solves
#: the same NLP and is the fallback when fatrop fails.
SOLVERS = ("fatrop", "ipopt")
#: Performance criteria: the paper's, and the alternatives its concluding remarks ask for.
CRITERIA = ("effort", "torque", "jerk", "power", "minimax")
#: The largest smoothing weights accepted (``jerk_weight``, ``jerk_change_weight``).
MAX_JERK_WEIGHT = 1000.0
MAX_JERK_CHANGE_WEIGHT = 100.0
#: The largest box-path weight accepted (``box_path_weight``).
MAX_BOX_PATH_WEIGHT = 1000.0


@dataclass(frozen=True)
class Constraints:
    """Which constraints are enforced; every switch is on by default.

    ``Constraints.paper()`` is the paper's exact set: no balance rule and no
    body obstacles (the box may then pass through the thighs and trunk).

    Args:
        range_of_motion: joint angles within the subject's range of motion
        velocity: joint speeds within the limits
        acceleration: joint accelerations within the limits
        jerk: joint jerks within the limits
        strength: |moment| <= strength at every joint
        box_table: the box does not cut the table top (paper's first if-then rule)
        box_knee: the box does not hit the knee (paper's second if-then rule)
        box_floor: the box stays above the floor
        box_head: the box does not pass through the head, a circle (not in the paper)
        box_trunk: the box does not pass through the trunk, a capsule from hip
            to shoulder (not in the paper)
        box_thigh: the box does not pass through the thighs, a capsule from
            knee to hip (not in the paper)
        box_shin: the box does not pass through the shins, a capsule from
            ankle to knee (not in the paper, which relies on the start posture)
        cg_behind: the system CG moves behind its start position at least once
        cg_above: the system CG rises above its final height at least once
        stability: the centre of pressure stays between heel and toe with a
            margin, at nodes and midpoints (not in the paper)
    """

    range_of_motion: bool = True
    velocity: bool = True
    acceleration: bool = True
    jerk: bool = True
    strength: bool = True
    box_table: bool = True
    box_knee: bool = True
    box_floor: bool = True
    box_head: bool = True
    box_trunk: bool = True
    box_thigh: bool = True
    box_shin: bool = True
    cg_behind: bool = True
    cg_above: bool = True
    stability: bool = True

    def __post_init__(self) -> None:
        for f in fields(self):
            check_bool(f"options.constraints.{f.name}", getattr(self, f.name))

    @classmethod
    def paper(cls) -> Constraints:
        """The paper's constraint set: kinematic, kinetic, layout and CG rules only."""
        return cls().without("body", "balance")

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Every switch name."""
        return tuple(f.name for f in fields(cls))

    def without(self, *names: str) -> Constraints:
        """A copy with the named switches, or whole classes, turned off."""
        return self._set(names, False)

    def only(self, *names: str) -> Constraints:
        """Only the named switches, or whole classes, on."""
        off = Constraints(**{n: False for n in self.names()})
        return off._set(names, True)

    def _set(self, names: tuple[str, ...], value: bool) -> Constraints:
        changes: dict[str, bool] = {}
        for name in names:
            members = CONSTRAINT_CLASSES.get(name, (name,))
            for member in members:
                if member not in self.names():
                    raise InputError("options.constraints", name,
                                     f"one of {self.names() + tuple(CONSTRAINT_CLASSES)}")
                changes[member] = value
        return replace(self, **changes)

    @property
    def continuation_needed(self) -> bool:
        """Whether an if-then layout rule (what continuation eases) is on."""
        return self.box_table or self.box_knee


@dataclass(frozen=True)
class Options:
    """Settings of the transcription and the solver.

    Args:
        intervals: number of shooting intervals N
        samples_between_nodes: extra instants per interval where the layout
            constraints are also enforced, on the exact polynomial motion
        constraints: the constraint switches
        cg_margin: how far the CG must pass its reference, the paper's strict
            inequality made a margin [m]
        stability_margin: distance the centre of pressure keeps from heel and
            toe when the stability constraint is on [m]
        contact_tolerance: how far a box resting on the floor, the table top or
            against the table's underside may overlap it [m]: contact within it
            is contact, so a centre typed to the millimetre or an end posture's
            rounding is not refused (1 mm; it was 0.1 mm on the table and 1
            micrometre on the floor). While the box moves it may overlap a
            surface by 0.5 mm at most
            (:data:`liftsim.ocp.formulation.preflight.MOTION_CONTACT_SLACK`)
        solver: ``"fatrop"`` (structure-exploiting, the default) or ``"ipopt"``
            (with MUMPS); with ``atlas_starts`` 0, IPOPT also takes over a
            coarse-grid stage fatrop fails
        max_iterations: iteration limit per stage
        time_limit: wall-time limit of the whole solve [s], or None for none
        tolerance: solver convergence tolerance
        jerk_weight: weight of the integral of the squared jerk (per joint, in
            units of 1000 rad/s^3) added to the criterion [-]; it makes the motion
            smooth and determines the arms, which the effort barely fixes; 0 is
            the paper's pure criterion. The solution reports the effort alone.
            It applies as given to a 2.6 s lift and scales with (T / 2.6 s)^4
            (:func:`liftsim.ocp.formulation.preflight.smoothing_scale`); a lift
            whose held effort rate is above 0.8 (heavier or weaker-jointed than
            the measured validation lifts and the paper's, 0.445) scales it
            further with the square of that rate
            (:func:`liftsim.ocp.formulation.preflight.effort_scale`). The
            default, 100: on the 29 lifts of the population benchmark (seed 19)
            that solved at 30, 60 and 100, 27 passed the independent
            plausibility check at 100, against 24 at 60 and 15 at 30, for 8 %
            more effort (median, at most 17 %); at 30 the knee bends a second
            time while the box is set down (docs/smoothing.md)
        jerk_change_weight: weight of the integral of the squared rate of
            change of the jerk from one interval to the next, times (0.052 s)^2,
            the paper lift's interval (same units as ``jerk_weight``) [-]; it
            damps the node-to-node zig-zag a piecewise-constant jerk allows, the
            same on any grid; 0 turns it off. Scaled with the lift time and the
            effort as ``jerk_weight`` is. The default, 30: on the population
            benchmark (200 draws and twins) 138 of 142 solved lifts passed the
            plausibility check against 136 of 143 at 0, for 0.4 % more effort
            (median); the measured lifts' mean RMSE 7.90 against 7.86 deg
            (docs/smoothing.md)
        box_path_weight: weight of the integral of the box's squared
            acceleration, in units of g [-]. People carry a load along a
            smooth path in space (the minimum hand-jerk model of reaching,
            Flash & Hogan 1985), where the effort alone keeps the box close to
            the body until late and then swings it out onto the table. Scaled
            with the lift time as ``jerk_weight`` is, (T / 2.6 s)^4, but not
            with the effort. 0 (the default, the paper's criterion) builds no
            term. 25 is the weight validated on the measured lifts: on the 33
            squat lifts of S1 and S3-S7 the forearm's RMSE falls from 11.0 to
            8.6 deg (r 0.69 to 0.86) and the mean from 7.90 to 7.61 deg. A lift
            that still chatters after the smoother's raises is solved without
            the term (``extra["smoothing_raised"]``). On the population
            benchmark at 25 every lift solved at 0 solves and passes the
            plausibility check, at a p95 of 0.60 against 0.47 s. It is not the
            default yet: the paper lift's answer from the atlas then lands
            5.5 % above the cold path's optimum, and a 4-interval solve of it
            fails (docs/population.md, session 24)
        criterion: what the lift minimises: ``"effort"`` (the paper's integral
            of sum (M/S)^2), ``"torque"`` (integral of sum M^2 / (m g h)^2),
            ``"jerk"`` (integral of sum jerk^2 / (1000 rad/s^3)^2), ``"power"``
            (integral of sum (M qd)^2 / (m g h)^2 [1/s^2]) or ``"minimax"``
            (the largest |M/S| over the lift, plus 1e-3 times the effort so
            that the motion is unique)
        continuation: solve without the layout constraints first (the box
            kept in front of the knees instead), then warm-start the full problem
        coarse_intervals: a cold start on at least twice this many intervals,
            with a smoothing weight, first solves the task on this many, then
            starts the full grid from that motion and its order of contacts
            (the ``warm`` stages); 0: off. On the paper's lifts (N = 50 and 100)
            15 was 2-4x faster than the cold stages on the full grid and landed
            at the same or a lower optimum (``benchmarks/bench_ocp.py``).
            Without smoothing (both jerk weights 0) the arms are nearly free and
            the coarse motion led to a 2 % higher optimum on the table lift, so
            the pass is skipped there
        atlas_starts: how many atlas lifts (:mod:`liftsim.ocp.strategy.atlas`)
            a solve without a guess of the caller's starts from in turn, the
            best of the 8 nearest by distance and start violation
            (:mod:`liftsim.ocp.strategy.starts`), before the start through the way out from under
            the table and the coarse and cold stages; 0: neither of these
            starts, the coarse and cold stages only. Default 4: the nearest
            entries are often not the ones that converge (of the 28
            population lifts, seed 19, that 2 starts left unsolved in 10 s,
            3 starts solved 5 and 4 solved 10; on seed 7, which did not
            choose it, 42 of 50 solved against 39). A lift the first starts
            solve does not change; one that no start solves spends up to two
            more warm budgets (about 2.5 s each) before the way out and the
            coarse pass
        atlas_best_of: how many of those starts must solve before the lowest
            optimum is kept; 1: the first that solves. Two starts of the same
            task can end in different local optima. Across the population
            benchmark (``benchmarks/bench_optima.py``, 145 lifts) the first
            start's optimum was more than 5 % above the lowest that any of the
            8 nearest starts reached on 12 lifts (32 % at worst), 2 with 2.
            A larger value costs about that many times the solver time; the
            atlas's own lifts are solved with 4 (:mod:`liftsim.sweep.atlas_build`)
        start_processes: how many atlas starts' first budgets run at once
            (:mod:`liftsim.ocp.strategy.parallel_starts`). The first runs in
            this process; with 2 or more, one still running after 30
            iterations moves into a forked process and the next starts
            beside it, each in a process of its own. A start whose objective
            rises above twice its start's value (heading into a poorer
            optimum) is stopped, and the answer is still the first start, in
            rank order, that converges. 1: one at a time, the later ones
            each in a forked process; 0: one at a time, all in this process
            (as off Linux, or while another thread runs: a sweep's worker
            processes and a Jupyter kernel run threads). With 2 or
            more, the diagnosis of a task no start solves also tries that
            many rule families at once
            (:mod:`liftsim.ocp.strategy.parallel_diagnosis`). Default 2, for
            the two cores of the reference machine
        lift_time_ladder: whether a lift that no start solves is tried again
            slower (:mod:`liftsim.ocp.strategy.lift_time`: 1.5 down to 1.0 times
            its lift time, each from the last): the infeasible answer then says
            how long the lift must take, and a ladder that reaches 1.0 solves it
        raise_smoothing: whether a solved lift whose joints chatter (the
            smoothness check of :mod:`liftsim.analysis.plausibility`) is solved
            again with both jerk weights 1.5, 2 or 3 times larger until it does
            not (:mod:`liftsim.ocp.strategy.smoother`); never with both weights 0
        verbose: print the solver's iteration log
    """

    intervals: int = 50
    samples_between_nodes: int = 1
    constraints: Constraints = field(default_factory=Constraints)
    cg_margin: float = 0.005
    stability_margin: float = 0.02
    contact_tolerance: float = 1e-3
    solver: str = "fatrop"
    max_iterations: int = 1000
    time_limit: float | None = None
    tolerance: float = 1e-8
    jerk_weight: float = 100.0
    jerk_change_weight: float = 30.0
    box_path_weight: float = 0.0
    criterion: str = "effort"
    continuation: bool = True
    coarse_intervals: int = 15
    atlas_starts: int = 4
    atlas_best_of: int = 1
    start_processes: int = 2
    lift_time_ladder: bool = True
    raise_smoothing: bool = True
    verbose: bool = False

    def __post_init__(self) -> None:
        for name, low, high in (("intervals", 4, 1000), ("samples_between_nodes", 0, 20),
                                ("max_iterations", 1, 100000), ("coarse_intervals", 0, 500),
                                 ("atlas_starts", 0, 10), ("atlas_best_of", 1, 10),
                                 ("start_processes", 0, 8)):
            object.__setattr__(self, name, check_int(f"options.{name}", getattr(self, name),
                                                     low, high))
        if 0 < self.coarse_intervals < 4:
            raise InputError("options.coarse_intervals", self.coarse_intervals,
                             "0 (off) or an integer in [4, 500]")
        for name in ("continuation", "lift_time_ladder", "raise_smoothing", "verbose"):
            check_bool(f"options.{name}", getattr(self, name))
        check_range("options.cg_margin", self.cg_margin, 0.0, 0.5, "m")
        check_range("options.stability_margin", self.stability_margin, 0.0, 0.1, "m")
        check_range("options.contact_tolerance", self.contact_tolerance, 0.0, 0.01, "m")
        check_range("options.tolerance", self.tolerance, 0.0, 1e-2, low_open=True)
        check_range("options.jerk_weight", self.jerk_weight, 0.0, MAX_JERK_WEIGHT)
        check_range("options.jerk_change_weight", self.jerk_change_weight, 0.0,
                    MAX_JERK_CHANGE_WEIGHT)
        check_range("options.box_path_weight", self.box_path_weight, 0.0, MAX_BOX_PATH_WEIGHT)
        if self.time_limit is not None:
            check_range("options.time_limit", self.time_limit, 0.0, 1e6, "s", low_open=True)
        check_choice("options.criterion", self.criterion, CRITERIA)
        check_choice("options.solver", self.solver, SOLVERS)
        if not isinstance(self.constraints, Constraints):
            raise InputError("options.constraints", self.constraints, "a Constraints")
