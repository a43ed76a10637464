"""An NLP compiled together with its exact derivatives, for any nlpsol plugin.

One of the two ways in which the formulation reaches the backend (the other is
:mod:`liftsim.ocp.backend.stage_library`).

``nlpsol`` asks its problem function (the oracle) for derived functions by name:
``nlp_grad_f``, ``nlp_jac_g``, ``nlp_hess_l``, ``nlp_grad`` and so on. A
``casadi.external`` oracle answers from its library when a function of that name
and signature is there, so the NLP's Jacobian and Hessian can be written by
hand from per-stage kernels (small SX functions mapped over the nodes) and
compiled once, instead of being derived by algorithmic differentiation of the MX
graph in every iteration. :func:`nlp_oracle` builds that library; the
signatures each plugin asks for (CasADi 3.8) are:

=========== ====================================== ======================================
function    IPOPT                                  fatrop
=========== ====================================== ======================================
nlp_grad_f  (x, p) -> (f, grad_f_x)                (x, p) -> (grad_f_x)
nlp_jac_g   (x, p) -> (g, jac_g_x)                 (x, p) -> (g, jac_g_x)
nlp_hess_l  (x, p, lam_f, lam_g) ->                (x, p, lam_f, lam_g) ->
            (triu_hess_gamma_x_x)                  (grad_gamma_x, hess_gamma_x_x), symmetric
nlp_grad    (x, p, lam_f, lam_g) -> (f, g, grad_gamma_x, grad_gamma_p), both
=========== ====================================== ======================================

plus ``nlp_f`` (x, p) -> (f) and ``nlp_g`` (x, p) -> (g). A plugin that asks for
a name with another signature fails loudly when the solver is created.

:func:`place_blocks` puts mapped per-node blocks into the NLP's sparse matrices
without a copy in the common case, which is what keeps the generated C small:
the whole oracle of the benchmark problem (RNEA at 101 nodes) is about 0.8 MB of C.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from liftsim.errors import InputError
from liftsim.ocp.backend import kernels
from liftsim.ocp.backend.stop_flag import stop_flag

#: Plugins whose signatures :func:`nlp_oracle` knows.
SOLVERS = ("ipopt", "fatrop")


@dataclass(frozen=True)
class NlpDerivatives:
    """Exact derivatives of an NLP, as MX expressions in its ``x`` and ``p``.

    Args:
        lam_f: symbol of the objective's multiplier (scalar)
        lam_g: symbol of the constraints' multipliers (ng x 1)
        grad_f: gradient of f with respect to x (nx x 1)
        jac_g: Jacobian of g with respect to x (ng x nx)
        hess_lag: upper triangle, diagonal included, of the Hessian of
            ``lam_f * f + lam_g' g`` with respect to x (nx x nx)
        grad_lag_p: gradient of the same Lagrangian with respect to p (np x 1);
            None derives it by AD, which needs the graph's functions to have
            derivatives (a compiled kernel has none)
        grad_lag: gradient of the Lagrangian with respect to x (nx x 1), when
            the graph has it cheaper than ``lam_f grad_f + jac_g' lam_g`` (None:
            that product)
        hess_full: the whole symmetric Hessian, when the graph has it (None:
            mirrored from ``hess_lag``); fatrop reads the whole matrix
        g_with_jac: g, computed by the calls that compute ``jac_g`` (None: g),
            for the solvers' calls that want both
    """

    lam_f: ca.MX
    lam_g: ca.MX
    grad_f: ca.MX
    jac_g: ca.MX
    hess_lag: ca.MX
    grad_lag_p: ca.MX | None = None
    grad_lag: ca.MX | None = None
    hess_full: ca.MX | None = None
    g_with_jac: ca.MX | None = None


@dataclass(frozen=True)
class Placement:
    """The blocks of a mapped output and where each goes in a larger matrix.

    Args:
        blocks: the n blocks side by side (pattern ``block`` each), e.g.
            ``jac.map(n)(...)[0]``; a DM for constant blocks
        block: the pattern of one block (the kernel's ``sparsity_out``)
        offsets: (row, column) of each block's top left corner in the result
        sign: +1 or -1, the blocks' sign in the sum
    """

    blocks: ca.MX | ca.DM
    block: ca.Sparsity
    offsets: Sequence[tuple[int, int]]
    sign: float = 1.0


def place_blocks(blocks: ca.MX, block: ca.Sparsity, offsets: Sequence[tuple[int, int]],
                 shape: tuple[int, int]) -> ca.MX:
    """A sparse matrix holding the blocks of a mapped output at given offsets.

    Args:
        blocks: a mapped function's output, the n blocks side by side (pattern
            ``block`` each), e.g. ``jac.map(n)(...)[0]``
        block: the pattern of one block (the kernel's ``sparsity_out``)
        offsets: (row, column) of each block's top left corner in the result
        shape: (rows, columns) of the result

    Returns:
        The shape[0] x shape[1] MX matrix. When the blocks' columns follow one
        another, as the stages of a stage-ordered NLP do, the nonzeros are
        already in order and the result is a mere reinterpretation.
    """
    return place_sum([Placement(blocks, block, offsets)], shape)


def place_sum(placements: Sequence[Placement], shape: tuple[int, int]) -> ca.MX:
    """The sum of several placements that share no entry, in one gather.

    Adding placed matrices of different patterns costs CasADi a projection of
    each onto the union per addition: the NLP's constraint Jacobian (the gap
    rows' identity, the dynamics' and the rules' blocks) took three, about
    0.6 ms a call on the paper lift's shape against 0.2 ms for its kernels.
    Here all nonzeros are concatenated and put in column order at once.

    Args:
        placements: the terms; their entries must not overlap
        shape: (rows, columns) of the result
    """
    rows, cols, values = [], [], []
    for pl in placements:
        n = len(pl.offsets)
        expected = ca.repmat(ca.DM(pl.block, 1), 1, n).sparsity()
        if pl.blocks.sparsity() != expected:
            raise InputError("blocks", f"{pl.blocks.size1()}x{pl.blocks.size2()}, "
                             f"nnz {pl.blocks.nnz()}",
                             f"{n} blocks of the given {pl.block.size1()}x{pl.block.size2()} "
                             "pattern side by side")
        ri, ci = (np.asarray(v, dtype=np.int64) for v in pl.block.get_triplet())
        off = np.asarray(pl.offsets, dtype=np.int64).reshape(n, 2)
        rows.append((off[:, :1] + ri[None, :]).ravel())
        cols.append((off[:, 1:] + ci[None, :]).ravel())
        nz = ca.sparsity_cast(pl.blocks, ca.Sparsity.dense(pl.blocks.nnz(), 1))
        values.append(nz if pl.sign > 0 else -nz)
    r, c = np.concatenate(rows), np.concatenate(cols)
    if r.size and (r.min() < 0 or c.min() < 0 or r.max() >= shape[0] or c.max() >= shape[1]):
        raise InputError("offsets", "a block outside the matrix",
                         f"blocks within {shape[0]} x {shape[1]}")
    order = np.lexsort((r, c))  # the result's nonzeros: column by column
    if ((np.diff(r[order]) == 0) & (np.diff(c[order]) == 0)).any():
        raise InputError("offsets", "overlapping blocks",
                         "blocks that share no entry (add two placements instead)")
    target = ca.Sparsity.triplet(shape[0], shape[1], r[order].tolist(), c[order].tolist())
    stacked = ca.vertcat(*[ca.MX(v) if isinstance(v, ca.DM) else v for v in values])
    if not np.array_equal(order, np.arange(order.size)):
        stacked = stacked[order.tolist()]
    return ca.sparsity_cast(stacked, target)


def nlp_oracle(nlp: dict, derivatives: NlpDerivatives, solver: str = "ipopt", *,
               name: str = "nlp", cache_dir: Path | None = None,
               fingerprint: str | None = None,
               link: Sequence[kernels.Library] = ()) -> ca.Function:
    """The NLP and the derivatives ``solver`` asks for, compiled into one library.

    Args:
        nlp: ``{"x": MX, "p": MX, "f": MX, "g": MX}`` as for ``casadi.nlpsol``
            (``p`` may be absent); built from SX kernels, not compiled ones
        derivatives: the exact derivatives, built from the same kernels
        solver: the nlpsol plugin, one of :data:`SOLVERS`
        name: the oracle's name (also the library's)
        cache_dir: see :func:`liftsim.ocp.backend.kernels.compiled`
        fingerprint: see :func:`liftsim.ocp.backend.kernels.compiled` (the solver is
            added to it)
        link: compiled kernel libraries the NLP's graph calls into (see
            :func:`liftsim.ocp.backend.kernels.compiled`: over kernels still at -O0,
            the staged build's first level, the oracle is built at -O0 too and
            its -O1 build over their -O1 libraries is queued for the background)

    Returns:
        A function ``(x, p) -> (f, g)`` to pass to ``casadi.nlpsol`` in place of
        the dict. Without a compiler it is the NLP expanded to SX where possible,
        so nlpsol differentiates it as it would the SX NLP, and ``derivatives``
        are not used.
    """
    if solver not in SOLVERS:
        raise InputError("solver", solver, " or ".join(SOLVERS))
    x, f, g = nlp["x"], nlp["f"], nlp["g"]
    p = nlp.get("p", ca.MX.sym("p", 0))
    d = derivatives
    io = (["x", "p"], ["x", "p", "lam_f", "lam_g"])
    oracle = ca.Function(name, [x, p], [f, g], io[0], ["f", "g"])
    if kernels.compilation_disabled() or kernels.find_compiler() is None:
        return _expanded(oracle)
    lam = [x, p, d.lam_f, d.lam_g]
    jac_g = d.jac_g
    # fatrop's Jacobian reads the process's stop flag, so that a solve in this
    # process can be stopped (IPOPT takes an iteration callback instead).
    stop = stop_flag(cache_dir) if solver == "fatrop" else None
    if stop is not None:
        jac_g = jac_g * stop.scale(x[0])
        link = (*link, stop.library)
    grad_lag = (d.lam_f * d.grad_f + ca.mtimes(d.jac_g.T, d.lam_g) if d.grad_lag is None
                else d.grad_lag)
    grad_lag_p = (ca.gradient(d.lam_f * f + ca.dot(d.lam_g, g), p) if d.grad_lag_p is None
                  else d.grad_lag_p)
    common = [
        ca.Function("nlp_f", [x, p], [f], io[0], ["f"]),
        ca.Function("nlp_g", [x, p], [g], io[0], ["g"]),
        ca.Function("nlp_jac_g", [x, p], [g if d.g_with_jac is None else d.g_with_jac, jac_g],
                    io[0], ["g", "jac_g_x"]),
        ca.Function("nlp_grad", lam, [f, g, grad_lag, grad_lag_p], io[1],
                    ["f", "g", "grad_gamma_x", "grad_gamma_p"]),
    ]
    upper = ca.triu(d.hess_lag)  # IPOPT insists on a triangle; a full input loses nothing
    if solver == "ipopt":
        own = [
            ca.Function("nlp_grad_f", [x, p], [f, d.grad_f], io[0], ["f", "grad_f_x"]),
            ca.Function("nlp_hess_l", lam, [upper], io[1], ["triu_hess_gamma_x_x"]),
        ]
    else:
        full = (upper + upper.T - ca.diag(ca.diag(upper)) if d.hess_full is None
                else d.hess_full)
        own = [
            ca.Function("nlp_grad_f", [x, p], [d.grad_f], io[0], ["grad_f_x"]),
            ca.Function("nlp_hess_l", lam, [grad_lag, full], io[1],
                        ["grad_gamma_x", "hess_gamma_x_x"]),
        ]
    tagged = None if fingerprint is None else f"{solver}:{fingerprint}"
    result = kernels.compiled(oracle, derivatives=False, cache_dir=cache_dir,
                              companions=common + own, fingerprint=tagged, link=link)
    return result if kernels.is_compiled(result) else _expanded(oracle)


def is_compiled(oracle: ca.Function) -> bool:
    """Whether ``oracle`` answers from a compiled library (else CasADi's virtual machine)."""
    return kernels.is_compiled(oracle)


def _expanded(oracle: ca.Function) -> ca.Function:
    try:
        return oracle.expand()
    except RuntimeError:  # a node SX cannot hold (a compiled kernel, say): keep MX
        return oracle
