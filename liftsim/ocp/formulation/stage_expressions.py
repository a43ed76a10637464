"""The SX expressions of one stage of the NLP, and its value and derivative functions.

A stage (:mod:`liftsim.ocp.formulation.problem`) is interval k: its state x_k (node k's
q, qd, qdd and the rules' states), its controls u_k (the interval's jerk and
the rules' controls), the exact transition to x_{k+1} (:mod:`liftsim.ocp.formulation.motion`),
its share of the objective (Simpson's rule over the node and the midpoint) and
its rows, from every rule of :data:`liftsim.ocp.formulation.rules.RULES` that applies. The
last node is a stage without jerk or transition.

:meth:`StageExpressions.functions` writes one stage out as the functions the
kernel library holds: its value, its Jacobian, the Hessian of its Lagrangian
(the whole block, and the Lagrangian's gradient beside it),
the gradient of that Lagrangian in the parameters and the rules' probes.
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca

from liftsim.body.dynamics import Dynamics
from liftsim.body.model import GRAVITY
from liftsim.body.strength import strength_expressions
from liftsim.ocp.formulation.motion import advance
from liftsim.ocp.formulation.parameters import unpack_params
from liftsim.ocp.formulation.rules import RULES, Group, StageView, Structure, Variable

NQ = 5
JERK_SCALE = 1000.0  # [rad/s^3], normalises the jerk terms
#: The interval the jerk-change term is stated for [s]: the paper lift's, 2.6 s / 50.
#: The term is SNAP_STEP^2 / h x sum (change of jerk)^2, i.e. SNAP_STEP^2 x the
#: integral of the squared rate of the jerk (the snap, the change over h), so a
#: finer or coarser grid of the same motion pays the same, and at this interval
#: it equals the per-interval form it replaced (h x sum (change)^2).
SNAP_STEP = 0.052
MINIMAX_EFFORT_WEIGHT = 1e-3
POINTS = ("grip", "ankle", "knee", "hip", "shoulder", "head")


class StageExpressions:
    """Builds the expressions of a stage (and of the last node) of one problem shape.

    Args:
        structure: the problem's shape
        dynamics: the parametric dynamics (the body's numbers are inputs)
        n_params: length of the parameter vector
    """

    def __init__(self, structure: Structure, dynamics: Dynamics, n_params: int) -> None:
        self.structure = structure
        self.dynamics = dynamics
        self.np = n_params
        self.m = structure.samples_between_nodes

    def kinetic(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: dict) -> dict:
        """Moments, strengths and the balance rows at one instant."""
        dyn, body = self.dynamics, par["body"]
        wrench = dyn.joint_wrenches(q, qd, qdd, par["load"], ca.DM.zeros(3), body)
        tau = ca.vertcat(*[ca.dot(ca.DM(dyn.axes[i + 1]), wrench[3:6, i]) for i in range(NQ)])
        s_f, s_e = strength_expressions(self.structure.strength_model, par["strength_flexion"],
                                        par["strength_extension"], q, qd)
        # Ground reaction on the feet (liftsim.analysis.balance): heel + margin <= CoP <=
        # toe - margin, multiplied through by the vertical load, in units of m g H.
        rot, pos = dyn.joint_placements(q, body)
        f = ca.mtimes(rot[:, 0:3], wrench[0:3, 0])
        n = ca.mtimes(rot[:, 0:3], wrench[3:6, 0])
        mass, com_x, heel, toe = dyn.feet(body)
        weight = mass * GRAVITY
        f_z = f[2] + weight
        n_y = n[1] + pos[2, 0] * f[0] - pos[0, 0] * f[2] - com_x * weight
        margin = par["stability_margin"]
        balance = ca.vertcat(-n_y - (heel + margin) * f_z,
                             (toe - margin) * f_z + n_y) / par["mgh"]
        return {"q": q, "qd": qd, "qdd": qdd, "tau": tau, "s_f": s_f, "s_e": s_e,
                "balance": balance}

    def points(self, q: ca.SX, body: ca.SX) -> dict:
        """The (x, z) of the points the rules use, by name [m]."""
        p = self.dynamics.positions(POINTS)(q, body)
        return {name: (p[0, i], p[2, i]) for i, name in enumerate(POINTS)}

    def stage(self, terminal: bool) -> dict:
        """Symbols, objective, transition and rows of one stage (or the last node)."""
        st = self.structure
        p = ca.SX.sym("p", self.np)
        par = unpack_params(p)
        h = par["step"]
        base = ca.SX.sym("x", 3 * NQ)
        q, qd, qdd = base[0:NQ], base[NQ:2 * NQ], base[2 * NQ:]
        jerk = None if terminal else ca.SX.sym("jerk", NQ)
        node = self.kinetic(q, qd, qdd, par)
        mid, samples = None, [{"q": q, "points": self.points(q, par["body"])}]
        # The motion inside the interval enters through symbols of its own (see
        # functions()): its value is linear in x and u.
        lifted: list[tuple[ca.SX, ca.SX]] = []
        if not terminal:
            mid_state = ca.SX.sym("mid", 3 * NQ)
            lifted.append((mid_state, ca.vertcat(*advance(q, qd, qdd, jerk, h / 2))))
            mid = self.kinetic(mid_state[0:NQ], mid_state[NQ:2 * NQ], mid_state[2 * NQ:], par)
            for j in range(1, self.m + 1):
                if 2 * j == self.m + 1:
                    qs = mid_state[0:NQ]
                else:
                    qs = ca.SX.sym(f"sample{j}", NQ)
                    lifted.append((qs, advance(q, qd, qdd, jerk, h * j / (self.m + 1))[0]))
                samples.append({"q": qs, "points": self.points(qs, par["body"])})
        cg = self.dynamics.com(q, par["load"], par["body"])[1][[0, 2]]
        s = StageView(st, par, h, terminal, node, mid, samples, cg, jerk)
        # The previous interval's jerk, carried as a state, so that its change is a
        # stage term (the jerk-change weight of the criterion).
        # Free at the first node (it starts equal to the first jerk): a jump of the
        # jerk at the start has no snap the grid could resolve, and on a finer grid
        # it would cost ever more (SNAP_STEP^2 / h).
        previous = s.declare(Variable("jerk_previous", NQ, kind="state"))
        if not terminal:
            s.variables[-1].next = jerk
        s.probes["_jerk_previous"] = previous
        groups: list[Group] = []
        for rule in RULES:
            if rule.applies(st):
                groups.extend(replace(g, rule=rule) for g in rule.groups(s))
        objective = self._objective(s, terminal)
        states = [v for v in s.variables if v.kind == "state"]

        controls = [v for v in s.variables if v.kind in ("control", "terminal")]
        x = ca.vertcat(base, *[v.symbol for v in states])
        u = ca.vertcat(*([jerk] if jerk is not None else []), *[v.symbol for v in controls])
        nxt = None
        if not terminal:
            nxt = ca.vertcat(*advance(q, qd, qdd, jerk, h), *[v.next for v in states])
        rows = ca.vertcat(*[g.expr for g in groups]) if groups else ca.SX(0, 1)
        weight = s.probes.pop("_weight")
        inner = (ca.vertcat(*[sym for sym, _ in lifted]) if lifted else ca.SX(0, 1),
                 ca.vertcat(*[value for _, value in lifted]) if lifted else ca.SX(0, 1))
        return {"p": p, "x": x, "u": u, "weight": weight, "objective": objective, "next": nxt,
                "rows": rows, "groups": groups, "states": states, "controls": controls,
                "probes": s.probes, "inner": inner}

    def _objective(self, s: StageView, terminal: bool) -> ca.SX:
        """The stage's share of the objective (the weight input scales the node term)."""
        crit = self.structure.criterion
        par = s.par
        h = s.h

        def integrand(k: dict) -> ca.SX:
            tau = k["tau"]
            if crit == "torque":
                return ca.sumsqr(tau) / par["mgh"] ** 2
            if crit == "power":
                return ca.sumsqr(tau * k["qd"]) / par["mgh"] ** 2
            return ca.sum1((ca.fmax(tau, 0) / k["s_f"]) ** 2 + (ca.fmin(tau, 0) / k["s_e"]) ** 2)

        weight = ca.SX.sym("weight")
        s.probes["_weight"] = weight  # handed to the stage as its own input
        node_term = h / 6 * weight * integrand(s.node)
        peak = s.probes.pop("_peak", None)
        if crit == "minimax":  # the peak, plus a little effort so that the motion is unique
            node_term = MINIMAX_EFFORT_WEIGHT * node_term
        if terminal:
            s.probes.pop("_jerk_previous")
            if crit == "minimax":
                return peak + node_term
            return node_term if crit not in ("jerk",) else ca.SX(0)
        mid_term = h / 6 * 4 * integrand(s.mid)
        if crit == "minimax":
            mid_term = MINIMAX_EFFORT_WEIGHT * mid_term
        jerk_term = h * ca.sumsqr(s.jerk) / JERK_SCALE**2
        box_term = ca.SX(0)
        if self.structure.box_path:
            # The box's path (Options.box_path_weight), by the midpoint rule: at
            # the node as well (Simpson) it cost twice the Hessian for the same
            # answer.
            mid = s.mid
            box_acc = self.dynamics.grip_acceleration(mid["q"], mid["qd"], mid["qdd"],
                                                      par["body"])[[0, 2]]
            box_term = par["box_path_weight"] * h * ca.sumsqr(box_acc) / GRAVITY**2
        change = (SNAP_STEP**2 / h * ca.sumsqr(s.jerk - s.probes.pop("_jerk_previous"))
                  / JERK_SCALE**2)
        if crit == "jerk":
            return jerk_term
        return (node_term + mid_term + par["jerk_weight"] * jerk_term
                + par["jerk_change_weight"] * change + box_term)



    @staticmethod
    def functions(name: str, d: dict) -> dict[str, ca.Function]:
        """The value, Jacobian, Lagrangian-Hessian and probe functions of one stage.

        The expressions see the motion inside the interval as symbols of their
        own (``d["inner"]``: symbols and their values, linear in the stage's
        variables z). Derivatives are taken in y = (z, inner) and mapped back by
        the constant T = dy/dz: J_z = J_y T and H_z = T' H_y T, exact because y
        is linear in z. In y the node's and the midpoint's dense Hessian blocks
        do not overlap, so differentiation needs fewer directions than in z,
        where both depend on the same states. On the paper lift's shape the
        stage Hessian fell from 53,100 to 32,500 instructions (fatrop's Hessian
        time from about 42 to 33 ms a solve) and a cold kernel build from 19 to
        9 s.
        """
        terminal = d["next"] is None
        z = ca.vertcat(d["x"], d["u"])
        inner, inner_value = d["inner"]
        y = ca.vertcat(z, inner)
        to_z = ca.jacobian(ca.vertcat(z, inner_value), z)  # T, a function of p only

        def in_z(expr: ca.SX) -> ca.SX:
            return ca.substitute(expr, inner, inner_value) if inner.numel() else expr

        def jacobian(expr: ca.SX) -> ca.SX:
            return in_z(ca.mtimes(ca.jacobian(expr, y), to_z))

        p, rows, obj, weight = d["p"], d["rows"], d["objective"], d["weight"]
        outs = [obj] + ([d["next"]] if not terminal else []) + [rows]
        names = ["objective"] + (["next"] if not terminal else []) + ["rows"]
        value = ca.Function(name, [z, p, weight], [in_z(e) for e in outs], ["z", "p", "weight"],
                            names, {"cse": True})
        sigma = ca.SX.sym("sigma")
        lam_rows = ca.SX.sym("lam_rows", rows.numel())
        lag = sigma * obj + ca.dot(lam_rows, rows)
        # Dense, as a gradient is: CasADi's fatrop interface copies the objective's
        # gradient as a dense vector (a sparse one lands in the wrong entries).
        jac_outs = [ca.densify(jacobian(obj).T), jacobian(rows)]
        lam_in = [sigma, lam_rows]
        if not terminal:
            lam_next = ca.SX.sym("lam_next", d["next"].numel())
            lag = lag + ca.dot(lam_next, d["next"])
            jac_outs.insert(1, jacobian(d["next"]))
            lam_in.insert(1, lam_next)
        # The values too: they are computed on the way, and fatrop asks for g
        # with every Jacobian (the strengths' exp, log and tanh dominate both).
        jac = ca.Function(name + "_jac", [z, p, weight], jac_outs + [in_z(e) for e in outs],
                          {"cse": True})
        # Shared subexpressions merged first (the RNEA's and the rules' kinematics
        # repeat): the Hessian's reverse sweep then visits each once, 7 % fewer
        # instructions on the paper lift's shape.
        hess_y, grad_y = ca.hessian(ca.cse(lag), y)
        hess = ca.Function(name + "_hess", [z, p, weight, *lam_in],
                           [in_z(ca.mtimes([to_z.T, hess_y, to_z])),
                            ca.densify(in_z(ca.mtimes(to_z.T, grad_y)))], {"cse": True})
        grad_p = ca.Function(name + "_grad_p", [z, p, weight, *lam_in],
                             [ca.gradient(in_z(lag), p)], {"cse": True})
        probes = ca.Function(name + "_probes", [z, p],
                             [in_z(ca.vertcat(*[ca.vec(v) for v in d["probes"].values()]))]
                             if d["probes"] else [ca.SX(0, 1)])
        return {"value": value, "jac": jac, "hess": hess, "grad_p": grad_p, "probes": probes}
