"""Predict a lift: validate the task, solve the stage-ordered OCP in stages, assemble a Solution.

Stages of a solve (each reported in ``Solution.stages``):

* from a known motion (``initial_guess``, a neighbouring task's solution):
  ``warm``, the paper's if-then rules in the mode form with the schedule read
  off the guess, started from the guess; then ``switch`` re-solves while some
  sample's enforced alternative binds and another holds (see
  :mod:`liftsim.ocp.schedule`), so the result is a local optimum of the rules
  themselves, not only of the schedule. If this fails, the cold stages run.
* from defaults: ``smooth``, the box in front of the knee everywhere and no
  table rule (mode form), from a minimum-jerk motion; then ``full``, the rules
  as exact disjunctions (convex weights per sample) warm from ``smooth``. If
  they fail, the ``warm`` stages run from the nearest lift of the built-in
  library (:mod:`liftsim.ocp.library`), which ``initial_guess="library"`` asks
  for first.

Every stage runs with ``options.solver`` (fatrop by default); if fatrop does
not converge the same stage is solved again by IPOPT (``<stage>-ipopt``).
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from liftsim._validation import check_instance
from liftsim.body.dynamics import Dynamics, dynamics_for
from liftsim.body.model import GRAVITY, JOINT_NAMES, POINT_INDEX, load_model
from liftsim.body.posture import end_postures
from liftsim.body.strength import strength_at
from liftsim.errors import InfeasibleError, InputError
from liftsim.ocp import library
from liftsim.ocp import schedule as sched
from liftsim.ocp.assemble import assemble
from liftsim.ocp.motion import minimum_jerk
from liftsim.ocp.motion import sample as sample_motion
from liftsim.ocp.problem import StageProblem, parameter_vector, problem_for
from liftsim.ocp.rules import Structure, obstacle_segments
from liftsim.ocp.sensitivity import sensitivity
from liftsim.ocp.settings import solver_options, status_of
from liftsim.options import Options
from liftsim.solution import Solution, StageStats
from liftsim.subject import Subject
from liftsim.task import Task, check_layout

Progress = Callable[[str], None]
#: Re-solves of a warm start while samples switch alternative.
MAX_SWITCH_ROUNDS = 2
#: ``initial_guess`` that asks for the nearest lift of :mod:`liftsim.ocp.library`.
LIBRARY = "library"
#: How far the fixed end postures may reach into a body obstacle [m].
POSTURE_CLEARANCE_TOLERANCE = 1e-3


def _check_static_strength(subject: Subject, task: Task, dynamics: Dynamics,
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


def _check_arguments(subject: object, task: object, options: object, progress: object,
                     initial_guess: object) -> None:
    """solve()'s arguments are the input objects, not their dictionaries or names."""
    check_instance("subject", subject, Subject, "a liftsim.Subject")
    check_instance("task", task, Task, "a liftsim.Task")
    if options is not None:
        check_instance("options", options, Options, "a liftsim.Options or None")
    if progress is not None and not callable(progress):
        raise InputError("progress", progress, "a function of one line of text, or None")
    if initial_guess is not None and not (isinstance(initial_guess, str)
                                          and initial_guess == LIBRARY):
        check_instance("initial_guess", initial_guess, Solution,
                       f'a liftsim.Solution, "{LIBRARY}" or None')
    check_layout(task, subject.height)


def _points_at_rest(dynamics: Dynamics, q: np.ndarray) -> np.ndarray:
    """The model's points (x, z) at posture ``q``, (2, points) [m] (columns: POINT_INDEX)."""
    return np.array(dynamics.points(q, np.zeros(5), np.zeros(5))[0])[[0, 2]]


def _check_body_clearance(options: Options, task: Task, dynamics: Dynamics,
                          values: dict, q0: np.ndarray, q1: np.ndarray) -> None:
    """An end posture whose box is inside the body makes the task infeasible."""
    half = np.array([task.box_width / 2, task.box_height / 2])
    for name, q in (("start", q0), ("end", q1)):
        p = _points_at_rest(dynamics, q)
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


