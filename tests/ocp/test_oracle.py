"""A compiled NLP oracle with hand-assembled derivatives solves like CasADi's own AD."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from liftsim.errors import InputError
from liftsim.ocp.backend import kernels
from liftsim.ocp.backend.oracle import (
    NlpDerivatives,
    Placement,
    nlp_oracle,
    place_blocks,
    place_sum,
)

needs_compiler = pytest.mark.skipif(kernels.find_compiler() is None, reason="no C compiler")

#: A pendulum swung up by a torque: intervals, step [s], path limit on energy-like r.
N, H, R_MAX = 12, 0.15, 2.1


@pytest.fixture(autouse=True)
def _no_memo(monkeypatch):
    monkeypatch.setattr(kernels, "_loaded", {})
    monkeypatch.delenv(kernels.ENV_NO_COMPILE, raising=False)


def _kernels() -> tuple[ca.Function, ca.Function, ca.Function]:
    """Stage value, Jacobian and Lagrangian Hessian of one interval, z = (angle, rate, torque)."""
    z, weight = ca.SX.sym("z", 3), ca.SX.sym("weight")
    th, om, u = z[0], z[1], z[2]
    step = ca.vertcat(th + H * om, om + H * (-9.81 * ca.sin(th) + u))  # explicit Euler
    r = 1 - ca.cos(th) + 0.1 * om**2
    cost = H * (u**2 + weight * (th - np.pi) ** 2)
    stage = ca.Function("pend", [z, weight], [step, r, cost])
    cons = ca.vertcat(-step, r)  # the gap is x_{k+1} - F(x_k, u_k); x_{k+1} enters linearly
    jac = ca.Function("pend_jac", [z, weight], [ca.jacobian(cons, z), ca.gradient(cost, z)])
    lam_f, lam_c = ca.SX.sym("lam_f"), ca.SX.sym("lam_c", 3)
    lag = lam_f * cost + ca.dot(lam_c, cons)
    hess = ca.Function("pend_hess", [z, weight, lam_f, lam_c], [ca.triu(ca.hessian(lag, z)[0])])
    return stage, jac, hess


def _problem() -> tuple[dict, NlpDerivatives, dict]:
    """Stage-ordered w = (x0, u0, x1, u1, ..., xN); g = (gap_k, r_k) per interval."""
    stage, jac, hess = _kernels()
    nw, ng = 3 * N + 2, 3 * N
    w, p = ca.MX.sym("w", nw), ca.MX.sym("weight")
    zs = ca.reshape(w[: 3 * N], 3, N)
    x_next = ca.horzcat(zs[0:2, 1:], w[3 * N:])
    step, r, cost = stage.map(N)(zs, p)
    g = ca.vec(ca.vertcat(x_next - step, r))
    f = ca.sum2(cost)
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", ng)
    jz, gz = jac.map(N)(zs, p)
    offsets = [(3 * k, 3 * k) for k in range(N)]
    ident = ca.DM(ca.Sparsity.triplet(ng, nw, [3 * k + i for k in range(N) for i in range(2)],
                                      [3 * (k + 1) + i for k in range(N) for i in range(2)]), 1.0)
    jac_g = place_blocks(jz, jac.sparsity_out(0), offsets, (ng, nw)) + ident
    grad_f = place_blocks(gz, jac.sparsity_out(1), [(3 * k, 0) for k in range(N)], (nw, 1))
    hz = hess.map(N)(zs, p, lam_f, ca.reshape(lam_g, 3, N))
    hess_lag = place_blocks(hz, hess.sparsity_out(0), offsets, (nw, nw))
    lbx, ubx = -np.inf * np.ones(nw), np.inf * np.ones(nw)
    lbx[:2] = ubx[:2] = 0.0
    lbx[-2:] = ubx[-2:] = [np.pi, 0.0]
    lbg = np.zeros(ng)
    ubg = np.tile([0.0, 0.0, R_MAX], N)
    lbg[2::3] = -np.inf
    guess = np.zeros(nw)
    guess[0:3 * N:3] = np.linspace(0, np.pi, N)
    args = dict(x0=guess, p=0.1, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    return ({"x": w, "p": p, "f": f, "g": g},
            NlpDerivatives(lam_f, lam_g, grad_f, jac_g, hess_lag), args)


def _solver_options(solver: str) -> dict:
    if solver == "ipopt":
        return {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                "ipopt.tol": 1e-10}
    equality = np.tile([True, True, False], N).tolist()
    return {"print_time": False, "structure_detection": "auto", "equality": equality,
            "fatrop.print_level": 0, "fatrop.tol": 1e-10}


def _solve(problem, solver: str) -> dict:
    nlpsol = ca.nlpsol("pend", solver, problem, _solver_options(solver))
    sol = nlpsol(**_problem()[2])
    assert nlpsol.stats()["success"], nlpsol.stats()["return_status"]
    return {k: np.array(v.full()).ravel() for k, v in sol.items()}


def _reference(nlp: dict) -> ca.Function:
    return ca.Function("ref", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]],
                       ["x", "p"], ["f", "g"]).expand()


_X, _L = ["x", "p"], ["x", "p", "lam:f", "lam:g"]
#: What each plugin asks its oracle for (CasADi 3.8), as (name, inputs, outputs).
REQUESTS = {
    "ipopt": [("nlp_f", _X, ["f"]), ("nlp_g", _X, ["g"]),
              ("nlp_grad_f", _X, ["f", "grad:f:x"]), ("nlp_jac_g", _X, ["g", "jac:g:x"]),
              ("nlp_hess_l", _L, ["triu:hess:gamma:x:x"]),
              ("nlp_grad", _L, ["f", "g", "grad:gamma:x", "grad:gamma:p"])],
    "fatrop": [("nlp_grad_f", _X, ["grad:f:x"]), ("nlp_jac_g", _X, ["g", "jac:g:x"]),
               ("nlp_hess_l", _L, ["grad:gamma:x", "hess:gamma:x:x"]),
               ("nlp_grad", _L, ["f", "g", "grad:gamma:x", "grad:gamma:p"])],
}


@needs_compiler
@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
def test_the_compiled_derivatives_equal_algorithmic_differentiation(solver, tmp_path):
    nlp, derivatives, _ = _problem()
    oracle = nlp_oracle(nlp, derivatives, solver, cache_dir=tmp_path)
    assert kernels.is_compiled(oracle)
    reference = _reference(nlp)
    rng = np.random.default_rng(7)
    points = [[rng.normal(size=3 * N + 2), rng.uniform(0, 1), rng.normal(), rng.normal(size=3 * N)]
              for _ in range(5)]
    for name, ins, outs in REQUESTS[solver]:
        ours = oracle.factory(name, ins, outs)
        theirs = reference.factory(name, ins, outs, {"gamma": ["f", "g"]})
        for point in points:
            for a, b in zip(ours.call(point[: len(ins)]), theirs.call(point[: len(ins)]),
                            strict=True):
                np.testing.assert_allclose(ca.densify(a).full(), ca.densify(b).full(),
                                           rtol=1e-10, atol=1e-10, err_msg=f"{solver} {name}")


@needs_compiler
@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
def test_the_compiled_oracle_reaches_the_same_optimum(solver, tmp_path):
    nlp, derivatives, _ = _problem()
    ours = _solve(nlp_oracle(nlp, derivatives, solver, cache_dir=tmp_path), solver)
    theirs = _solve(_reference(nlp), solver)
    assert ours["f"][0] > 0
    np.testing.assert_allclose(ours["f"], theirs["f"], rtol=1e-7)
    np.testing.assert_allclose(ours["x"], theirs["x"], atol=1e-6)
    # the energy-like limit binds somewhere, so the Hessian's constraint part matters
    assert np.max(ours["g"][2::3]) == pytest.approx(R_MAX, abs=1e-6)


@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
def test_without_compilation_the_oracle_is_the_expanded_nlp(solver, monkeypatch, tmp_path):
    monkeypatch.setenv(kernels.ENV_NO_COMPILE, "1")
    nlp, derivatives, _ = _problem()
    oracle = nlp_oracle(nlp, derivatives, solver, cache_dir=tmp_path)
    assert oracle.class_name() == "SXFunction"
    assert not list(tmp_path.iterdir())
    np.testing.assert_allclose(_solve(oracle, solver)["f"], _solve(_reference(nlp), solver)["f"],
                               rtol=1e-9)


def test_unknown_solvers_are_refused():
    nlp, derivatives, _ = _problem()
    with pytest.raises(InputError, match="solver"):
        nlp_oracle(nlp, derivatives, "sqpmethod")


def _dense(blocks: np.ndarray, rows: int, cols: int, offsets, shape) -> np.ndarray:
    out = np.zeros(shape)
    for k, (r0, c0) in enumerate(offsets):
        out[r0:r0 + rows, c0:c0 + cols] += blocks[:, k * cols:(k + 1) * cols]
    return out


@pytest.mark.parametrize("offsets", [
    [(0, 0), (2, 3), (5, 6)],  # stage order: the nonzeros are already in place
    [(5, 6), (0, 0), (2, 3)],  # any order of blocks
    [(0, 0), (3, 2), (6, 4)],  # blocks that share columns but no entry
])
def test_placed_blocks_equal_a_dense_assembly(offsets):
    rng = np.random.default_rng(2)
    pattern = ca.Sparsity.triplet(3, 3, [0, 1, 2, 0], [0, 1, 2, 2])  # a diagonal and a corner
    x = ca.SX.sym("x", 2)
    kernel = ca.Function("blk", [x], [ca.SX(pattern, ca.vertcat(x, x[0] * x[1], x[1] ** 2))])
    args = rng.normal(size=(2, len(offsets)))
    blocks = ca.MX.sym("b", 2, len(offsets))
    mapped = kernel.map(len(offsets))(blocks)
    placed = place_blocks(mapped, kernel.sparsity_out(0), offsets, (9, 9))
    ours = ca.Function("p", [blocks], [placed])(args).full()
    dense = ca.densify(kernel.map(len(offsets))(args)).full()
    np.testing.assert_allclose(ours, _dense(dense, 3, 3, offsets, (9, 9)), rtol=0, atol=0)


def test_a_sum_of_placements_equals_the_dense_sum():
    """Mapped blocks, negated blocks and a constant identity, as the NLP's Jacobian has."""
    rng = np.random.default_rng(3)
    pattern = ca.Sparsity.triplet(2, 3, [0, 1, 1], [0, 1, 2])
    x = ca.SX.sym("x", 2)
    kernel = ca.Function("blk", [x], [ca.SX(pattern, ca.vertcat(x, x[0] * x[1]))])
    args = rng.normal(size=(2, 3))
    blocks = ca.MX.sym("b", 2, 3)
    mapped = kernel.map(3)(blocks)
    eye = ca.DM.eye(2)
    first, second, ident = [(0, 0), (4, 3)], [(2, 6)], [(0, 3), (2, 0)]
    placed = place_sum([
        Placement(mapped[:, :6], pattern, first),
        Placement(mapped[:, 6:], pattern, second, sign=-1.0),
        Placement(ca.repmat(eye, 1, 2), eye.sparsity(), ident),
    ], (6, 9))
    ours = ca.Function("p", [blocks], [placed])(args).full()
    dense = ca.densify(kernel.map(3)(args)).full()
    expected = (_dense(dense[:, :6], 2, 3, first, (6, 9))
                - _dense(dense[:, 6:], 2, 3, second, (6, 9))
                + _dense(np.tile(np.eye(2), 2), 2, 2, ident, (6, 9)))
    np.testing.assert_allclose(ours, expected, rtol=0, atol=0)
    with pytest.raises(InputError, match="overlapping"):
        place_sum([Placement(mapped[:, :3], pattern, [(0, 0)]),
                   Placement(ca.DM.eye(2), eye.sparsity(), [(0, 0)])], (6, 9))


