"""The lift's optimal-control problem as a stage-ordered multiple-shooting NLP.

Stage k = 0..N-1 holds z_k = (x_k, u_k): the state at node k, (q, qd, qdd)
and the rules' states (CG accumulators), and the controls of interval k, the
jerk (constant on the interval, so the transition is exact, :mod:`liftsim.ocp.motion`)
and the rules' controls (separating lines, convex weights). The last node holds
z_N = (x_N, u_N). Variables are ordered z_0, z_1, ..., z_N and constraints
stage by stage: the gap-closing equalities x_{k+1} - F(z_k) = 0, then stage k's
own rows, which depend on z_k only. That is the structure fatrop exploits
(``structure_detection="auto"``); IPOPT solves the same NLP.

Objective: the integral of sum_j (M_j / S_j)^2 by Simpson's rule on every
interval (node and midpoint of the exact motion), ``S_j`` the flexion or
extension strength as the moment's sign says (``max(M, 0)^2 / S_f^2 +
min(M, 0)^2 / S_e^2``, continuously differentiable), or another criterion,
plus a weight on the squared jerk (``Options.jerk_weight``).

Every stage is one small SX function ``stage(x, u, p, weight)``, with its
Jacobian and the Hessian of its Lagrangian written out as SX functions too.
They are compiled once per shape, whatever N, into a kernel library
(:func:`liftsim.ocp.kernels.library`); the NLP maps them over the stages and
places the blocks in its sparse matrices, and
:func:`liftsim.ocp.oracle.nlp_oracle` compiles that placement, linked against
the kernels, into one cached library per N and solver (CasADi's virtual machine
evaluates the SX kernels where no compiler exists). The problem is parametric
in the task (interval length, load, box, table, strengths) and in the body's
numbers (segment lengths, masses, inertias: :mod:`liftsim.body.numbers`), so
one built solver serves every task and every subject of the same shape.
"""

from __future__ import annotations

import functools
import hashlib
import time as _time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from liftsim.body.dynamics import Dynamics
from liftsim.body.model import GRAVITY
from liftsim.body.strength import strength_expressions
from liftsim.ocp import kernel_store, kernels
from liftsim.ocp.motion import advance
from liftsim.ocp.oracle import NlpDerivatives, nlp_oracle, place_blocks
from liftsim.ocp.rules import INF, RULES, Group, Stage, Structure, Variable

#: Parameter vector layout (name, size) of the task; the body's numbers
#: (``Dynamics.numbers.values``) follow as ``body``. ``step`` is the interval
#: length, the lift time over N [s]: a parameter, so the stage kernels do not depend on N.
PARAMS = (
    ("step", 1), ("load", 1), ("box_width", 1), ("box_height", 1),
    ("table_edge", 1), ("table_top", 1), ("table_underside", 1), ("tolerance", 1),
    ("strength_flexion", 5), ("strength_extension", 5), ("cg_margin", 1), ("mgh", 1),
    ("stability_margin", 1), ("cg_start_x", 1), ("cg_end_z", 1), ("height", 1),
    ("head_axis", 1), ("jerk_weight", 1), ("jerk_change_weight", 1),
)
NQ = 5
JERK_SCALE = 1000.0  # [rad/s^3], normalises the jerk terms
MINIMAX_EFFORT_WEIGHT = 1e-3
POINTS = ("grip", "ankle", "knee", "hip", "shoulder", "head")
#: The functions of each stage kernel and their name suffixes (``stage_jac`` and so on).
KERNEL_PARTS = (("value", ""), ("jac", "_jac"), ("hess", "_hess"), ("grad_p", "_grad_p"),
                ("probes", "_probes"))


#: Length of the task's part of the parameter vector.
TASK_PARAMS = sum(size for _, size in PARAMS)


def unpack_params(p: ca.SX | np.ndarray) -> dict:
    """The parameter vector split by name, the body's numbers last as ``body``."""
    out, offset = {}, 0
    for name, size in PARAMS:
        out[name] = p[offset:offset + size]
        offset += size
    out["body"] = p[offset:]
    return out


