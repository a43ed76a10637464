"""The NLP over the mapped stage functions: the vectors, the graph and its exact derivatives.

Variables are ordered z_0, z_1, ..., z_N (z_k = (x_k, u_k)) and constraints
stage by stage: the gap-closing equalities x_{k+1} - F(z_k) = 0, then stage k's
own rows, which depend on z_k only (:class:`Layout`). The objective, the rows
and the exact derivatives map the stage functions over the N stages and place
their blocks in the NLP's sparse vectors and matrices, so the graph stays the
size of one stage whatever N.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from liftsim.ocp.backend.oracle import NlpDerivatives, Placement, place_blocks, place_sum


@dataclass(frozen=True)
class Layout:
    """Where each stage's blocks sit in the decision and constraint vectors.

    Args:
        nx: states per node
        nu: controls per stage
        nu_last: controls of the last node
        nc: rows per stage (after its gap rows)
        nc_last: rows of the last node
        n: number of stages (intervals)
    """

    nx: int
    nu: int
    nu_last: int
    nc: int
    nc_last: int
    n: int

    @property
    def nz(self) -> int:
        """Decision variables per stage."""
        return self.nx + self.nu

    @property
    def nw(self) -> int:
        """Length of the decision vector."""
        return self.n * self.nz + self.nx + self.nu_last

    @property
    def ng(self) -> int:
        """Length of the constraint vector."""
        return self.n * (self.nx + self.nc) + self.nc_last

    def z0(self, k: int) -> int:
        """First decision index of stage k."""
        return k * self.nz

    def g0(self, k: int) -> int:
        """First constraint index of stage k (its gap rows; the last node has none)."""
        return k * (self.nx + self.nc)


def _split(lay: Layout, w: ca.MX) -> tuple[ca.MX, ca.MX, ca.MX]:
    body = ca.reshape(w[: lay.n * lay.nz], lay.nz, lay.n)
    last = w[lay.n * lay.nz:]
    x_next = ca.horzcat(body[:lay.nx, 1:], last[:lay.nx])
    return body, last, x_next


def nlp_graph(kernel: dict, lay: Layout, n_params: int) -> tuple[dict, NlpDerivatives]:
    """The NLP and its exact derivatives as MX over the mapped stage functions.

    Args:
        kernel: ``{"stage": {part: f}, "last": {part: f}}``, the stage functions
            (compiled or SX) by :data:`liftsim.ocp.formulation.problem.KERNEL_PARTS` part
        lay: where each stage's blocks sit
        n_params: length of the parameter vector

    Returns:
        ``{"x", "p", "f", "g"}`` for nlpsol, and the exact derivatives.
    """
    n = lay.n
    k, kl = kernel["stage"], kernel["last"]
    w, p = ca.MX.sym("w", lay.nw), ca.MX.sym("p", n_params)
    body, last, x_next = _split(lay, w)
    weights = ca.DM([[1.0] + [2.0] * (n - 1)])
    pm = ca.repmat(p, 1, n)
    obj, nxt, rows = k["value"].map(n)(body, pm, weights)
    obj_last, rows_last = kl["value"](last, p, 1.0)
    f = ca.sum2(obj) + obj_last
    g = ca.vertcat(ca.vec(ca.vertcat(x_next - nxt, rows)), rows_last)
    # Exact derivatives from the mapped stage kernels, placed block by block.
    gf, jn, jr, _, nxt_j, rows_j = k["jac"].map(n)(body, pm, weights)
    gf_last, jr_last, _, rows_last_j = kl["jac"](last, p, 1.0)
    g_with_jac = ca.vertcat(ca.vec(ca.vertcat(x_next - nxt_j, rows_j)), rows_last_j)
    at_z = [(lay.z0(i), 0) for i in range(n)]
    grad_f = place_sum([Placement(gf, k["jac"].sparsity_out(0), at_z),
                        Placement(gf_last, kl["jac"].sparsity_out(0), [(lay.z0(n), 0)])],
                       (lay.nw, 1))
    # The gap rows g_k = x_{k+1} - next(z_k): an identity block at x_{k+1}.
    eye = ca.DM.eye(lay.nx)
    jac_g = place_sum([
        Placement(ca.repmat(eye, 1, n), eye.sparsity(),
                  [(lay.g0(i), lay.z0(i + 1)) for i in range(n)]),
        Placement(jn, k["jac"].sparsity_out(1), [(lay.g0(i), lay.z0(i)) for i in range(n)],
                  sign=-1.0),
        Placement(jr, k["jac"].sparsity_out(2),
                  [(lay.g0(i) + lay.nx, lay.z0(i)) for i in range(n)]),
        Placement(jr_last, kl["jac"].sparsity_out(1), [(lay.g0(n), lay.z0(n))]),
    ], (lay.ng, lay.nw))
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", lay.ng)
    lam_body = ca.reshape(lam_g[: n * (lay.nx + lay.nc)], lay.nx + lay.nc, n)
    # g = x_next - next: the gap multipliers enter the stage's Lagrangian negated.
    lam_stage = [body, pm, weights, ca.repmat(lam_f, 1, n), -lam_body[:lay.nx, :],
                 lam_body[lay.nx:, :]]
    lam_last = [last, p, 1.0, lam_f, lam_g[n * (lay.nx + lay.nc):]]
    (hz, gz), (hz_last, gz_last) = k["hess"].map(n)(*lam_stage), kl["hess"](*lam_last)
    grad_p = ca.sum2(k["grad_p"].map(n)(*lam_stage)) + kl["grad_p"](*lam_last)
    hess = place_sum([
        Placement(hz, k["hess"].sparsity_out(0), [(lay.z0(i), lay.z0(i)) for i in range(n)]),
        Placement(hz_last, kl["hess"].sparsity_out(0), [(lay.z0(n), lay.z0(n))]),
    ], (lay.nw, lay.nw))
    # The stages' Lagrangian gradients come with their Hessians (one reverse sweep),
    # so fatrop's Hessian call needs no Jacobian; the gap rows add lam at x_{k+1}.
    grad_lag = (place_sum([Placement(gz, k["hess"].sparsity_out(1), at_z),
                           Placement(gz_last, kl["hess"].sparsity_out(1), [(lay.z0(n), 0)])],
                          (lay.nw, 1))
                + place_blocks(lam_body[:lay.nx, :], ca.Sparsity.dense(lay.nx, 1),
                               [(lay.z0(i + 1), 0) for i in range(n)], (lay.nw, 1)))
    return ({"x": w, "p": p, "f": f, "g": g},
            NlpDerivatives(lam_f, lam_g, grad_f, jac_g, ca.triu(hess), grad_p,
                           grad_lag=grad_lag, hess_full=hess, g_with_jac=g_with_jac))
