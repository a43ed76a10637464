"""How a lift's optimal-control problem is solved: starts, stages, fallbacks.

Modules: :mod:`~liftsim.ocp.strategy.solve` (validation, and what follows
the search: :mod:`~liftsim.ocp.strategy.lift_time`, the lift-time ladder of an
infeasible lift, and :mod:`~liftsim.ocp.strategy.smoother`, more smoothing for
a lift that chatters), :mod:`~liftsim.ocp.strategy.search` (the order of the
starts, the time split), :mod:`~liftsim.ocp.strategy.warm` and
:mod:`~liftsim.ocp.strategy.cold` (the stages from a known motion and from a
minimum-jerk one), :mod:`~liftsim.ocp.strategy.diagnosis` (the rule that
blocks a task), :mod:`~liftsim.ocp.strategy.starts` (atlas starts, ranked),
:mod:`~liftsim.ocp.strategy.stages` (one solve's stages and fallbacks),
:mod:`~liftsim.ocp.strategy.settings` (solver options and return codes),
:mod:`~liftsim.ocp.strategy.iterations` (per-iteration progress),
:mod:`~liftsim.ocp.strategy.parallel_starts`,
:mod:`~liftsim.ocp.strategy.parallel_diagnosis` and
:mod:`~liftsim.ocp.strategy.forked` (first budgets and rule families in
forked processes, side by side),
:mod:`~liftsim.ocp.strategy.atlas` (solved lifts to start from,
``atlas.json``), :mod:`~liftsim.ocp.strategy.waypoints` (the way out from under
a table) and :mod:`~liftsim.ocp.strategy.assemble` (the Solution).

It builds on :mod:`liftsim.ocp.formulation` and reaches into
:mod:`liftsim.ocp.backend` for one thing only, the stop flag
(:mod:`~liftsim.ocp.backend.stop_flag`) that stops a fatrop solve running
in process, or moves it into a forked child.
"""
