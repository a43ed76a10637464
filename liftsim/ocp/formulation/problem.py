"""The lift's optimal-control problem as a stage-ordered multiple-shooting NLP.

Stage k = 0..N-1 holds z_k = (x_k, u_k): the state at node k, (q, qd, qdd)
and the rules' states (CG accumulators), and the controls of interval k, the
jerk (constant on the interval, so the transition is exact, :mod:`liftsim.ocp.formulation.motion`)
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
(:func:`liftsim.ocp.backend.stage_library.compiled`); the NLP maps them over the stages and
places the blocks in its sparse matrices, and
:func:`liftsim.ocp.backend.oracle.nlp_oracle` compiles that placement, linked against
the kernels, into one cached library per N and solver (CasADi's virtual machine
evaluates the SX kernels where no compiler exists). The problem is parametric
in the task (interval length, load, box, table, strengths) and in the body's
numbers (segment lengths, masses, inertias: :mod:`liftsim.body.numbers`), so
one built solver serves every task and every subject of the same shape.

:mod:`liftsim.ocp.formulation.stage_expressions` writes one stage out,
:mod:`liftsim.ocp.formulation.nlp_graph` maps the stages into the NLP, and
:mod:`liftsim.ocp.formulation.parameters` lays out the parameter vector.
"""

from __future__ import annotations

import functools
import hashlib
import time as _time

import casadi as ca
import numpy as np

from liftsim.body.dynamics import Dynamics
from liftsim.body.strength import strength_expressions
from liftsim.ocp.backend import stage_library
from liftsim.ocp.backend.oracle import is_compiled, nlp_oracle
from liftsim.ocp.formulation.motion import advance
from liftsim.ocp.formulation.nlp_graph import Layout, nlp_graph
from liftsim.ocp.formulation.parameters import TASK_PARAMS, unpack_params
from liftsim.ocp.formulation.rules import INF, Structure
from liftsim.ocp.formulation.stage_expressions import NQ, StageExpressions
from liftsim.subject import Subject

#: The functions of each stage kernel and their name suffixes (``stage_jac`` and so on).
KERNEL_PARTS = (("value", ""), ("jac", "_jac"), ("hess", "_hess"), ("grad_p", "_grad_p"),
                ("probes", "_probes"))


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
        self._expressions_of = StageExpressions(structure, self.dynamics, self.np)
        self._kernels()
        self._nlp()
        self.build_time = _time.perf_counter() - start

    def _kernels(self) -> None:
        """The stage and last-node functions and their exact derivatives.

        The rows' metadata (groups, rule variables, probe names) comes from the
        stage expressions, which are cheap. The functions, whose construction is
        most of a build, depend on the shape without N (:attr:`Structure.stage_shape`):
        they are compiled once per shape into a kernel library that the NLP
        oracles of every N and solver link against, and come as SX from
        :mod:`liftsim.ocp.backend.stage_library` (or are built) only when that library
        is missing or compiling is off.
        """
        self.key = stage_library.problem_key(self.dynamics.numbers.template,
                                            self.structure.stage_shape)
        # The key in the names keeps the C symbols of two shapes apart in one process.
        self._names = {key: f"k{self.key[:12]}_{key}" for key in ("stage", "last")}
        self._stages = {key: self._expressions_of.stage(key == "last")
                        for key in ("stage", "last")}
        self._sx: dict[str, dict[str, ca.Function]] | None = None
        self.library = stage_library.compiled(self.key, self.kernel_names, lambda: [
            f for key in ("stage", "last") for f in self._sx_functions()[key].values()])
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
        self.layout = Layout(k["nx"], k["nu"], last["nu"], k["nc"], last["nc"], self.n)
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
            stored = stage_library.load(self.key, self.kernel_names)
            if stored is None:
                self._sx = {key: StageExpressions.functions(self._names[key], self._stages[key])
                            for key in ("stage", "last")}
                stage_library.save(self.key, {name: self._sx[key][part]
                                              for key, part, name in self._parts()})
            else:
                self._sx = self._grouped(stored)
        return self._sx

    # -- the NLP ----------------------------------------------------------------------
    def _nlp(self) -> None:
        lay, n = self.layout, self.n
        self._expressions, self._derivatives = nlp_graph(self.kernel, lay, self.np)
        w, p, g, f = (self._expressions[key] for key in ("x", "p", "g", "f"))
        self.nw, self.ng = lay.nw, lay.ng
        self.constraint_function = ca.Function("lift_g", [w, p], [g])
        self.objective_function = ca.Function("lift_f", [w, p], [f])
        self.equality = ([True] * lay.nx + [False] * lay.nc) * n + [False] * lay.nc_last
        self._solvers: dict = {}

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
        if link and not is_compiled(oracle):
            # No compiled placement over compiled kernels: the whole NLP from the SX
            # kernels instead, expanded, as without a compiler.
            expressions, derivatives = nlp_graph(self._sx_functions(), self.layout, self.np)
            oracle = nlp_oracle(expressions, derivatives, solver, name="lift")
        return oracle

    def solver(self, name: str, options: dict, pattern: bytes = b"") -> ca.Function:
        """An nlpsol of this NLP (built once per option set and bound pattern).

        Args:
            name: the solver plugin
            options: its option dictionary
            pattern: :func:`bound_pattern` of the bounds it is called with. CasADi's
                fatrop interface rebuilds its solver when the pattern changes between
                calls and then drops every ``fatrop.*`` option (max_iter, tol,
                mu_init...): a stage then ran on fatrop's defaults, up to 1000
                iterations, whatever its budget. One nlpsol per pattern keeps them.
        """
        key = (name, repr(sorted(options.items())), pattern)
        if key not in self._solvers:
            if len(self._solvers) >= _MAX_SOLVERS:
                del self._solvers[next(iter(self._solvers))]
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
        return dict(self._group_slices)

    @functools.cached_property
    def _group_slices(self) -> dict[str, np.ndarray]:
        out: dict[str, list] = {}
        for i, name in enumerate(self.rows["group"]):
            out.setdefault(name, []).append(i)
        return {k: np.array(v) for k, v in out.items()}

    def bounds(self, subject: Subject, schedule: dict | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the constraint vector, each group's from its rule.

        Args:
            subject: the person, whose joint limits some rules bound by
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
                if grp.rule is None:
                    lbg[sl], ubg[sl] = grp.lower, grp.upper
                else:
                    lbg[sl], ubg[sl] = grp.rule.bounds(grp, subject, schedule,
                                                       k * (self.m + 1) + grp.sample)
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
        offset = 3 * NQ  # jerk_previous is the first rule state; free at the first node
        for k in range(n + 1):
            w[lay.z0(k) + offset:lay.z0(k) + offset + NQ] = jerk[max(k - 1, 0)]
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


def bound_pattern(lbx: np.ndarray, ubx: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> bytes:
    """What fatrop's row classification reads off the bounds: equal, free or neither, per row."""
    lb, ub = np.concatenate([lbx, lbg]), np.concatenate([ubx, ubg])
    return (np.packbits(lb == ub).tobytes() + b"|"
            + np.packbits(np.isinf(lb) & np.isinf(ub)).tobytes())


#: nlpsol instances kept per problem (one per option set and bound pattern).
_MAX_SOLVERS = 32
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

