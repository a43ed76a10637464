"""Compiling, storing and caching the NLP's CasADi functions.

The formulation reaches it through two modules only: the stage library,
:mod:`~liftsim.ocp.backend.stage_library` (a shape's stage kernels compiled into
one library, and their SX functions on disk), and the oracle,
:mod:`~liftsim.ocp.backend.oracle` (the NLP and its derivatives compiled for a
solver). Behind them: :mod:`~liftsim.ocp.backend.kernels` (C code generation
and compiled libraries, keyed and cached), :mod:`~liftsim.ocp.backend.toolchain`
(the C compiler, optimisation levels, the background -O1 build) and
:mod:`~liftsim.ocp.backend.cache` (what the cache folder holds). The strategy
holds one handle of its own, :mod:`~liftsim.ocp.backend.stop_flag`, which
the fatrop oracles' Jacobians read: through it a solve running in process is
stopped, or moved into a forked child.

It knows nothing of the lift: it imports neither :mod:`liftsim.ocp.formulation`
nor :mod:`liftsim.ocp.strategy`.
"""