def test_overlapping_or_misshaped_blocks_are_refused():
    pattern = ca.Sparsity.dense(2, 2)
    blocks = ca.MX.sym("b", 2, 4)
    with pytest.raises(InputError, match="offsets"):
        place_blocks(blocks, pattern, [(0, 0), (1, 1)], (4, 4))
    with pytest.raises(InputError, match="offsets"):
        place_blocks(blocks, pattern, [(0, 0), (3, 3)], (4, 4))
    with pytest.raises(InputError, match="blocks"):
        place_blocks(blocks, pattern, [(0, 0)], (4, 4))


class _Rows:
    """Stands in for sys.stdout during a fatrop solve: counts its table's rows."""

    def __init__(self, real, on_row) -> None:  # noqa: ANN001
        self.real, self.on_row, self.rows, self.text = real, on_row, 0, ""

    def write(self, text: str) -> int:
        self.text += text
        while "\n" in self.text:
            line, self.text = self.text.split("\n", 1)
            if line.strip()[:1].isdigit():
                self.rows += 1
                self.on_row(self.rows)
        return len(text)

    def flush(self) -> None:
        pass


@needs_compiler
def test_a_requested_stop_ends_a_fatrop_solve_at_its_next_iteration(tmp_path, monkeypatch):
    import sys

    from liftsim.ocp.backend.stop_flag import stop_flag

    nlp, derivatives, args = _problem()
    oracle = nlp_oracle(nlp, derivatives, "fatrop", cache_dir=tmp_path)
    flag = stop_flag(tmp_path)
    assert flag is not None and not flag.requested
    # the Jacobian is the same, bit for bit, until a stop is asked for
    jac_g = oracle.factory("nlp_jac_g", ["x", "p"], ["g", "jac:g:x"])

    def jac(x: np.ndarray) -> np.ndarray:
        return ca.densify(jac_g(x, 0.1)[1]).full()

    x = np.random.default_rng(3).normal(size=3 * N + 2)
    plain = jac(x)
    flag.request()
    asked = jac(x)
    flag.clear()
    np.testing.assert_array_equal(jac(x), plain)
    np.testing.assert_array_equal(asked, 2 * plain)
    options = _solver_options("fatrop") | {"fatrop.print_level": 5}
    nlpsol = ca.nlpsol("pend", "fatrop", oracle, options)
    rows = _Rows(sys.stdout, lambda row: flag.request() if row == 2 else None)
    monkeypatch.setattr(sys, "stdout", rows)
    try:
        with pytest.raises(RuntimeError, match="exception was raised in the solver"):
            nlpsol(**args)
    finally:
        flag.clear()
    assert rows.rows <= 4
    monkeypatch.undo()
    # the solver runs again, to the same optimum as CasADi's own derivatives
    again = nlpsol(**args)
    assert nlpsol.stats()["success"]
    np.testing.assert_allclose(float(again["f"]), _solve(_reference(nlp), "fatrop")["f"][0],
                               rtol=1e-7)


@needs_compiler
def test_the_stop_flag_comes_back_when_the_cache_is_cleared(tmp_path):
    from liftsim.ocp.backend.stop_flag import stop_flag

    flag = stop_flag(tmp_path)
    flag.library.path.unlink()
    again = stop_flag(tmp_path)
    assert again.library.path.exists()
    again.request()
    try:  # one flag still: the object loaded first answers for both
        assert flag.requested and again.requested
    finally:
        again.clear()
    assert not flag.requested
