"""The way out from under the table, found before the solve, and the smoothing's time scale."""

from dataclasses import replace

import numpy as np
import pytest

from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import POINT_INDEX, load_model
from liftsim.body.posture import end_postures
from liftsim.errors import InfeasibleError
from liftsim.ocp.formulation.preflight import parameter_values, points_at_rest, smoothing_scale
from liftsim.ocp.formulation.rules import obstacle_segments
from liftsim.ocp.strategy import waypoints
from liftsim.options import Options
from liftsim.scenario import load_scenario
from liftsim.task import Posture


@pytest.fixture(scope="module")
def paper():
    sc = load_scenario("paper_lift")
    dyn = dynamics_for(load_model(sc.subject.height, sc.subject.mass))
    q0, q1 = end_postures(sc.subject, sc.task, dyn)
    values = parameter_values(sc.subject, sc.task, sc.options, dyn, q0, q1)
    return sc, dyn, q0, q1, values


def test_the_paper_box_comes_out_from_under_the_table_clear_of_the_body(paper):
    sc, dyn, q0, _, values = paper
    q, z = waypoints.exit_posture(sc.subject, sc.task, sc.options, dyn, q0, values["head_axis"])
    task, table = sc.task, sc.task.table
    grip = points_at_rest(dyn, q)[:, POINT_INDEX["grip"]]
    # Front face at the edge less the tolerance, top below the underside.
    assert grip[0] + task.box_width / 2 == pytest.approx(table.front_edge_x - task.tolerance,
                                                         abs=1e-6)
    assert grip[1] == pytest.approx(z, abs=1e-6)
    # under the slab, within the contact tolerance (contact is contact)
    assert z + task.box_height / 2 <= (table.top_height - table.thickness
                                       + Options().contact_tolerance + 1e-6)
    lo, hi = sc.subject.rom_rad()
    assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)
    # Clear of every body obstacle (within the check's leniency), on the box's corners.
    p = points_at_rest(dyn, q)
    points = {k: (p[0, i], p[1, i]) for k, i in POINT_INDEX.items()}
    half = np.array([task.box_width, task.box_height]) / 2
    for shape, (a, b, r) in obstacle_segments(points, values).items():
        u = np.linspace(0, 1, 101)[:, None]
        core = np.array(a)[None] + u * (np.array(b) - np.array(a))[None]
        d = np.linalg.norm(np.maximum(np.abs(core - grip) - half, 0), axis=1).min()
        # rows (d^2 - r^2) / (2 r) + leniency >= 0
        assert d >= np.sqrt(r**2 - 2 * r * waypoints.LENIENCY) - 1e-6, shape


def test_a_box_with_no_way_out_is_refused_before_any_solve(paper):
    from liftsim.ocp.strategy.solve import solve

    sc = paper[0]
    # A 0.6 m box under a 0.7 m top, its front 0.64 m past the edge: to come out
    # below the slab it would have to pass through the shins and thighs.
    table = replace(sc.task.table, front_edge_x=0.21, top_height=0.7)
    task = replace(sc.task, box_width=0.6, table=table, start=Posture(box_center=(0.55, 0.15)),
                   end=Posture(box_center=(0.55, 0.85)))
    with pytest.raises(InfeasibleError, match="cannot come out") as err:
        solve(sc.subject, task, sc.options)
    assert err.value.constraint == "layout.box_table"


def test_no_way_out_is_needed_in_front_of_the_edge_or_without_the_table_rule(paper):
    sc, dyn, q0, _, values = paper
    front = replace(sc.task, table=replace(sc.task.table, front_edge_x=0.7),
                    end=Posture(box_center=(0.5, 1.52)))
    assert waypoints.exit_posture(sc.subject, front, sc.options, dyn, q0,
                                  values["head_axis"]) is None
    off = replace(sc.options, constraints=sc.options.constraints.without("box_table"))
    assert waypoints.exit_posture(sc.subject, sc.task, off, dyn, q0, values["head_axis"]) is None


def test_a_motion_through_a_posture_is_at_rest_there_and_at_both_ends():
    rng = np.random.default_rng(19)
    q0, via, q1 = (rng.uniform(-1, 1, 5) for _ in range(3))
    time, q, qd, qdd, jerk = waypoints.through(q0, via, q1, 2.0, 40)
    assert time[-1] == 2.0 and q.shape == (41, 5) and jerk.shape == (40, 5)
    np.testing.assert_allclose(q[[0, -1]], [q0, q1], atol=1e-12)
    k = int(np.argmin(np.linalg.norm(q - via, axis=1)))
    assert np.linalg.norm(q[k] - via) < 0.05 and np.abs(qd[k]).max() < 0.3
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-12)
    # The jerks integrate the accelerations node to node.
    np.testing.assert_allclose(qdd[0] + np.cumsum(jerk * np.diff(time)[:, None], axis=0),
                               qdd[1:], atol=1e-9)


def test_the_smoothing_keeps_its_share_of_the_criterion_whatever_the_lift_time():
    assert smoothing_scale(2.6) == pytest.approx(1.0)
    # A motion stretched by s: integral of jerk^2 times s^-5, effort times s.
    for s in (0.6, 1.5):
        assert smoothing_scale(2.6 * s) * s**-5 == pytest.approx(s**-1)


def test_the_smoothing_keeps_its_share_of_the_criterion_however_hard_the_lift():
    from liftsim.body.dynamics import dynamics_for
    from liftsim.body.model import model_for
    from liftsim.body.posture import end_postures
    from liftsim.ocp.formulation.preflight import (
        SMOOTHING_EFFORT_ONSET,
        effort_scale,
        held_effort_rate,
    )
    from liftsim.scenario import load_scenario

    assert effort_scale(SMOOTHING_EFFORT_ONSET) == pytest.approx(1.0)
    assert effort_scale(0.1) == 1.0  # lighter lifts keep the weights as given
    assert effort_scale(2 * SMOOTHING_EFFORT_ONSET) == pytest.approx(4.0)
    sc = load_scenario("paper_lift")
    weights = []
    for load in (sc.task.load, 4 * sc.task.load):
        task = replace(sc.task, load=load)
        dyn = dynamics_for(model_for(sc.subject, task))
        q0, q1 = end_postures(sc.subject, task, dyn, 1e-3)
        rate = held_effort_rate(sc.subject, task, dyn, q0, q1)
        if load == sc.task.load:  # the paper lift keeps its weights
            assert rate == pytest.approx(0.4454, rel=2e-3)
        # the integrand by hand at the start posture: static moments over strengths
        s_f, s_e = sc.subject.strengths()
        tau = np.array(dyn.rnea(q0, np.zeros(5), np.zeros(5), load, np.zeros(3))).ravel()
        assert np.sum((tau / np.where(tau >= 0, s_f, s_e)) ** 2) <= 2 * rate + 1e-12
        weights.append(parameter_values(sc.subject, task, sc.options, dyn, q0, q1)["jerk_weight"])
    assert weights[0] == pytest.approx(sc.options.jerk_weight)
    assert weights[1] > 1.5 * weights[0]