def parameter_values(subject: Subject, task: Task, options: Options, dynamics: Dynamics,
                     q0: np.ndarray, q1: np.ndarray) -> dict:
    """The task's and the body's parameters by name (see :data:`liftsim.ocp.problem.PARAMS`)."""
    s_f, s_e = subject.strengths()
    table = task.table
    cg0 = np.array(dynamics.com(q0, task.load)[1]).ravel()
    cg1 = np.array(dynamics.com(q1, task.load)[1]).ravel()
    upright = np.array(dynamics.points(np.zeros(5), np.zeros(5), np.zeros(5))[0])
    head_axis = float(np.linalg.norm(upright[:, POINT_INDEX["head"]]
                                     - upright[:, POINT_INDEX["hip"]]))
    top = (table.top_height - options.contact_tolerance) if table else 0.0
    # A table closed below has no "below the slab": the slab reaches the floor.
    underside = (table.top_height - table.thickness) if table and table.open_below else -1e3
    return {
        "duration": task.duration, "load": task.load, "box_width": task.box_width,
        "box_height": task.box_height,
        "table_edge": table.front_edge_x if table else 0.0, "table_top": top,
        "table_underside": underside,
        "tolerance": task.tolerance, "strength_flexion": s_f, "strength_extension": s_e,
        "cg_margin": options.cg_margin, "mgh": subject.mass * GRAVITY * subject.height,
        "stability_margin": options.stability_margin, "cg_start_x": cg0[0], "cg_end_z": cg1[2],
        "height": subject.height, "head_axis": head_axis, "jerk_weight": options.jerk_weight,
        "jerk_change_weight": options.jerk_change_weight, "body": dynamics.numbers.values,
    }


@dataclass(frozen=True)
class WarmStart:
    """The decision vector and multipliers of a solution's last stage, for warm starts.

    Attributes:
        structure: the shape of the problem they belong to
        w: decision vector
        lam_g: constraint multipliers
        lam_x: bound multipliers
        schedule: the mode schedule (mode form), or None
    """

    structure: Structure
    w: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    schedule: dict | None


@dataclass
class _Stage:
    """One solved stage: the problem, the optimum and what the solver said."""

    problem: StageProblem
    schedule: dict | None
    w: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    stats: StageStats

    @property
    def success(self) -> bool:
        return self.stats.status == "success"


