"""The diagnosis of a task no start solves: which rule blocks it, and by how much.

Families of rules are left out in turn, from the best ranked atlas start. The
first family whose absence lets the lift solve is the answer, unless the whole
task then solves from that motion; the solution keeps that motion, marked
infeasible, with the broken rule as its ``blocking`` rule. The families run
side by side where processes can be forked
(:mod:`liftsim.ocp.strategy.parallel_diagnosis`).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import closing
from dataclasses import replace

import numpy as np

from liftsim.body.dynamics import Dynamics
from liftsim.ocp.strategy import parallel_diagnosis, starts
from liftsim.ocp.strategy.stages import SolvedStage, StageRunner, violations
from liftsim.ocp.strategy.warm import StartMotion, structure_for, warm_stages

#: Families of rules that can make a task infeasible, each left out in turn to
#: find the one that blocks it (:func:`_diagnose`).
BLOCKING_FAMILIES: tuple[tuple[str, ...], ...] = (
    ("balance.stability",), ("kinetic.strength",), ("layout.box_table",),
    ("layout.box_knee",),
    ("layout.box_head", "layout.box_trunk", "layout.box_thigh", "layout.box_shin"),
    ("other.cg_behind", "other.cg_above"),
)
#: Single families tried before a failed solve gives up naming the blocking rule;
#: then balance and strength together (:data:`BALANCE_AND_STRENGTH`), then balance
#: and the body outline (:data:`JOINT_FAMILY`).
DIAGNOSIS_TRIES = 2
#: Balance and the body outline left out together: a box that must pass close in
#: front of the legs can need both (a 7.7 kg box from under a 1.28 m table in
#: 1.7 s solved without both and with either, never with both on).
JOINT_FAMILY = ("balance.stability", "layout.box_head", "layout.box_trunk",
                "layout.box_thigh", "layout.box_shin")
#: Balance and strength left out together: a heavy lift in 1.2 s (20 kg onto a
#: 1 m table, d088-short of the population benchmark) broke strength by 57 %
#: without balance and balance without strength, and solved in 0.1 s without both.
#: Tried before :data:`JOINT_FAMILY`: after it, the two benchmark lifts the
#: diagnosis had left with no rule (d088-short, d112-light) ran out of a 10 s
#: limit first. With time enough both now name one; at that limit the single
#: families before it can still leave it too little (docs/population.md,
#: session 17).
BALANCE_AND_STRENGTH = ("balance.stability", "kinetic.strength")
#: What a row's violation is measured in, by group.
UNITS = {"balance.stability": "moment about the foot's edge / (m g H)",
         "kinetic.strength": "moment / strength - 1",
         "layout.box_table": "m", "layout.box_knee": "m", "layout.box_head": "m",
         "layout.box_trunk": "m", "layout.box_thigh": "m", "layout.box_shin": "m",
         "other.cg_behind": "m", "other.cg_above": "m"}


def suspects(run: StageRunner, failed: SolvedStage) -> list[tuple[str, ...]]:
    """Families of rules that may block a task, in the order they are tried.

    Balance and strength first: a motion without them is still one a person
    could make with a step or more strength, so it says what to change (a T =
    1.5 s paper lift solves without the balance rule and also, through the
    table top, without the table rule). Then the others, the most violated at
    the failed answer first, up to :data:`DIAGNOSIS_TRIES` single families;
    then balance with strength, and balance with the body outline.
    """
    cons = run.options.constraints
    on = [family for family in BLOCKING_FAMILIES
          if any(getattr(cons, g.split(".", 1)[1]) for g in family)]
    worst = violations(failed, run.params)
    first = [f for f in on if f in BLOCKING_FAMILIES[:2]]
    rest = sorted((f for f in on if f not in first),
                  key=lambda family: -max(worst.get(g, 0.0) for g in family))
    joint = [BALANCE_AND_STRENGTH] if cons.stability and cons.strength else []
    if cons.stability and cons.box_thigh:
        joint.append(JOINT_FAMILY)
    return (first + rest)[:DIAGNOSIS_TRIES] + joint


def diagnose(run: StageRunner, dynamics: Dynamics, failed: SolvedStage,
              via: StartMotion | None = None) -> tuple[SolvedStage, dict | None]:
    """Which rule blocks a task no start could solve: the answer without it, marked infeasible.

    Each suspect family of rules (:func:`suspects`) is left out in
    turn, from the best ranked atlas start (else the motion through the way out from
    under the table, ``via``). The first that lets the lift solve is the
    answer: the returned stage holds that motion, with the task's full bounds,
    so the solution's violations (and ``blocking``) show which rule it breaks
    and by how much, unless the whole task then solves from that motion
    (:func:`_restored`). If none does, the failed stage is returned with a
    message that names the families tried (an ``unsolved`` entry in the
    statistics); as it was when the time ran out first. The second value is
    the start record of a restored solution, else None.
    """
    # The best ranked start, as the search's first: the nearest by distance failed
    # without balance on lifts that then solved from the ranked one (d116).
    problem = run.problem(dynamics, structure_for(run.options, run.task, run.subject, "modes"))
    best = starts.best_starts(run, dynamics, problem)
    if via is None and not best:
        return failed, None
    lift = best[0][0] if best else via
    with closing(parallel_diagnosis.family_stages(run, dynamics, lift,
                                                  suspects(run, failed))) as families:
        return _first_blocking(run, dynamics, failed, families)


def _first_blocking(run: StageRunner, dynamics: Dynamics, failed: SolvedStage,
                    families: Iterator[tuple[tuple[str, ...], SolvedStage | None]]
                    ) -> tuple[SolvedStage, dict | None]:
    """The first family whose stage solved, as :func:`diagnose` answers it."""
    tried = []
    for family, stage in families:
        if stage is None:  # out of time
            return failed, None
        tried.append(" and ".join(family))
        if not stage.success:
            continue
        lbg, ubg = stage.problem.bounds(run.subject, stage.schedule)
        full = replace(stage, lbg=lbg, ubg=ubg)
        broken = {g: v for g, v in violations(full, run.params).items() if g in family}
        rule = max(broken, key=broken.get)
        if broken[rule] <= 1e-6:
            # Solved with every rule met after all: a start the cascade lacked.
            return full, None
        restored = _restored(run, dynamics, stage)
        if restored is not None:
            return restored, {"from": f"the lift without {' and '.join(family)}",
                              "used": True}
        message = (f"infeasible: without {' and '.join(family)} the lift solves, and it "
                   f"then breaks {rule} by {broken[rule]:.3g} ({UNITS.get(rule, '-')}); "
                   "no motion found keeps every rule")
        stats = replace(stage.stats, name="diagnosis", status="infeasible",
                        return_status=message, iterations=0, solve_time_s=0.0,
                        build_time_s=0.0)
        run.stats.append(stats)
        return replace(full, stats=stats), None
    if not tried:
        return failed, None
    return run.give_up(failed, "no start solved the task, nor did it solve without "
                               + "; nor without ".join(tried) + ". The last stage ended: "
                               + failed.stats.return_status), None


def _restored(run: StageRunner, dynamics: Dynamics, relaxed: SolvedStage) -> SolvedStage | None:
    """The whole task solved warm from the answer of a stage that left rules out, or None.

    That answer often breaks the left-out rule only slightly (the paper lift from
    the coarse grid: balance by 0.003, where the atlas start solves it), and it is
    a nearer start than any the cascade had: a task is called infeasible only
    after the whole task failed from there too.
    """
    if run.out_of_time():
        return None
    nodes = relaxed.problem.unpack(relaxed.w)
    time = np.linspace(0.0, run.task.duration, relaxed.problem.n + 1)
    motion = StartMotion(time, nodes["q"], nodes["qd"], nodes["qdd"], nodes["jerk"])
    stage = warm_stages(run, dynamics, motion, name="restored", acceptable=True)
    return stage if stage.success else None
