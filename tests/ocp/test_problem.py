"""The stage-ordered NLP: its hand-written derivatives, its layout and its vectors."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import load_model
from liftsim.ocp.formulation.nlp_graph import nlp_graph
from liftsim.ocp.formulation.problem import StageProblem
from liftsim.ocp.formulation.rules import Structure
from liftsim.options import Constraints

N = 4
DYN = dynamics_for(load_model(1.8, 96.8))


def _problem(form: str) -> StageProblem:
    # With the box-path term, so that the derivative tests cover it.
    return StageProblem(DYN, Structure(N, 1, Constraints(), True, True, layout_form=form,
                                       box_path=True))


@pytest.fixture(scope="module", params=["modes", "disjunction"])
def problem(request):
    return _problem(request.param)


def _point(problem: StageProblem, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    from liftsim.ocp.formulation.parameters import parameter_vector

    w = rng.uniform(-0.5, 0.5, problem.nw)
    values = {"step": [0.5], "load": [8.0], "box_width": [0.3], "box_height": [0.3],
              "table_edge": [0.35], "table_top": [1.3], "table_underside": [1.26],
              "tolerance": [0.02], "edge_clearance": [0.05], "floor": [-0.001],
              "strength_flexion": [300, 400, 500, 180, 200],
              "strength_extension": [500, 600, 600, 250, 140], "cg_margin": [0.005],
              "mgh": [1700.0], "stability_margin": [0.02], "cg_start_x": [0.05],
              "cg_end_z": [1.0], "height": [1.8], "head_axis": [0.75], "jerk_weight": [0.3],
              "jerk_change_weight": [0.2], "box_path_weight": [3.0],
              "body": DYN.numbers.values}
    p = parameter_vector(values)
    return w, p


def test_derivatives_equal_algorithmic_differentiation(problem):
    """The assembled gradients, Jacobian and Hessian equal CasADi's AD of the NLP.

    So do the constraints as the Jacobian's calls compute them.
    """
    rng = np.random.default_rng(3)
    # AD needs the SX kernels; the problem's own derivatives call the compiled ones.
    e, d = nlp_graph(problem._sx_functions(), problem.layout, problem.np)
    w, p = e["x"], e["p"]
    lam_f, lam_g = d.lam_f, d.lam_g
    lag = lam_f * e["f"] + ca.dot(lam_g, e["g"])
    ad = ca.Function("ad", [w, p, lam_f, lam_g], [
        ca.gradient(e["f"], w), ca.jacobian(e["g"], w), ca.triu(ca.hessian(lag, w)[0]),
        ca.gradient(lag, p), ca.gradient(lag, w), ca.hessian(lag, w)[0], e["g"]])
    e, d = problem._expressions, problem._derivatives
    mine = ca.Function("mine", [e["x"], e["p"], d.lam_f, d.lam_g],
                       [d.grad_f, d.jac_g, d.hess_lag, d.grad_lag_p, d.grad_lag, d.hess_full,
                        d.g_with_jac])
    wv, pv = _point(problem, rng)
    lf, lg = 0.7, rng.normal(size=problem.ng)
    for a, b in zip(ad(wv, pv, lf, lg), mine(wv, pv, lf, lg), strict=True):
        a, b = np.array(ca.densify(a)), np.array(ca.densify(b))
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(a).max()))


def test_the_objective_gradient_is_dense(problem):
    """CasADi's fatrop interface copies the gradient as a dense vector.

    A gradient with structural zeros (the stage kernels differentiate through the
    motion inside the interval) put its entries in the wrong places there, and
    the paper lift's first start ran off to a poorer optimum.
    """
    assert problem._derivatives.grad_f.sparsity().is_dense()


def test_rows_depend_on_their_own_stage_only(problem):
    """Stage k's rows see z_k only; its gap rows z_k and x_{k+1}: the stage order fatrop needs."""
    sp = ca.DM(problem._derivatives.jac_g.sparsity(), 1)
    rows, cols = (np.asarray(v) for v in sp.sparsity().get_triplet())
    lay = problem.layout
    stage_of_col = np.minimum(cols // lay.nz, problem.n)
    table = problem.rows
    is_gap = table["group"][rows] == "transcription.gap"
    own = stage_of_col == table["stage"][rows]
    next_state = (stage_of_col == table["stage"][rows] + 1) & ((cols % lay.nz) < lay.nx)
    assert np.all(own | (is_gap & next_state))


def test_pack_and_unpack_are_inverse(problem):
    rng = np.random.default_rng(4)
    q, qd, qdd = (rng.normal(size=(N + 1, 5)) for _ in range(3))
    jerk = rng.normal(size=(N, 5))
    _, p = _point(problem, rng)
    out = problem.unpack(problem.pack(q, qd, qdd, jerk, p))
    for a, b in ((q, out["q"]), (qd, out["qd"]), (qdd, out["qdd"]), (jerk, out["jerk"])):
        np.testing.assert_array_equal(a, b)


def test_the_jerk_change_term_pays_the_same_for_one_motion_on_any_grid():
    """SNAP_STEP^2 / h x sum (change of jerk)^2 approximates one integral on every grid.

    A minimum-jerk motion (its jerk a quadratic in time) is put on 25 and on 50
    intervals; the criterion's jerk-change term (the objective with a weight of
    1 less the objective without it) agrees within 10 % (the piecewise-constant
    jerk resolves the motion's snap to first order), where the per-interval form
    it replaced fell by 4x from the coarse grid to the fine one.
    """
    from liftsim.body.model import model_for
    from liftsim.body.posture import end_postures
    from liftsim.ocp.formulation.motion import minimum_jerk
    from liftsim.ocp.formulation.parameters import parameter_vector
    from liftsim.ocp.formulation.preflight import parameter_values
    from liftsim.ocp.strategy.warm import structure_for
    from liftsim.options import Options
    from liftsim.scenario import load_scenario

    sc = load_scenario("paper_lift")
    dynamics = dynamics_for(model_for(sc.subject, sc.task))
    q0, q1 = end_postures(sc.subject, sc.task, dynamics, sc.options.contact_tolerance)
    terms = []
    for n in (25, 50):
        values = {}
        for weight in (0.0, 1.0):
            options = Options(intervals=n, jerk_weight=0.0, jerk_change_weight=weight)
            values[weight] = parameter_vector(parameter_values(sc.subject, sc.task, options,
                                                               dynamics, q0, q1))
        problem = StageProblem(dynamics, structure_for(Options(intervals=n), sc.task, sc.subject,
                                                    "modes"))
        _, q, qd, qdd, jerk = minimum_jerk(q0, q1, sc.task.duration, n)
        w = problem.pack(q, qd, qdd, jerk, values[0.0])
        e = problem._expressions
        f = ca.Function("f", [e["x"], e["p"]], [e["f"]])
        terms.append(float(f(w, values[1.0])) - float(f(w, values[0.0])))
    assert terms[0] > 0
    assert terms[1] == pytest.approx(terms[0], rel=0.1), terms


def test_the_box_path_term_is_the_box_acceleration_integrated():
    """The criterion's box-path term is the integral of |a_box / g|^2, on any grid.

    On a minimum-jerk motion it equals the midpoint sum of the grip's classical
    acceleration from numeric Pinocchio, times the applied weight, and the 25-
    and 50-interval grids agree within 2 %.
    """
    import pinocchio as pin

    from liftsim.body.model import GRAVITY, model_for
    from liftsim.body.posture import end_postures
    from liftsim.ocp.formulation.motion import minimum_jerk
    from liftsim.ocp.formulation.parameters import parameter_vector, unpack_params
    from liftsim.ocp.formulation.preflight import parameter_values
    from liftsim.ocp.strategy.warm import structure_for
    from liftsim.options import Options
    from liftsim.scenario import load_scenario

    sc = load_scenario("paper_lift")
    human = model_for(sc.subject, sc.task)
    dynamics = dynamics_for(human)
    q0, q1 = end_postures(sc.subject, sc.task, dynamics, sc.options.contact_tolerance)
    model, data = human.model, human.model.createData()
    grip = model.getFrameId("grip")
    integrals = []
    for n in (25, 50):
        values = {}
        for weight in (0.0, 1.0):
            options = Options(intervals=n, jerk_weight=0.0, jerk_change_weight=0.0,
                              box_path_weight=weight)
            values[weight] = parameter_vector(parameter_values(sc.subject, sc.task, options,
                                                               dynamics, q0, q1))
        problem = StageProblem(dynamics, structure_for(Options(intervals=n, box_path_weight=1.0),
                                                       sc.task, sc.subject, "modes"))
        _, q, qd, qdd, jerk = minimum_jerk(q0, q1, sc.task.duration, n)
        w = problem.pack(q, qd, qdd, jerk, values[0.0])
        e = problem._expressions
        f = ca.Function("f", [e["x"], e["p"]], [e["f"]])
        term = float(f(w, values[1.0])) - float(f(w, values[0.0]))
        applied = float(unpack_params(values[1.0])["box_path_weight"][0])
        h = sc.task.duration / n
        total = 0.0
        for k in range(n):
            t = h / 2
            qm = q[k] + qd[k] * t + qdd[k] * t**2 / 2 + jerk[k] * t**3 / 6
            vm = qd[k] + qdd[k] * t + jerk[k] * t**2 / 2
            am = qdd[k] + jerk[k] * t
            pin.forwardKinematics(model, data, qm, vm, am)
            acc = pin.getFrameClassicalAcceleration(model, data, grip, pin.LOCAL_WORLD_ALIGNED)
            total += h * float(np.sum(acc.linear[[0, 2]] ** 2)) / GRAVITY**2
        assert term == pytest.approx(applied * total, rel=1e-9)
        integrals.append(total)
    assert integrals[0] > 0
    assert integrals[1] == pytest.approx(integrals[0], rel=0.02), integrals


def test_the_box_path_term_is_built_only_when_weighted():
    """At the default weight 0 the stage kernels are those without the term."""
    from liftsim.ocp.strategy.warm import structure_for
    from liftsim.options import Options
    from liftsim.scenario import load_scenario

    sc = load_scenario("paper_lift")
    shapes = [structure_for(Options(box_path_weight=w), sc.task, sc.subject, "modes")
              for w in (0.0, 25.0)]
    assert [shape.box_path for shape in shapes] == [False, True]
    sizes = [StageProblem(DYN, Structure(N, 1, Constraints(), True, True, box_path=b))
             ._sx_functions()["stage"]["hess"].n_instructions() for b in (False, True)]
    assert sizes[0] < sizes[1]
