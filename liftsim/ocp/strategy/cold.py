"""Cold stages: the task solved from a minimum-jerk motion between its end postures.

``smooth`` keeps the box in front of the knee everywhere and leaves the table
rule out; ``full`` then holds the if-then rules as exact disjunctions, from the
smooth answer (or from the minimum-jerk motion when ``smooth`` cannot hold or
fails).
"""

from __future__ import annotations

from liftsim.body.dynamics import Dynamics
from liftsim.body.model import POINT_INDEX
from liftsim.ocp.formulation import schedule as sched
from liftsim.ocp.formulation.motion import minimum_jerk
from liftsim.ocp.formulation.preflight import points_at_rest
from liftsim.ocp.strategy.stages import SolvedStage, StageRunner
from liftsim.ocp.strategy.warm import structure_for


def _box_in_front_of_knees(run: StageRunner, dynamics: Dynamics) -> bool:
    """Whether both end postures have the box's back face in front of the knee (less tolerance)."""
    half = run.task.box_width / 2
    for q in (run.q0, run.q1):
        x = points_at_rest(dynamics, q)[0]
        knee, grip = x[POINT_INDEX["knee"]], x[POINT_INDEX["grip"]]
        if grip - half < knee + run.task.tolerance:
            return False
    return True


def cold_iteration_budget(intervals: int) -> int:
    """Iterations a cold stage gets when other starts come next.

    Converging cold full stages took 54-290 iterations (N = 16-100: the paper's
    lifts, the sweep grids); the ones that took more sat in fatrop's restoration
    phase for up to 1000 (17-30 s), failed or ended in a poor local optimum
    (effort 0.87 where its neighbours had 0.53-0.66), while a solved
    neighbour's start then converged in 28-41 iterations (once 237).
    """
    return max(300, 4 * intervals)


def cold_stages(run: StageRunner, dynamics: Dynamics, fallback: bool = True) -> SolvedStage:
    """``smooth`` (box in front of the knee, no table rule) then ``full`` (disjunctions).

    ``full`` starts from the minimum-jerk motion instead when ``smooth`` cannot
    hold next to an end posture (box behind the knee) or fails. ``fallback``:
    whether a ``full`` that fatrop fails is retried with IPOPT at once; without
    it, both stages get only :func:`cold_iteration_budget` iterations, since
    other starts come next.
    """
    o, t, s = run.options, run.task, run.subject
    cap = None if fallback else cold_iteration_budget(o.intervals)
    _, q, qd, qdd, jerk = minimum_jerk(run.q0, run.q1, t.duration, o.intervals)
    cons = o.constraints
    if not (o.continuation and cons.continuation_needed) or (
            cons.box_knee and not _box_in_front_of_knees(run, dynamics)):
        # The smooth stage's "box in front of the knee" cannot hold next to an end
        # posture with the box behind the knee (a deep squat): the full rules directly.
        problem = run.problem(dynamics, structure_for(o, t, s, "disjunction"))
        return run.run("full", problem, problem.pack(q, qd, qdd, jerk, run.params), None,
                       fallback=fallback, max_iterations=cap)
    modes = run.problem(dynamics, structure_for(o, t, s, "modes"))
    smooth = run.run("smooth", modes, modes.pack(q, qd, qdd, jerk, run.params),
                     sched.in_front_of_knee(modes) if cons.box_knee else {},
                     fallback=fallback, max_iterations=cap)
    if run.out_of_time():
        return smooth if not smooth.success else run.stop(
            smooth, "time limit reached after the smooth stage: the table and knee rules "
            "are not solved yet")
    full = run.problem(dynamics, structure_for(o, t, s, "disjunction"))
    if not smooth.success:
        return run.run("full", full, full.pack(q, qd, qdd, jerk, run.params), None,
                       fallback=fallback, max_iterations=cap)
    m = modes.unpack(smooth.w)
    return run.run("full", full, full.pack(m["q"], m["qd"], m["qdd"], m["jerk"], run.params),
                   None, fallback=fallback, max_iterations=cap)