def parameter_vector(values: dict) -> np.ndarray:
    """The parameter vector of values by name (:data:`PARAMS`, then ``body``)."""
    return np.concatenate([np.atleast_1d(np.asarray(values[name], float))
                           for name in (*(n for n, _ in PARAMS), "body")])


@dataclass(frozen=True)
class _Layout:
    """Where each stage's blocks sit in the decision and constraint vectors."""

    nx: int
    nu: int
    nu_last: int
    nc: int
    nc_last: int
    n: int

    @property
    def nz(self) -> int:
        return self.nx + self.nu

    @property
    def nw(self) -> int:
        return self.n * self.nz + self.nx + self.nu_last

    @property
    def ng(self) -> int:
        return self.n * (self.nx + self.nc) + self.nc_last

    def z0(self, k: int) -> int:
        """First decision index of stage k."""
        return k * self.nz

    def g0(self, k: int) -> int:
        """First constraint index of stage k (its gap rows; the last node has none)."""
        return k * (self.nx + self.nc)


class StageProblem:
    """A built, parametric, stage-ordered NLP of one :class:`Structure`.

    Attributes:
        structure: the shape of the problem
        groups: the stage's constraint groups, in row order, and the last node's
        variables: the rules' stage variables (stage, terminal)
        build_time: seconds spent building the NLP [s]
    """

    def __init__(self, dynamics: Dynamics, structure: Structure) -> None:
        start = _time.perf_counter()
        self.structure = structure
        self.dynamics = dynamics.parametric
        self.n = structure.intervals
        self.m = structure.samples_between_nodes
        self.np = TASK_PARAMS + self.dynamics.numbers.size
        self._kernels()
        self._nlp()
        self.build_time = _time.perf_counter() - start

    # -- one stage --------------------------------------------------------------------
    def _kinetic(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: dict) -> dict:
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

    def _points(self, q: ca.SX, body: ca.SX) -> dict:
        p = self.dynamics.positions(POINTS)(q, body)
        return {name: (p[0, i], p[2, i]) for i, name in enumerate(POINTS)}

    def _stage(self, terminal: bool) -> dict:
        """Symbols, objective, transition and rows of one stage (or the last node)."""
        st = self.structure
        p = ca.SX.sym("p", self.np)
        par = unpack_params(p)
        h = par["step"]
        base = ca.SX.sym("x", 3 * NQ)
        q, qd, qdd = base[0:NQ], base[NQ:2 * NQ], base[2 * NQ:]
        jerk = None if terminal else ca.SX.sym("jerk", NQ)
        node = self._kinetic(q, qd, qdd, par)
        mid, samples = None, [{"q": q, "points": self._points(q, par["body"])}]
        if not terminal:
            mid = self._kinetic(*advance(q, qd, qdd, jerk, h / 2), par)
            for j in range(1, self.m + 1):
                qs = advance(q, qd, qdd, jerk, h * j / (self.m + 1))[0]
                samples.append({"q": qs, "points": self._points(qs, par["body"])})
        cg = self.dynamics.com(q, par["load"], par["body"])[1][[0, 2]]
        s = Stage(st, par, h, terminal, node, mid, samples, cg, jerk)
        # The previous interval's jerk, carried as a state, so that its change is a
        # stage term (the jerk-change weight of the criterion).
        previous = s.declare(Variable("jerk_previous", NQ, kind="state", start=0.0))
        if not terminal:
            s.variables[-1].next = jerk
        s.probes["_jerk_previous"] = previous
        groups: list[Group] = []
        for rule in RULES:
            if rule.applies(st):
                groups.extend(rule.groups(s))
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
        return {"p": p, "x": x, "u": u, "weight": weight, "objective": objective, "next": nxt,
                "rows": rows, "groups": groups, "states": states, "controls": controls,
                "probes": s.probes}

    def _objective(self, s: Stage, terminal: bool) -> ca.SX:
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
        change = h * ca.sumsqr(s.jerk - s.probes.pop("_jerk_previous")) / JERK_SCALE**2
        if crit == "jerk":
            return jerk_term
        return (node_term + mid_term + par["jerk_weight"] * jerk_term
                + par["jerk_change_weight"] * change)

    def _kernels(self) -> None:
        """The stage and last-node functions and their exact derivatives.

        The rows' metadata (groups, rule variables, probe names) comes from the
        stage expressions, which are cheap. The functions, whose construction is
        most of a build, depend on the shape without N (:attr:`Structure.stage_shape`):
        they are compiled once per shape into a kernel library that the NLP
        oracles of every N and solver link against, and come as SX from
        :mod:`liftsim.ocp.kernel_store` (or are built) only when that library
        is missing or compiling is off.
        """
        self.key = kernel_store.problem_key(self.dynamics.numbers.template,
                                            self.structure.stage_shape)
        # The key in the names keeps the C symbols of two shapes apart in one process.
        self._names = {key: f"k{self.key[:12]}_{key}" for key in ("stage", "last")}
        self._stages = {key: self._stage(key == "last") for key in ("stage", "last")}
        self._sx: dict[str, dict[str, ca.Function]] | None = None
        self.library = kernels.library("kernels", self.kernel_names, lambda: [
            f for key in ("stage", "last") for f in self._sx_functions()[key].values()],
            fingerprint=self.key)
        funcs = (self._sx_functions() if self.library is None
                 else self._grouped(self.library.functions))
        self.kernel = {}
        for key, d in self._stages.items():
            self.kernel[key] = {**funcs[key],
                                "probe_names": list(d["probes"]),
                                "probe_sizes": [int(ca.vec(v).numel())
                                                for v in d["probes"].values()],
                                "groups": d["groups"], "states": d["states"],
                                "controls": d["controls"], "nx": d["x"].numel(),
                                "nu": d["u"].numel(), "nc": d["rows"].numel()}
        k, last = self.kernel["stage"], self.kernel["last"]
        if k["nx"] != last["nx"]:
            raise AssertionError("stage and last node disagree on the state")
        self.layout = _Layout(k["nx"], k["nu"], last["nu"], k["nc"], last["nc"], self.n)
        self.groups = tuple(k["groups"])
        self.last_groups = tuple(last["groups"])

    def _parts(self) -> list[tuple[str, str, str]]:
        """(stage or last, part, function name) of every stage function, in library order."""
        return [(key, part, self._names[key] + suffix) for key in ("stage", "last")
                for part, suffix in KERNEL_PARTS]

    @property
    def kernel_names(self) -> tuple[str, ...]:
        """The stage functions' names, stage then last node, in :data:`KERNEL_PARTS` order."""
        return tuple(name for *_, name in self._parts())

    def _grouped(self, by_name: dict[str, ca.Function]) -> dict[str, dict[str, ca.Function]]:
        """Functions by name (a library's, the store's) as ``{stage or last: {part: f}}``."""
        out: dict[str, dict[str, ca.Function]] = {"stage": {}, "last": {}}
        for key, part, name in self._parts():
            out[key][part] = by_name[name]
        return out

    def _sx_functions(self) -> dict[str, dict[str, ca.Function]]:
        """The stage kernels as SX functions: stored, else built (and stored)."""
        if self._sx is None:
            stored = kernel_store.load(self.key, self.kernel_names)
            if stored is None:
                self._sx = {key: self._functions(self._names[key], self._stages[key])
                            for key in ("stage", "last")}
                kernel_store.save(self.key, {name: self._sx[key][part]
                                             for key, part, name in self._parts()})
            else:
                self._sx = self._grouped(stored)
        return self._sx

    @staticmethod
    def _functions(name: str, d: dict) -> dict[str, ca.Function]:
        """The value, Jacobian, Lagrangian-Hessian and probe functions of one stage."""
        terminal = d["next"] is None
        z = ca.vertcat(d["x"], d["u"])
        p, rows, obj, weight = d["p"], d["rows"], d["objective"], d["weight"]
        outs = [obj] + ([d["next"]] if not terminal else []) + [rows]
        names = ["objective"] + (["next"] if not terminal else []) + ["rows"]
        value = ca.Function(name, [z, p, weight], outs, ["z", "p", "weight"], names,
                            {"cse": True})
        sigma = ca.SX.sym("sigma")
        lam_rows = ca.SX.sym("lam_rows", rows.numel())
        lag = sigma * obj + ca.dot(lam_rows, rows)
        jac_outs = [ca.gradient(obj, z), ca.jacobian(rows, z)]
        lam_in = [sigma, lam_rows]
        if not terminal:
            lam_next = ca.SX.sym("lam_next", d["next"].numel())
            lag = lag + ca.dot(lam_next, d["next"])
            jac_outs.insert(1, ca.jacobian(d["next"], z))
            lam_in.insert(1, lam_next)
        jac = ca.Function(name + "_jac", [z, p, weight], jac_outs, {"cse": True})
        hess = ca.Function(name + "_hess", [z, p, weight, *lam_in],
                           [ca.triu(ca.hessian(lag, z)[0])], {"cse": True})
        grad_p = ca.Function(name + "_grad_p", [z, p, weight, *lam_in], [ca.gradient(lag, p)],
                             {"cse": True})
        probes = ca.Function(name + "_probes", [z, p],
                             [ca.vertcat(*[ca.vec(v) for v in d["probes"].values()])]
                             if d["probes"] else [ca.SX(0, 1)])
        return {"value": value, "jac": jac, "hess": hess, "grad_p": grad_p, "probes": probes}

    # -- the NLP ----------------------------------------------------------------------
    def _split(self, w: ca.MX) -> tuple[ca.MX, ca.MX, ca.MX]:
        lay = self.layout
        body = ca.reshape(w[: lay.n * lay.nz], lay.nz, lay.n)
        last = w[lay.n * lay.nz:]
        x_next = ca.horzcat(body[:lay.nx, 1:], last[:lay.nx])
        return body, last, x_next

    def _nlp(self) -> None:
        lay, n = self.layout, self.n
        self._expressions, self._derivatives = self._graph(self.kernel)
        w, p, g, f = (self._expressions[key] for key in ("x", "p", "g", "f"))
        self.nw, self.ng = lay.nw, lay.ng
        self.constraint_function = ca.Function("lift_g", [w, p], [g])
        self.objective_function = ca.Function("lift_f", [w, p], [f])
        self.equality = ([True] * lay.nx + [False] * lay.nc) * n + [False] * lay.nc_last
        self._solvers: dict = {}

    def _graph(self, kernel: dict) -> tuple[dict, NlpDerivatives]:
        """The NLP and its exact derivatives as MX over the mapped stage functions."""
        lay, n = self.layout, self.n
        k, kl = kernel["stage"], kernel["last"]
        w, p = ca.MX.sym("w", lay.nw), ca.MX.sym("p", self.np)
        body, last, x_next = self._split(w)
        weights = ca.DM([[1.0] + [2.0] * (n - 1)])
        pm = ca.repmat(p, 1, n)
        obj, nxt, rows = k["value"].map(n)(body, pm, weights)
        obj_last, rows_last = kl["value"](last, p, 1.0)
        f = ca.sum2(obj) + obj_last
        g = ca.vertcat(ca.vec(ca.vertcat(x_next - nxt, rows)), rows_last)
        # Exact derivatives from the mapped stage kernels, placed block by block.
        gf, jn, jr = k["jac"].map(n)(body, pm, weights)
        gf_last, jr_last = kl["jac"](last, p, 1.0)
        at_z = [(lay.z0(i), 0) for i in range(n)]
        grad_f = (place_blocks(gf, k["jac"].sparsity_out(0), at_z, (lay.nw, 1))
                  + place_blocks(gf_last, kl["jac"].sparsity_out(0), [(lay.z0(n), 0)],
                                 (lay.nw, 1)))
        ident = [(lay.g0(i) + r, lay.z0(i + 1) + r) for i in range(n) for r in range(lay.nx)]
        identity = ca.DM(ca.Sparsity.triplet(lay.ng, lay.nw, [a for a, _ in ident],
                                             [b for _, b in ident]), 1.0)
        jac_g = (identity
                 - place_blocks(jn, k["jac"].sparsity_out(1),
                                [(lay.g0(i), lay.z0(i)) for i in range(n)], (lay.ng, lay.nw))
                 + place_blocks(jr, k["jac"].sparsity_out(2),
                                [(lay.g0(i) + lay.nx, lay.z0(i)) for i in range(n)],
                                (lay.ng, lay.nw))
                 + place_blocks(jr_last, kl["jac"].sparsity_out(1),
                                [(lay.g0(n), lay.z0(n))], (lay.ng, lay.nw)))
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", lay.ng)
        lam_body = ca.reshape(lam_g[: n * (lay.nx + lay.nc)], lay.nx + lay.nc, n)
        # g = x_next - next: the gap multipliers enter the stage's Lagrangian negated.
        lam_stage = [body, pm, weights, ca.repmat(lam_f, 1, n), -lam_body[:lay.nx, :],
                     lam_body[lay.nx:, :]]
        lam_last = [last, p, 1.0, lam_f, lam_g[n * (lay.nx + lay.nc):]]
        hz, hz_last = k["hess"].map(n)(*lam_stage), kl["hess"](*lam_last)
        grad_p = ca.sum2(k["grad_p"].map(n)(*lam_stage)) + kl["grad_p"](*lam_last)
        hess = (place_blocks(hz, k["hess"].sparsity_out(0), [(lay.z0(i), lay.z0(i))
                                                             for i in range(n)], (lay.nw, lay.nw))
                + place_blocks(hz_last, kl["hess"].sparsity_out(0), [(lay.z0(n), lay.z0(n))],
                               (lay.nw, lay.nw)))
        return ({"x": w, "p": p, "f": f, "g": g},
                NlpDerivatives(lam_f, lam_g, grad_f, jac_g, hess, grad_p))

    def fingerprint(self) -> str:
        """A hash of what the NLP depends on (code, body, shape): equal hashes, equal NLPs."""
        return hashlib.sha256(f"stage-problem-3:{self.key}:{self.layout!r}".encode()).hexdigest()

    @functools.cached_property
    def _fingerprint(self) -> str:
        return self.fingerprint()

    def oracle(self, solver: str) -> ca.Function:
        """The NLP with its exact derivatives, compiled for ``solver`` (cached on disk).

        Its library holds the placement of the blocks and links against the
        shape's kernel library, so a new N or solver compiles only that part.
        """
        link = () if self.library is None else (self.library,)
        oracle = nlp_oracle(self._expressions, self._derivatives, solver, name="lift",
                            fingerprint=self._fingerprint, link=link)
        if link and not kernels.is_compiled(oracle):
            # No compiled placement over compiled kernels: the whole NLP from the SX
            # kernels instead, expanded, as without a compiler.
            expressions, derivatives = self._graph(self._sx_functions())
            oracle = nlp_oracle(expressions, derivatives, solver, name="lift")
        return oracle

    def solver(self, name: str, options: dict) -> ca.Function:
        """An nlpsol of this NLP (built once per option set)."""
        key = (name, repr(sorted(options.items())))
        if key not in self._solvers:
            opts = dict(options)
            if name == "fatrop":
                opts["structure_detection"] = "auto"
                opts["equality"] = self.equality
            self._solvers[key] = ca.nlpsol("lift", name, self.oracle(name), opts)
        return self._solvers[key]

    # -- vectors ----------------------------------------------------------------------
    def row_table(self) -> dict[str, np.ndarray]:
        """Per constraint row: group name, stage, sample, label and the group's bounds."""
        lay, n = self.layout, self.n
        names, stage, sample, label, node, keep = [], [], [], [], [], []
        for k in range(n + 1):
            groups = self.last_groups if k == n else self.groups
            if k < n:
                names += ["transcription.gap"] * lay.nx
                stage += [k] * lay.nx
                sample += [-1] * lay.nx
                label += [""] * lay.nx
                node += [False] * lay.nx
                keep += [True] * lay.nx
            for grp in groups:
                names += [grp.name] * grp.size
                stage += [k] * grp.size
                sample += [grp.sample] * grp.size
                label += list(grp.labels) if grp.labels else [""] * grp.size
                node += [grp.at_node] * grp.size
                keep += [grp.keep_at_fixed] * grp.size
        return {"group": np.array(names), "stage": np.array(stage), "sample": np.array(sample),
                "label": np.array(label), "at_node": np.array(node), "keep": np.array(keep)}

    @functools.cached_property
    def rows(self) -> dict[str, np.ndarray]:
        """:meth:`row_table`, computed once."""
        return self.row_table()

    def group_slices(self) -> dict[str, np.ndarray]:
        """Row indices of every group name (over all stages)."""
        out: dict[str, list] = {}
        for i, name in enumerate(self.rows["group"]):
            out.setdefault(name, []).append(i)
        return {k: np.array(v) for k, v in out.items()}

    def bounds(self, limits: dict[str, np.ndarray], schedule: dict | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the constraint vector.

        Args:
            limits: per-row limit vectors the groups name (``rom_lower`` and so on)
            schedule: for mode rows, ``{rule: bool array (alternatives, samples)}``
                (samples: k (m + 1) + j); a rule missing from it has its rows free
        """
        lay, n = self.layout, self.n
        lbg, ubg = np.zeros(self.ng), np.zeros(self.ng)
        for k in range(n + 1):
            groups = self.last_groups if k == n else self.groups
            row = lay.g0(k) + (lay.nx if k < n else 0)
            for grp in groups:
                sl = slice(row, row + grp.size)
                row += grp.size
                for out, bound in ((lbg, grp.lower), (ubg, grp.upper)):
                    if bound == "schedule":
                        rule = grp.name.split(".", 1)[1]
                        on = None if schedule is None else schedule.get(rule)
                        if on is None:
                            out[sl] = -INF
                        else:
                            s = k * (self.m + 1) + grp.sample
                            out[sl] = np.where(on[:, s], 0.0, -INF)
                    elif isinstance(bound, str):
                        out[sl] = limits[bound]
                    else:
                        out[sl] = bound
                if k == 0 and grp.at_node and not grp.keep_at_fixed:
                    lbg[sl], ubg[sl] = -INF, INF  # the fixed first node is checked apart
        return lbg, ubg

    def variable_bounds(self, limits: dict[str, np.ndarray], q0: np.ndarray, q1: np.ndarray,
                        use: dict[str, bool]) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the decision vector: limits, fixed end postures at rest, rule variables.

        Args:
            limits: ``rom_lower``, ``rom_upper``, ``velocity``, ``acceleration``, ``jerk``
            q0: start posture [rad]
            q1: end posture [rad]
            use: which kinematic limits apply (``range_of_motion``, ``velocity``,
                ``acceleration``, ``jerk``)
        """
        lay, n = self.layout, self.n
        inf5 = np.full(NQ, INF)
        x_lo = np.concatenate([limits["rom_lower"] if use["range_of_motion"] else -inf5,
                               -limits["velocity"] if use["velocity"] else -inf5,
                               -limits["acceleration"] if use["acceleration"] else -inf5])
        x_hi = np.concatenate([limits["rom_upper"] if use["range_of_motion"] else inf5,
                               limits["velocity"] if use["velocity"] else inf5,
                               limits["acceleration"] if use["acceleration"] else inf5])
        lbx, ubx = np.full(self.nw, -INF), np.full(self.nw, INF)
        k_, kl = self.kernel["stage"], self.kernel["last"]
        for k in range(n + 1):
            z0 = lay.z0(k)
            lbx[z0:z0 + 3 * NQ], ubx[z0:z0 + 3 * NQ] = x_lo, x_hi
            if k < n and use["jerk"]:
                u0 = z0 + lay.nx
                lbx[u0:u0 + NQ], ubx[u0:u0 + NQ] = -limits["jerk"], limits["jerk"]
            self._rule_bounds(lbx, ubx, z0 + 3 * NQ, k_["states"] if k < n else kl["states"])
            u0 = z0 + lay.nx + (NQ if k < n else 0)
            self._rule_bounds(lbx, ubx, u0, k_["controls"] if k < n else kl["controls"])
        for k, q in ((0, q0), (n, q1)):
            z0 = lay.z0(k)
            lbx[z0:z0 + 3 * NQ] = ubx[z0:z0 + 3 * NQ] = np.concatenate([q, np.zeros(2 * NQ)])
        offset = 3 * NQ
        for var in k_["states"]:
            if var.start is not None:
                lbx[offset:offset + var.size] = ubx[offset:offset + var.size] = var.start
            offset += var.size
        return lbx, ubx

    @staticmethod
    def _rule_bounds(lbx: np.ndarray, ubx: np.ndarray, offset: int, variables: list) -> None:
        for var in variables:
            lbx[offset:offset + var.size], ubx[offset:offset + var.size] = var.lower, var.upper
            offset += var.size

    def pack(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, jerk: np.ndarray,
             params: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
        """A decision vector from node states (N + 1, 5) and jerks (N, 5).

        The rules' variables are initialised from the motion (their ``init``);
        ``extra``, a previous decision vector of this problem, supplies them instead.
        """
        lay, n = self.layout, self.n
        w = np.zeros(self.nw) if extra is None else np.array(extra, dtype=float)
        for k in range(n + 1):
            z0 = lay.z0(k)
            w[z0:z0 + 3 * NQ] = np.concatenate([q[k], qd[k], qdd[k]])
            if k < n:
                w[z0 + lay.nx:z0 + lay.nx + NQ] = jerk[k]
        if extra is not None:
            return w
        probes = self.probes(w, params)
        k_, kl = self.kernel["stage"], self.kernel["last"]
        for offset, variables, last in ((3 * NQ, k_["states"], False),
                                        (lay.nx + NQ, k_["controls"], False),
                                        (lay.nx, kl["controls"], True)):
            for var in variables:
                if var.init is not None:
                    values = var.init(probes)
                    stages = [n] if last else range(n)
                    for row, k in enumerate(stages):
                        w[lay.z0(k) + offset:lay.z0(k) + offset + var.size] = values[row]
                offset += var.size
        self._accumulate(w, probes)
        offset = 3 * NQ  # jerk_previous is the first rule state
        for k in range(1, n + 1):
            w[lay.z0(k) + offset:lay.z0(k) + offset + NQ] = jerk[k - 1]
        return w

    def _accumulate(self, w: np.ndarray, probes: dict) -> None:
        """Accumulator states consistent with the initial weights (gap-free start)."""
        lay, n = self.layout, self.n
        k_ = self.kernel["stage"]
        off_x, off_u = 3 * NQ + NQ, lay.nx + NQ  # after jerk_previous
        controls = {v.name: off for v, off in zip(k_["controls"], np.cumsum(
            [0] + [v.size for v in k_["controls"]])[:-1], strict=True)}
        for var in k_["states"]:
            if not var.name.startswith("acc_"):
                continue
            name = var.name[len("acc_"):]
            g = probes[f"exists_{name}"][:, 0]
            lam_off = off_u + controls[f"lam_{name}"]
            acc = np.zeros(2)
            for k in range(n + 1):
                w[lay.z0(k) + off_x:lay.z0(k) + off_x + 2] = acc
                if k < n:
                    lam = w[lay.z0(k) + lam_off]
                    acc = acc + np.array([lam * g[k], lam])
            off_x += var.size

    def probes(self, w: np.ndarray, params: np.ndarray) -> dict[str, np.ndarray]:
        """The rules' numeric probes at a decision vector, (stages, size) per name.

        Names of the last node's probes carry ``_last``.
        """
        lay, n = self.layout, self.n
        out: dict[str, np.ndarray] = {}
        body = w[: n * lay.nz].reshape(n, lay.nz).T
        last = w[n * lay.nz:]
        for key, z, suffix in (("stage", body, ""), ("last", last[:, None], "_last")):
            kern = self.kernel[key]
            values = np.array(kern["probes"].map(z.shape[1])(z, params))
            row = 0
            for name, size in zip(kern["probe_names"], kern["probe_sizes"], strict=True):
                out[name + suffix] = values[row:row + size].T
                row += size
        out["_stages"] = np.arange(n)
        return out

    def unpack(self, w: np.ndarray) -> dict[str, np.ndarray]:
        """Node states (N + 1, 5) ``q``, ``qd``, ``qdd`` and jerks (N, 5) of a decision vector."""
        lay, n = self.layout, self.n
        x = np.array([w[lay.z0(k):lay.z0(k) + 3 * NQ] for k in range(n + 1)])
        jerk = np.array([w[lay.z0(k) + lay.nx:lay.z0(k) + lay.nx + NQ] for k in range(n)])
        return {"q": x[:, :NQ], "qd": x[:, NQ:2 * NQ], "qdd": x[:, 2 * NQ:], "jerk": jerk}

    def effort(self, w: np.ndarray, params: np.ndarray) -> float:
        """The paper's effort at w, whatever the criterion: Simpson's rule of sum (M/S)^2 [s]."""
        m = self.unpack(w)
        par = unpack_params(np.asarray(params, float))
        h = float(par["step"][0])
        q, qd, qdd, jerk = m["q"], m["qd"], m["qdd"], m["jerk"]
        mid = advance(q[:-1], qd[:-1], qdd[:-1], jerk, h / 2)

        def integrand(q_: np.ndarray, qd_: np.ndarray, qdd_: np.ndarray) -> np.ndarray:
            count = q_.shape[0]
            tau = np.array(self.dynamics.rnea.map(count)(q_.T, qd_.T, qdd_.T,
                                                         float(par["load"][0]),
                                                         np.zeros(3), par["body"])).T
            s_f, s_e = strength_expressions(self.structure.strength_model,
                                            ca.DM(par["strength_flexion"]),
                                            ca.DM(par["strength_extension"]),
                                            ca.DM(q_.T), ca.DM(qd_.T))
            s_f, s_e = np.array(ca.evalf(s_f)).T, np.array(ca.evalf(s_e)).T
            return ((np.maximum(tau, 0) / s_f) ** 2 + (np.minimum(tau, 0) / s_e) ** 2).sum(1)

        nodes, mids = integrand(q, qd, qdd), integrand(*mid)
        return float(h / 6 * (nodes[0] + nodes[-1] + 2 * nodes[1:-1].sum() + 4 * mids.sum()))


#: Built problems by (body template, structure), the oldest dropped beyond the limit.
_BUILT: dict[tuple[str, Structure], StageProblem] = {}
_MAX_BUILT = 16


def problem_for(dynamics: Dynamics, structure: Structure) -> StageProblem:
    """Return the built problem of this shape, building it on first use.

    Every subject of the same body template shares it: the body's numbers are
    parameters (``parameter_vector``'s ``body``).
    """
    key = (dynamics.numbers.template, structure)
    if key not in _BUILT:
        if len(_BUILT) >= _MAX_BUILT:
            del _BUILT[next(iter(_BUILT))]
        _BUILT[key] = StageProblem(dynamics, structure)
    return _BUILT[key]

