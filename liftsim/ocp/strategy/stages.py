"""Running the stages of one solve: bounds, solver choice, fallback, statistics, progress.

A :class:`StageRunner` belongs to one solve. Each :meth:`StageRunner.run` solves
one NLP (:class:`~liftsim.ocp.formulation.problem.StageProblem`) from a guess with the
chosen solver, retries a fatrop failure with IPOPT, checks the constraints at
the answer itself, and records a :class:`~liftsim.solution.StageStats`.
"""

from __future__ import annotations

import time as _time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import Any

import casadi as ca
import numpy as np

from liftsim.body.dynamics import Dynamics
from liftsim.ocp.formulation.problem import StageProblem, bound_pattern, problem_for
from liftsim.ocp.formulation.rules import Structure
from liftsim.ocp.strategy import far_rows
from liftsim.ocp.strategy.iterations import FatropReport, IpoptReport, Progress
from liftsim.ocp.strategy.settings import (
    FATROP_MAX_ITERATIONS,
    iterations,
    solver_options,
    status_of,
)
from liftsim.options import Options
from liftsim.solution import StageStats
from liftsim.subject import Subject
from liftsim.task import Task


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
class SolvedStage:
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
    solver: str = "ipopt"
    #: where the solve started, for a retry by another solver: (w0, warm)
    start: tuple | None = None
    #: fatrop's own return flag, or None (IPOPT)
    flag: int | None = None

    @property
    def success(self) -> bool:
        """Whether the stage converged with its constraints met."""
        return self.stats.status == "success"

    @property
    def still_converging(self) -> bool:
        """Whether the stage ran out of iterations with its last steps accepted.

        A fatrop stage that hit the limit in a failed line search or in its
        restoration phase (another flag) is stuck, not slow.
        """
        if self.stats.status != "iteration_limit" or self.stats.name == "time-limit":
            return False
        return self.solver == "ipopt" or self.flag == FATROP_MAX_ITERATIONS

    def violation(self, params: np.ndarray, w: np.ndarray | None = None) -> float:
        """The largest violation of the stage's bounds and rows at w (default: its answer)."""
        w = self.w if w is None else np.clip(w, self.lbx, self.ubx)
        return largest_violation(self.problem, w, params, self.lbx, self.ubx, self.lbg, self.ubg)

    @property
    def ipopt_may_help(self) -> bool:
        """Whether the stage failed with fatrop and IPOPT has not tried it yet."""
        return not self.success and self.solver == "fatrop" and self.start is not None


@dataclass
class StageCall:
    """A stage ready to run: the solver's options and arguments, its solver once built.

    Attributes:
        name: the stage's name in the statistics
        problem: the NLP
        solver_name: ``"fatrop"`` or ``"ipopt"``
        options: the solver's option dictionary
        pattern: the bounds' pattern (:func:`~liftsim.ocp.formulation.problem.bound_pattern`)
        args: the solver's call arguments (start, parameters, bounds)
        schedule: the mode schedule (mode form), or None
        bounds: (lbx, ubx, lbg, ubg)
        w0: the initial guess, before clipping to the bounds
        warm: as :meth:`StageRunner.run` takes it
        max_iterations: the stage's iteration limit
        build: the set-up time [s] its statistics carry
        solver: the ``nlpsol``, once :meth:`nlpsol` built it (or took it from the
            problem's cache)
        callback: IPOPT's iteration callback, kept alive here while the solver
            runs (CasADi holds no reference to it)
        left_out: rows free in ``args`` though bounded in ``bounds``
            (:mod:`~liftsim.ocp.strategy.far_rows`), checked at the end
        acceptable: fatrop may stop at its acceptable tolerance
    """

    name: str
    problem: StageProblem
    solver_name: str
    options: dict
    pattern: bytes
    args: dict
    schedule: dict | None
    bounds: tuple
    w0: np.ndarray
    warm: tuple | bool
    max_iterations: int
    build: float
    solver: ca.Function | None = None
    callback: Any = None
    left_out: np.ndarray | None = None
    acceptable: bool = False

    def nlpsol(self) -> ca.Function:
        """The stage's solver, built once (a forked process builds its own copy)."""
        if self.solver is None:
            self.solver = self.problem.solver(self.solver_name, self.options, self.pattern)
        return self.solver