class _IterationReport(ca.Callback):
    """Per-iteration progress (IPOPT calls it; fatrop does not) and the time limit."""

    def __init__(self, stage: str, nx: int, ng: int, progress: Progress | None,
                 deadline: float | None) -> None:
        ca.Callback.__init__(self)
        self.stage, self.nx, self.ng = stage, nx, ng
        self.progress, self.deadline = progress, deadline
        self.iteration = 0
        self.construct("report_" + "".join(c if c.isalnum() else "_" for c in stage), {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg: list) -> list:
        self.iteration += 1
        if self.progress is not None:
            self.progress(f"{self.stage}: iteration {self.iteration}, objective "
                          f"{float(arg[1]):.6f}")
        late = self.deadline is not None and _time.perf_counter() > self.deadline
        return [1 if late else 0]


class _Solver:
    """Runs the stages of one solve: bounds, solver choice, fallback, statistics, progress."""

    def __init__(self, subject: Subject, task: Task, options: Options, q0: np.ndarray,
                 q1: np.ndarray, params: np.ndarray, progress: Progress | None) -> None:
        self.subject, self.task, self.options = subject, task, options
        self.q0, self.q1, self.params, self.progress = q0, q1, params, progress
        self.stats: list[StageStats] = []
        #: seconds spent building problems and solvers, and what the next stage owes
        self.build_time = 0.0
        self._unclaimed_build = 0.0
        self.deadline = (None if options.time_limit is None
                         else _time.perf_counter() + options.time_limit)
        lo, hi = subject.rom_rad()
        vel = subject.velocity_limit.as_array()
        self.limits = {"rom_lower": lo, "rom_upper": hi, "velocity_lower": -vel,
                       "velocity_upper": vel, "velocity": vel,
                       "acceleration": subject.acceleration_limit.as_array(),
                       "jerk": subject.jerk_limit.as_array()}
        c = options.constraints
        self.use = {"range_of_motion": c.range_of_motion, "velocity": c.velocity,
                    "acceleration": c.acceleration, "jerk": c.jerk}

    def problem(self, dynamics: Dynamics, structure: Structure) -> StageProblem:
        """The problem of ``structure``, its build time counted (0 when built before)."""
        start = _time.perf_counter()
        problem = problem_for(dynamics, structure)
        self._count_build(_time.perf_counter() - start)
        return problem

    def _count_build(self, seconds: float) -> None:
        self.build_time += seconds
        self._unclaimed_build += seconds

    def out_of_time(self) -> bool:
        return self.deadline is not None and _time.perf_counter() > self.deadline

    def run(self, name: str, problem: StageProblem, w0: np.ndarray, schedule: dict | None,
            warm: tuple[np.ndarray, np.ndarray] | bool = False, solver: str | None = None
            ) -> _Stage:
        """Solve one stage; fatrop failures are retried with IPOPT.

        Args:
            name: the stage's name in the statistics
            problem: the NLP
            w0: the initial guess
            schedule: the mode schedule (mode form), or None
            warm: True for a near-optimal guess, or its multipliers (lam_g, lam_x)
            solver: the solver, default ``options.solver``
        """
        lbx, ubx = problem.variable_bounds(self.limits, self.q0, self.q1, self.use)
        lbg, ubg = problem.bounds(self.limits, schedule)
        solver = solver or self.options.solver
        result = self._solve(name, problem, solver, w0, warm, schedule, (lbx, ubx, lbg, ubg))
        if not result.success and solver == "fatrop" and not self.out_of_time():
            result = self._solve(f"{name}-ipopt", problem, "ipopt", w0, warm, schedule,
                                 (lbx, ubx, lbg, ubg))
        return result

    def _solve(self, name: str, problem: StageProblem, solver_name: str, w0: np.ndarray,
               warm: tuple | bool, schedule: dict | None, bnds: tuple) -> _Stage:
        lbx, ubx, lbg, ubg = bnds
        left = None if self.deadline is None else max(self.deadline - _time.perf_counter(),
                                                      1e-3)
        callback = None
        if solver_name == "ipopt" and (self.progress is not None or left is not None):
            callback = _IterationReport(name, problem.nw, problem.ng, self.progress,
                                        self.deadline)
        multipliers = isinstance(warm, tuple) and solver_name == "ipopt"
        opts = solver_options(self.options, solver_name, warm=warm is not False,
                              callback=callback, time_limit=left, multipliers=multipliers)
        start = _time.perf_counter()
        solver = problem.solver(solver_name, opts) if callback is None else ca.nlpsol(
            "lift", solver_name, problem.oracle(solver_name), opts)
        self._count_build(_time.perf_counter() - start)
        build, self._unclaimed_build = self._unclaimed_build, 0.0
        args = {"x0": np.clip(w0, lbx, ubx), "p": self.params, "lbx": lbx, "ubx": ubx,
                "lbg": lbg, "ubg": ubg}
        if multipliers:
            args["lam_g0"], args["lam_x0"] = warm
        start = _time.perf_counter()
        sol = solver(**args)
        elapsed = _time.perf_counter() - start
        raw = solver.stats()
        status, message = status_of(raw, self.options.max_iterations)
        w = np.array(sol["x"]).ravel()
        if status == "success" and _violation(problem, w, self.params, lbx, ubx, lbg, ubg) > 1e-5:
            status, message = "solver_error", message + " (but constraints violated)"
        stats = StageStats(name=name, return_status=message, status=status,
                           iterations=int(raw.get("iter_count", -1)), solve_time_s=elapsed,
                           build_time_s=build, objective=float(sol["f"]),
                           variables=problem.nw, constraints=problem.ng)
        self.stats.append(stats)
        if self.progress is not None:
            self.progress(f"stage {name}: {status} ({message}) in {stats.iterations} "
                          f"iterations, {elapsed:.2f} s, objective {stats.objective:.4f}")
        return _Stage(problem, schedule, w, np.array(sol["lam_g"]).ravel(),
                      np.array(sol["lam_x"]).ravel(), lbx, ubx, lbg, ubg, stats)


def _violation(problem: StageProblem, w: np.ndarray, params: np.ndarray, lbx: np.ndarray,
               ubx: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> float:
    g = np.array(problem.constraint_function(w, params)).ravel()
    return float(max(0.0, np.max(lbg - g), np.max(g - ubg), np.max(lbx - w), np.max(w - ubx)))


def _violations(stage: _Stage, params: np.ndarray) -> dict[str, float]:
    problem = stage.problem
    g = np.array(problem.constraint_function(stage.w, params)).ravel()
    v = np.maximum(stage.lbg - g, g - stage.ubg)
    out: dict[str, float] = {}
    for name, rows in problem.group_slices().items():
        out[name] = float(max(0.0, np.max(v[rows])))
    out["bounds"] = float(max(0.0, np.max(np.maximum(stage.lbx - stage.w, stage.w - stage.ubx))))
    return out


def _motion_of(guess: Solution | library.LibraryLift, n: int, duration: float
               ) -> tuple[np.ndarray, ...]:
    """Node states and jerks of a previous solution, resampled onto ``n`` intervals."""
    scale = guess.time[-1] / duration  # a guess of another lift time is stretched
    t_new = np.linspace(0.0, duration, n + 1)
    q, qd, qdd = sample_motion(guess.time, guess.q, guess.qd, guess.qdd, guess.jerk,
                               t_new * scale)
    qd, qdd = qd * scale, qdd * scale**2
    jerk = np.diff(qdd, axis=0) / np.diff(t_new)[:, None]
    return q, qd, qdd, jerk


def _structure(options: Options, task: Task, subject: Subject, form: str,
               constraints=None) -> Structure:
    return Structure(options.intervals, options.samples_between_nodes,
                     constraints or options.constraints, task.table is not None,
                     bool(task.table and task.table.open_below),
                     strength_model=subject.strength_model, criterion=options.criterion,
                     layout_form=form)


def _warm_stages(run: _Solver, dynamics: Dynamics,
                 guess: Solution | library.LibraryLift) -> _Stage:
    """Start from a neighbouring solution.

    With the guess's own decision vector and multipliers (same problem shape):
    that problem, warm, by IPOPT, which takes multipliers. Otherwise the mode
    form with the schedule read off the guess's motion, then switch rounds until
    no sample needs one.
    """
    o, t, s = run.options, run.task, run.subject
    previous = getattr(guess, "_warm_start", None)
    if previous is not None:
        problem = run.problem(dynamics, previous.structure)
        same = (previous.structure == _structure(o, t, s, previous.structure.layout_form)
                and guess.time[-1] == t.duration)
        if same and previous.w.size == problem.nw:
            return run.run("warm", problem, previous.w, previous.schedule,
                           warm=(previous.lam_g, previous.lam_x), solver="ipopt")
    problem = run.problem(dynamics, _structure(o, t, s, "modes"))
    w = problem.pack(*_motion_of(guess, o.intervals, t.duration), run.params)
    schedule = sched.from_values(sched.alternatives(problem, w, run.params))
    stage = run.run("warm", problem, w, schedule, warm=True)
    for k in range(MAX_SWITCH_ROUNDS):
        if not stage.success or run.out_of_time():
            break
        values = sched.alternatives(problem, stage.w, run.params)
        schedule, count = sched.switches(stage.schedule, values,
                                         sched.multipliers(problem, stage.lam_g))
        if count == 0:
            break
        nxt = run.run(f"switch{k + 1}", problem, stage.w, schedule, warm=True)
        if not nxt.success or nxt.stats.objective >= stage.stats.objective:
            break
        stage = nxt
    return stage


def _library_guess(subject: Subject, task: Task, dynamics: Dynamics, q0: np.ndarray,
                   q1: np.ndarray) -> tuple[library.LibraryLift | None, dict]:
    """The library lift nearest to the task, and what the solution records about it."""
    grip = POINT_INDEX["grip"]
    boxes = [_points_at_rest(dynamics, q)[:, grip] for q in (q0, q1)]
    found = library.nearest(library.features(subject.height, subject.mass, task.load,
                                             task.duration, *boxes, task.table))
    if found is None:
        return None, {"from": LIBRARY, "name": None, "used": False}
    lift, dist = found
    return lift, {"from": LIBRARY, "name": lift.name, "distance": dist}


def _box_in_front_of_knees(run: _Solver, dynamics: Dynamics) -> bool:
    """Whether both end postures have the box's back face in front of the knee (less tolerance)."""
    half = run.task.box_width / 2
    for q in (run.q0, run.q1):
        x = _points_at_rest(dynamics, q)[0]
        knee, grip = x[POINT_INDEX["knee"]], x[POINT_INDEX["grip"]]
        if grip - half < knee + run.task.tolerance:
            return False
    return True


def _cold_stages(run: _Solver, dynamics: Dynamics) -> _Stage:
    """``smooth`` (box in front of the knee, no table rule) then ``full`` (disjunctions).

    ``full`` starts from the minimum-jerk motion instead when ``smooth`` cannot
    hold next to an end posture (box behind the knee) or fails.
    """
    o, t, s = run.options, run.task, run.subject
    _, q, qd, qdd, jerk = minimum_jerk(run.q0, run.q1, t.duration, o.intervals)
    cons = o.constraints
    if not (o.continuation and cons.continuation_needed) or (
            cons.box_knee and not _box_in_front_of_knees(run, dynamics)):
        # The smooth stage's "box in front of the knee" cannot hold next to an end
        # posture with the box behind the knee (a deep squat): the full rules directly.
        problem = run.problem(dynamics, _structure(o, t, s, "disjunction"))
        return run.run("full", problem, problem.pack(q, qd, qdd, jerk, run.params), None)
    modes = run.problem(dynamics, _structure(o, t, s, "modes"))
    smooth = run.run("smooth", modes, modes.pack(q, qd, qdd, jerk, run.params),
                     sched.in_front_of_knee(modes) if cons.box_knee else {})
    if run.out_of_time():
        return smooth
    full = run.problem(dynamics, _structure(o, t, s, "disjunction"))
    if not smooth.success:
        return run.run("full", full, full.pack(q, qd, qdd, jerk, run.params), None)
    m = modes.unpack(smooth.w)
    return run.run("full", full, full.pack(m["q"], m["qd"], m["qdd"], m["jerk"], run.params),
                   None)


def solve(subject: Subject, task: Task, options: Options | None = None,
          progress: Progress | None = None,
          initial_guess: Solution | str | None = None, cold_fallback: bool = True) -> Solution:
    """Predict the lift that minimises total muscular effort.

    Args:
        subject: who lifts
        task: what is lifted, where to, how fast
        options: discretisation, constraints and solver settings
        progress: called with one line per stage and, with IPOPT, per iteration
        initial_guess: a solution of a neighbouring task, or ``"library"`` for
            the nearest lift of the built-in library (:mod:`liftsim.ocp.library`);
            when given, the problem starts from its motion (resampled to this
            task's grid and lift time) and the cold stages run only if that
            fails. Without one, a cold start that fails is retried from the
            library's nearest lift. The solution says where it started in
            ``extra["warm_start"]``.
        cold_fallback: whether a failed start from ``initial_guess`` runs the
            cold stages (False: the failed warm result is returned, as a sweep's
            rescue wants when it tries several neighbours in turn)

    Returns:
        The :class:`Solution`; check ``solution.success``. Bad input raises
        :class:`~liftsim.errors.InputError`; a task that is infeasible before any
        solve (a held posture beyond strength, a box inside the body at an end
        posture) raises :class:`~liftsim.errors.InfeasibleError`.
    """
    _check_arguments(subject, task, options, progress, initial_guess)
    if not isinstance(cold_fallback, bool):
        raise InputError("cold_fallback", cold_fallback, "True or False")
    options = options or Options()
    t_build = _time.perf_counter()
    human = load_model(subject.height, subject.mass)
    dynamics = dynamics_for(human)
    q0, q1 = end_postures(subject, task, dynamics, options.contact_tolerance)
    if options.constraints.strength:
        _check_static_strength(subject, task, dynamics, q0, q1)
    values = parameter_values(subject, task, options, dynamics, q0, q1)
    _check_body_clearance(options, task, dynamics, values, q0, q1)
    params = parameter_vector(values)
    run = _Solver(subject, task, options, q0, q1, params, progress)
    build_time = _time.perf_counter() - t_build

    result = None
    guess, origin = initial_guess, None
    if isinstance(initial_guess, str):
        guess, origin = _library_guess(subject, task, dynamics, q0, q1)
    elif initial_guess is not None:
        origin = {"from": "solution", "name": initial_guess.name}
    if guess is not None:
        result = _warm_stages(run, dynamics, guess)
        origin["used"] = result.success
    if (result is None or (not result.success and cold_fallback)) and not run.out_of_time():
        result = _cold_stages(run, dynamics)
        if not result.success and origin is None and not run.out_of_time():
            # A cold start can stall in the disjunctions (a table at chest height, say)
            # where a solved neighbour's order of contacts leads straight to a solution.
            guess, origin = _library_guess(subject, task, dynamics, q0, q1)
            origin["after"] = "cold start failed"
            if guess is not None:
                retry = _warm_stages(run, dynamics, guess)
                origin["used"] = retry.success
                if retry.success:
                    result = retry
    problem, w = result.problem, result.w
    nodes = problem.unpack(w)
    X = np.hstack([nodes["q"], nodes["qd"], nodes["qdd"]]).T
    effort = problem.effort(w, params)
    solution = assemble(subject=subject, task=task, options=options, dynamics=dynamics,
                        X=X, U=nodes["jerk"].T, stages=run.stats,
                        violations=_violations(result, params),
                        build_time=build_time + run.build_time,
                        effort=effort,
                        sensitivity=sensitivity(problem, w, params, result.lam_g, result.lam_x,
                                                result.lbg, result.ubg))
    # What a warm start from this solution can reuse (not serialised with the solution).
    object.__setattr__(solution, "_warm_start", WarmStart(result.problem.structure, result.w,
                                                          result.lam_g, result.lam_x,
                                                          result.schedule))
    if origin is not None:
        solution.extra["warm_start"] = origin
    solution.extra["criterion"] = {
        "name": options.criterion, "jerk_weight": options.jerk_weight,
        "jerk_change_weight": options.jerk_change_weight,
        "objective": result.stats.objective,
        "effort": effort,
    }
    return solution

