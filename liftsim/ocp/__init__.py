"""The optimal-control problem: exact motion, constraint rules, the NLP and its solve.

Modules: :mod:`~liftsim.ocp.motion` (piecewise-constant jerk, exact between
nodes), :mod:`~liftsim.ocp.rules` (the paper's constraint classes as rule
objects), :mod:`~liftsim.ocp.parameters` (the task's and the body's numbers),
:mod:`~liftsim.ocp.stage_expressions` (one stage's expressions and functions),
:mod:`~liftsim.ocp.nlp_graph` (the NLP over the mapped stages),
:mod:`~liftsim.ocp.problem` (the built multiple-shooting NLP),
:mod:`~liftsim.ocp.kernels` and :mod:`~liftsim.ocp.kernel_store` (compiled and
stored stage functions), :mod:`~liftsim.ocp.settings` (solver options and
return codes), :mod:`~liftsim.ocp.iterations` (per-iteration progress),
:mod:`~liftsim.ocp.stages` (one solve's stages and fallbacks),
:mod:`~liftsim.ocp.sensitivity` (multipliers per constraint group),
:mod:`~liftsim.ocp.atlas` (solved lifts to start from),
:mod:`~liftsim.ocp.waypoints` (the way out from under a table),
:mod:`~liftsim.ocp.assemble` (the Solution) and :mod:`~liftsim.ocp.solve`
(validation and the order of the starts, the diagnosis).
:func:`liftsim.solve` is the entry point.
"""