#: fatrop's cost per iteration and interval before one is measured [s]: about
#: twice the paper lift's on a quiet machine (9 ms at 50 intervals).
PRIOR_SECONDS_PER_ITERATION = 4e-4
#: the budget left for fatrop assumes iterations this much slower than measured
DEADLINE_MARGIN = 1.2


class StageRunner:
    """Runs the stages of one solve: bounds, solver choice, fallback, statistics, progress."""

    def __init__(self, subject: Subject, task: Task, options: Options, q0: np.ndarray,
                 q1: np.ndarray, params: np.ndarray, progress: Progress | None,
                 started: float | None = None) -> None:
        """Set up the stages of one solve.

        Args:
            subject: who lifts
            task: the lift
            options: the solve's settings
            q0: joint angles of the start posture [rad]
            q1: joint angles of the end posture [rad]
            params: the NLP's parameter vector
            progress: called with one line per stage and iteration, or None
            started: the ``time.perf_counter()`` at which the solve began, from
                which ``options.time_limit`` counts (default now)
        """
        self.subject, self.task, self.options = subject, task, options
        self.q0, self.q1, self.params, self.progress = q0, q1, params, progress
        self.stats: list[StageStats] = []
        #: seconds spent building problems and solvers, and what the next stage owes
        self.build_time = 0.0
        self._unclaimed_build = 0.0
        started = _time.perf_counter() if started is None else started
        self.deadline = None if options.time_limit is None else started + options.time_limit
        #: measured seconds per fatrop iteration, by number of intervals
        self._per_iteration: dict[int, float] = {}
        lo, hi = subject.rom_rad()
        vel = subject.velocity_limit.as_array()
        self.limits = {"rom_lower": lo, "rom_upper": hi, "velocity": vel,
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

    def adopt(self, stages: list[StageStats], prefix: str, build_time: float) -> None:
        """Count another solve's stages (a first pass on a coarse grid) as this solve's.

        Args:
            stages: that solve's stage statistics
            prefix: put in front of their names
            build_time: that solve's whole set-up [s]
        """
        self.stats.extend(replace(s, name=prefix + s.name) for s in stages)
        self.build_time += build_time

    def stop(self, after: SolvedStage, reason: str) -> SolvedStage:
        """``after`` as the solve's result, marked as stopped by the time limit.

        For a stage that leaves rules out (``smooth``): its answer is the best
        motion there is, but not a solution of the task, so the solve must not
        report success. A ``time-limit`` entry in the statistics says why.
        """
        stats = replace(after.stats, name="time-limit", status="iteration_limit",
                        return_status=reason, iterations=0, solve_time_s=0.0, build_time_s=0.0)
        self.stats.append(stats)
        return replace(after, stats=stats)

    def give_up(self, after: SolvedStage, reason: str) -> SolvedStage:
        """``after`` as the solve's failed result, with ``reason`` as its message.

        Its status stays the last stage's; an ``unsolved`` entry in the
        statistics says what was tried.
        """
        stats = replace(after.stats, name="unsolved", return_status=reason, iterations=0,
                        solve_time_s=0.0, build_time_s=0.0)
        self.stats.append(stats)
        return replace(after, stats=stats)

    def _within_deadline(self, problem: StageProblem, budget: int | None) -> int | None:
        """The stage's iteration budget, cut so that fatrop stops near the deadline.

        fatrop takes no time limit and cannot be interrupted, so the time left
        becomes iterations, at the cost per iteration measured in this solve (a
        cautious prior before the first stage). The cut budget is rounded down
        to a power of two: every distinct budget is another nlpsol to build.
        """
        if self.deadline is None:
            return budget
        per = self._per_iteration.get(problem.n, PRIOR_SECONDS_PER_ITERATION * problem.n)
        fits = int((self.deadline - _time.perf_counter()) / (DEADLINE_MARGIN * per))
        if budget is not None and budget <= fits or fits >= self.options.max_iterations:
            return budget
        return 1 << max(fits, 1).bit_length() - 1

    def _measured(self, problem: StageProblem, seconds: float, count: int) -> None:
        if count >= 5:  # a short stage's time is mostly set-up
            self._per_iteration[problem.n] = seconds / count

    def out_of_time(self) -> bool:
        """Whether the solve's time limit (or the current phase's, :meth:`until`) has passed."""
        return self.deadline is not None and _time.perf_counter() > self.deadline

    @contextmanager
    def until(self, deadline: float | None) -> Iterator[None]:
        """Stages run inside the block end by ``deadline`` (a ``time.perf_counter()``).

        A phase of the solve that must leave time for the next one (the search
        for a solution leaves some for the diagnosis). The solve's own deadline
        holds again after the block; a ``deadline`` of None or later than it
        changes nothing.
        """
        saved = self.deadline
        if deadline is not None and (saved is None or deadline < saved):
            self.deadline = deadline
        try:
            yield
        finally:
            self.deadline = saved

    def run(self, name: str, problem: StageProblem, w0: np.ndarray, schedule: dict | None,
            warm: tuple[np.ndarray, np.ndarray] | bool = False, solver: str | None = None,
            fallback: bool = True, max_iterations: int | None = None,
            relax: tuple[str, ...] = (), acceptable: bool = False) -> SolvedStage:
        """Solve one stage; fatrop failures are retried with IPOPT.

        Args:
            name: the stage's name in the statistics
            problem: the NLP
            w0: the initial guess
            schedule: the mode schedule (mode form), or None
            warm: True for a near-optimal guess, or its multipliers (lam_g, lam_x)
            solver: the solver, default ``options.solver``
            fallback: retry a fatrop failure with IPOPT now (False: leave it to the
                caller, :meth:`ipopt_retry`, after something cheaper has been tried)
            max_iterations: a smaller iteration limit than the options' for this
                solve (not for an IPOPT retry)
            relax: constraint groups left out of this solve (their rows free), to
                find which rule blocks a task; the stage's ``lbg`` and ``ubg`` are
                the relaxed ones
            acceptable: the stage continues a motion the solve found, and fatrop
                may stop at its acceptable tolerance
                (:data:`~liftsim.ocp.strategy.settings.FATROP_ACCEPTABLE_TOLERANCE`)
        """
        solver = solver or self.options.solver
        # A stage without a rule moves far from its start (the body outline's rows
        # left out broke in 6 of 22 such stages on the population benchmark): it
        # keeps them all.
        result = self._solve(name, problem, solver, w0, warm, schedule,
                             self.stage_bounds(problem, schedule, relax), max_iterations,
                             acceptable, leave_out=not relax)
        if fallback and result.ipopt_may_help and not self.out_of_time():
            result = self.ipopt_retry(result)
        return result

    def stage_bounds(self, problem: StageProblem, schedule: dict | None,
                     relax: tuple[str, ...] = ()) -> tuple[np.ndarray, ...]:
        """(lbx, ubx, lbg, ubg) of a stage, with the rows of the groups in ``relax`` free."""
        lbx, ubx = problem.variable_bounds(self.limits, self.q0, self.q1, self.use)
        lbg, ubg = problem.bounds(self.subject, schedule)
        if relax:
            slices = problem.group_slices()
            for group in relax:
                if group in slices:
                    lbg[slices[group]], ubg[slices[group]] = -np.inf, np.inf
        return lbx, ubx, lbg, ubg

    def ipopt_retry(self, failed: SolvedStage, max_iterations: int | None = None) -> SolvedStage:
        """A stage fatrop failed, solved again by IPOPT from the same start.

        Args:
            failed: the stage
            max_iterations: a smaller iteration limit than the options' for this solve
        """
        w0, warm = failed.start
        return self._solve(f"{failed.stats.name}-ipopt", failed.problem, "ipopt", w0, warm,
                           failed.schedule, (failed.lbx, failed.ubx, failed.lbg, failed.ubg),
                           max_iterations)

    def _solve(self, name: str, problem: StageProblem, solver_name: str, w0: np.ndarray,
               warm: tuple | bool, schedule: dict | None, bnds: tuple,
               max_iterations: int | None = None, acceptable: bool = False,
               leave_out: bool = True) -> SolvedStage:
        call = self.prepare(name, problem, solver_name, w0, warm, schedule, bnds,
                            max_iterations, acceptable, leave_out=leave_out)
        solver = call.nlpsol()
        start = _time.perf_counter()
        if solver_name == "fatrop":
            with FatropReport(name, self.progress, echo=self.options.verbose):
                sol = solver(**call.args)
        else:
            sol = solver(**call.args)
        elapsed = _time.perf_counter() - start
        return self.record(call, sol, solver.stats(), elapsed)

    def prepare(self, name: str, problem: StageProblem, solver_name: str, w0: np.ndarray,
                warm: tuple | bool, schedule: dict | None, bnds: tuple,
                max_iterations: int | None = None, acceptable: bool = False,
                build: bool = True, leave_out: bool = True) -> StageCall:
        """A stage's solver and arguments, built (or taken from the cache) and not yet run.

        Args:
            name: the stage's name in the statistics
            problem: the NLP
            solver_name: ``"fatrop"`` or ``"ipopt"``
            w0: the initial guess
            warm: as :meth:`run` takes it
            schedule: the mode schedule (mode form), or None
            bnds: (lbx, ubx, lbg, ubg)
            max_iterations: a smaller iteration limit than the options', or None
            acceptable: fatrop may stop at its acceptable tolerance
            build: build the solver now (False: whoever runs the stage builds it
                with :meth:`StageCall.nlpsol`, as a forked process does)
            leave_out: a warm stage leaves out the body-outline rows far from
                binding at its start (:mod:`~liftsim.ocp.strategy.far_rows`)
        """
        lbx, ubx, lbg, ubg = bnds
        x0 = np.clip(w0, lbx, ubx)
        rows = None
        if leave_out and warm is not False:
            rows = far_rows.far_rows(problem, x0, self.params, lbg, ubg)
            lbg, ubg = far_rows.left_out(lbg, ubg, rows)
        options = self.options
        if solver_name == "fatrop":
            max_iterations = self._within_deadline(problem, max_iterations)
        if max_iterations is not None and max_iterations < options.max_iterations:
            options = replace(options, max_iterations=max_iterations)
        left = None if self.deadline is None else max(self.deadline - _time.perf_counter(),
                                                      1e-3)
        callback = None
        if solver_name == "ipopt" and (self.progress is not None or left is not None):
            callback = IpoptReport(name, problem.nw, problem.ng, self.progress, self.deadline)
        multipliers = isinstance(warm, tuple) and solver_name == "ipopt"
        opts = solver_options(options, solver_name, warm=warm is not False,
                              callback=callback, time_limit=left, multipliers=multipliers,
                              acceptable=acceptable)
        pattern = bound_pattern(lbx, ubx, lbg, ubg) if solver_name == "fatrop" else b""
        args = {"x0": x0, "p": self.params, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        if multipliers:
            args["lam_g0"], args["lam_x0"] = warm
        call = StageCall(name, problem, solver_name, opts, pattern, args, schedule, bnds, w0,
                         warm, options.max_iterations, 0.0, callback=callback, left_out=rows,
                         acceptable=acceptable)
        if build:
            start = _time.perf_counter()
            if callback is None:
                call.nlpsol()
            else:
                call.solver = ca.nlpsol("lift", solver_name, problem.oracle(solver_name), opts)
            self._count_build(_time.perf_counter() - start)
        call.build, self._unclaimed_build = self._unclaimed_build, 0.0
        return call

    def record(self, call: StageCall, sol: dict, raw: dict, elapsed: float,
               counted: float | None = None, extra_build: float = 0.0) -> SolvedStage:
        """The solved stage of ``call``, its statistics recorded.

        When a row the stage left out (:mod:`~liftsim.ocp.strategy.far_rows`) is
        broken at its answer, the stage runs again from there with every row,
        here, so that every path that ends a stage (in process or forked) does so,
        and that run's stage is returned.

        Args:
            call: the stage as :meth:`prepare` made it
            sol: the solver's outputs (``x``, ``f``, ``lam_g``, ``lam_x``)
            raw: the solver's ``stats()``
            elapsed: the call's wall time [s]
            counted: the wall time the statistics count for it [s], when not all
                of ``elapsed`` (a stage that ran beside another); default ``elapsed``
            extra_build: set-up time [s] to count beside ``call.build`` (a forked
                process's own solver build and fork)
        """
        problem = call.problem
        lbx, ubx, lbg, ubg = call.bounds
        if call.solver_name == "fatrop":
            self._measured(problem, elapsed, iterations(raw))
        status, message = status_of(raw, call.max_iterations)
        w = np.array(sol["x"]).ravel()
        # The rows at the answer, once: for the rows left out and for every bound.
        g = (np.array(problem.constraint_function(w, self.params)).ravel()
             if status == "success" else None)
        broken = (far_rows.broken(g, lbg, ubg, call.left_out)
                  if g is not None and call.left_out is not None else np.zeros(0))
        if broken.size:
            message += f" (but {broken.size} rows left out are broken: solved again with them)"
        elif (g is not None
                and largest_violation(problem, w, self.params, lbx, ubx, lbg, ubg, g) > 1e-5):
            status, message = "solver_error", message + " (but constraints violated)"
        stats = StageStats(name=call.name, return_status=message, status=status,
                           iterations=iterations(raw),
                           solve_time_s=elapsed if counted is None else counted,
                           build_time_s=call.build + extra_build, objective=float(sol["f"]),
                           variables=problem.nw, constraints=problem.ng)
        self.stats.append(stats)
        self._report_end(stats)
        if broken.size:
            return self._solve(f"{call.name}-all-rows", problem, call.solver_name, w, True,
                               call.schedule, call.bounds, call.max_iterations,
                               call.acceptable, leave_out=False)
        return SolvedStage(problem, call.schedule, w, np.array(sol["lam_g"]).ravel(),
                           np.array(sol["lam_x"]).ravel(), lbx, ubx, lbg, ubg, stats,
                           solver=call.solver_name, start=(call.w0, call.warm),
                           flag=raw["fatrop"].get("return_flag") if "fatrop" in raw else None)

    def stopped(self, call: StageCall, reason: str, count: int, objective: float,
                counted: float) -> SolvedStage:
        """A stage stopped from outside before its solver ended (no answer of its own).

        Its answer is its start; its status ``solver_error``, with ``reason``.

        Args:
            call: the stage as :meth:`prepare` made it
            reason: why it was stopped
            count: iterations it had run
            objective: its objective at the last of them
            counted: the wall time the statistics count for it [s]
        """
        problem = call.problem
        lbx, ubx, lbg, ubg = call.bounds
        stats = StageStats(name=call.name, return_status=reason, status="solver_error",
                           iterations=count, solve_time_s=counted, build_time_s=call.build,
                           objective=objective, variables=problem.nw, constraints=problem.ng)
        self.stats.append(stats)
        self._report_end(stats)
        return SolvedStage(problem, call.schedule, call.args["x0"], np.zeros(problem.ng),
                           np.zeros(problem.nw), lbx, ubx, lbg, ubg, stats,
                           solver=call.solver_name, start=(call.w0, call.warm))

    def _report_end(self, stats: StageStats) -> None:
        if self.progress is not None:
            self.progress(f"stage {stats.name}: {stats.status} ({stats.return_status}) in "
                          f"{stats.iterations} iterations, {stats.solve_time_s:.2f} s, "
                          f"objective {stats.objective:.4f}")


def largest_violation(problem: StageProblem, w: np.ndarray, params: np.ndarray,
                      lbx: np.ndarray, ubx: np.ndarray, lbg: np.ndarray, ubg: np.ndarray,
                      g: np.ndarray | None = None) -> float:
    """The largest violation of the variable bounds and the rows' bounds at ``w``.

    ``g``: the rows' values at ``w``, when the caller has them already.
    """
    if g is None:
        g = np.array(problem.constraint_function(w, params)).ravel()
    return float(max(0.0, np.max(lbg - g), np.max(g - ubg), np.max(lbx - w), np.max(w - ubx)))


def violations(stage: SolvedStage, params: np.ndarray) -> dict[str, float]:
    """The largest violation of each constraint group, and of the bounds, at a stage's answer."""
    problem = stage.problem
    g = np.array(problem.constraint_function(stage.w, params)).ravel()
    v = np.maximum(stage.lbg - g, g - stage.ubg)
    out: dict[str, float] = {}
    for name, rows in problem.group_slices().items():
        out[name] = float(max(0.0, np.max(v[rows])))
    out["bounds"] = float(max(0.0, np.max(np.maximum(stage.lbx - stage.w, stage.w - stage.ubx))))
    return out
