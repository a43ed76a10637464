"""Plausibility checks: counting turns and zig-zags, box-outline clearance, the verdicts."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from liftsim.analysis.derived import derived
from liftsim.analysis.plausibility import (
    BODY_TOLERANCE,
    check,
    turning_points,
    zigzag_share,
)
from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import load_model
from liftsim.body.outline import HEAD_RADIUS, Capsule, clearance, head_centre, obstacles
from liftsim.body.posture import end_postures


def test_turning_points_count_swings_above_the_amplitude():
    t = np.linspace(0.0, 1.0, 2001)
    assert turning_points(np.linspace(0, 90, 50)) == 0
    assert turning_points(60 * t**2 - 60 * t) == 1  # one minimum
    assert turning_points(20 * np.sin(2 * np.pi * 2.25 * t)) == 4  # 4 interior extremes
    # Going back 2 deg on the way up is below the 3 deg amplitude; 4 deg is two turns.
    def path(*corners):
        return np.interp(t, np.linspace(0, 1, len(corners)), corners)

    assert turning_points(path(0, 10, 8, 18)) == 0
    assert turning_points(path(0, 10, 6, 16)) == 2


def test_zigzag_share_tells_a_saw_tooth_from_a_smooth_curve():
    n = np.arange(51, dtype=float)
    smooth = np.c_[np.sin(n / 50 * np.pi), n**2]
    saw = smooth + np.c_[0.05 * (-1.0) ** n, 100.0 * (-1.0) ** n]
    assert zigzag_share(smooth) == pytest.approx([0.0, 0.0])
    assert zigzag_share(saw) == pytest.approx([1.0, 1.0])


@pytest.mark.parametrize(("centre", "expected"), [
    ((0.30, 0.5), 0.05), ((0.20, 0.5), -0.05), ((0.0, 1.30), 0.05), ((0.0, 0.5), -0.25),
    ((0.25, 1.20), np.hypot(0.1, 0.05) - 0.1)])
def test_box_capsule_clearance_is_exact(centre, expected):
    # A vertical capsule from (0, 0) to (0, 1), radius 0.1, and a 0.3 m box.
    capsule = Capsule("trunk", np.array([[0.0, 0.0]]), np.array([[0.0, 1.0]]), 0.1)
    assert clearance(capsule, np.array([centre]), (0.3, 0.3))[0] == pytest.approx(expected,
                                                                                abs=1e-9)


def _held(sol_like_task, subject, q_path):
    """A stand-in Solution whose motion is q_path at rest, and its dense samples."""
    dyn = dynamics_for(load_model(subject.height, subject.mass))
    n = len(q_path)
    zero = np.zeros_like(q_path)
    dense = derived(dyn, sol_like_task, q_path, zero, zero) | {"time": np.linspace(0, 2.6, n)}
    nodes = q_path[::10]
    moments = derived(dyn, sol_like_task, nodes, np.zeros_like(nodes), np.zeros_like(nodes))
    return SimpleNamespace(task=sol_like_task, subject=subject, moments=moments["moments"],
                           dense=lambda per_interval=10: dense), dense


def test_check_passes_a_still_balanced_posture_and_flags_a_box_in_the_face(paper_scenario):
    subject, task = paper_scenario.subject, paper_scenario.task
    dyn = dynamics_for(load_model(subject.height, subject.mass))
    q1 = end_postures(subject, task, dyn)[1]
    still, dense = _held(task, subject, np.tile(q1, (51, 1)))
    result = check(still)
    assert result.passed, result.report()
    assert result.turns == dict.fromkeys(result.turns, 0)
    assert result.box_peak == pytest.approx(task.end.box_center[1], abs=1e-5)
    assert result.feet[0] < result.cop_range[0] <= result.cop_range[1] < result.feet[1]
    # Move the box centre onto the head centre: 0.055 H + half the box inside.
    face = head_centre(dense["points"], subject.height)
    dense["box_center"] = face
    result = check(still)
    assert "body" in result.failed
    assert result.deepest[0] == "head"
    depth = HEAD_RADIUS * subject.height + task.box_width / 2
    assert result.deepest[1] == pytest.approx(depth, abs=1e-6) and depth > BODY_TOLERANCE


def test_check_flags_an_oscillating_elbow(paper_scenario):
    subject, task = paper_scenario.subject, paper_scenario.task
    dyn = dynamics_for(load_model(subject.height, subject.mass))
    q1 = end_postures(subject, task, dyn)[1]
    t = np.linspace(0, 1, 501)
    q = np.tile(q1, (len(t), 1))
    q[:, 4] += np.radians(10.0) * np.sin(2 * np.pi * 2.0 * t)  # four turns of 20 deg
    wobbly, _ = _held(task, subject, q)
    result = check(wobbly)
    assert result.turns["elbow"] == 4 and "smooth" in result.failed


def test_obstacles_hang_on_the_model_points(paper_scenario):
    subject, task = paper_scenario.subject, paper_scenario.task
    dyn = dynamics_for(load_model(subject.height, subject.mass))
    q = np.zeros((1, 5))
    points = derived(dyn, task, q, q, q)["points"]
    shapes = {s.name: s for s in obstacles(points, subject.height)}
    # Standing: the head centre sits 0.968 H - 0.065 H above the floor, over the hip.
    assert shapes["head"].a[0] == pytest.approx([0.0, (0.968 - 0.065) * subject.height],
                                                abs=1e-6)
    assert shapes["shin"].b[0, 1] == pytest.approx(0.285 * subject.height, abs=1e-6)
    assert shapes["trunk"].radius == pytest.approx(0.05 * subject.height)


def _minimum_jerk_solution(subject, task, n: int = 20):
    """A real Solution (no solve): the exact minimum-jerk motion between the end postures."""
    from liftsim.ocp.formulation.motion import advance, minimum_jerk
    from liftsim.ocp.strategy.assemble import assemble
    from liftsim.options import Options
    from liftsim.solution import StageStats

    dyn = dynamics_for(load_model(subject.height, subject.mass))
    q0, q1 = end_postures(subject, task, dyn)
    time, _, _, _, jerk = minimum_jerk(q0, q1, task.duration, n)
    x = np.zeros((15, n + 1))
    x[:5, 0] = q0
    for k in range(n):
        x[:, k + 1] = np.concatenate(advance(x[:5, k], x[5:10, k], x[10:, k], jerk[k],
                                             time[1] - time[0]))
    stage = StageStats("full", "Solve_Succeeded", "success", 0, 0.0, 0.0, 0.0, 0, 0)
    return assemble(subject=subject, task=task, options=Options(intervals=n), dynamics=dyn,
                    X=x, U=jerk.T, stages=[stage], violations={}, build_time=0.0)


def test_check_on_a_solution_and_its_json_has_what_the_shared_checker_reads(
        paper_scenario, tmp_path):
    import json

    sol = _minimum_jerk_solution(paper_scenario.subject, paper_scenario.task)
    result = check(sol)
    # Minimum jerk between two postures is monotonic in every joint, and smooth: its
    # moments change curvature at a few inflections only, not from node to node.
    assert result.turns == dict.fromkeys(result.turns, 0)
    assert max(result.zigzag.values()) <= 0.2
    assert result.box_peak >= sol.box_center[:, 1].max() - 1e-9
    # The dense range contains the node values (the nodes are among the samples).
    assert result.cop_range[0] <= sol.cop_x.min() + 1e-12
    assert sol.cop_x.max() <= result.cop_range[1] + 1e-12
    assert "plausibility:" in result.report()
    # shared/tools/plausibility_check.py reads these fields of solution.json.
    data = json.loads(sol.to_json(tmp_path / "solution.json").read_text())
    for key in ("time", "q", "qd", "qdd", "jerk", "moments", "cop_x", "joint_names"):
        assert key in data, key
    assert {"box_width", "box_height"} <= set(data["task"]) and "height" in data["subject"]
    assert len(data["jerk"]) == len(data["time"]) - 1 and len(data["cop_x"]) == len(data["time"])


def test_the_quick_smoothness_check_agrees_with_the_full_one(paper_solution):
    from liftsim.analysis.plausibility import smoothness

    quick, full = smoothness(paper_solution), check(paper_solution)
    assert quick.turns == full.turns and quick.zigzag == full.zigzag
    assert quick.passed == ("smooth" not in full.failed)
