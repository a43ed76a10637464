"""The OCP's "believable lift" rules on densely sampled motions: body, balance, smoothness.

The geometry here is recomputed from the model points, independently of
:mod:`liftsim.ocp.formulation.rules`: the box rectangle's signed distance to dense points
on each obstacle's core segment, the radii the shared plausibility checker uses
(head 0.055 H with its centre 0.065 H below the vertex, trunk 0.05 H, thigh
0.04 H, shin 0.03 H).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import PAPER_TOML

from liftsim.analysis.balance import support
from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import POINT_INDEX, load_model
from liftsim.options import Constraints

DENSE = 20
RADII = {"head": 0.055, "trunk": 0.05, "thigh": 0.04, "shin": 0.03}
ENDS = {"trunk": ("hip", "shoulder"), "thigh": ("knee", "hip"), "shin": ("ankle", "knee")}
BODY_TOLERANCE = 0.01  # [m] the allowance between the enforced instants


def box_sdf(p: np.ndarray, centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance of points (n, k, 2) from boxes centred at (n, 2) [m]."""
    d = np.abs(p - centre[:, None, :]) - half
    return np.linalg.norm(np.maximum(d, 0.0), axis=-1) + np.minimum(d.max(axis=-1), 0.0)


def clearances(sol, per_interval: int = DENSE) -> dict[str, np.ndarray]:
    """Box-to-obstacle clearance at dense instants, per obstacle [m] (negative: inside)."""
    dense = sol.dense(per_interval=per_interval)
    pts = dense["points"][[0, 2]]  # (2, n, points)
    xy = {name: pts[:, :, i].T for name, i in POINT_INDEX.items()}
    H = sol.subject.height
    half = np.array([sol.task.box_width / 2, sol.task.box_height / 2])
    centre = dense["box_center"]
    axis = xy["head"] - xy["hip"]
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    out = {"head": box_sdf((xy["head"] - 0.065 * H * axis)[:, None, :], centre, half)[:, 0]
           - RADII["head"] * H}
    u = np.linspace(0.0, 1.0, 201)[None, :, None]
    for name, (a, b) in ENDS.items():
        seg = xy[a][:, None, :] + u * (xy[b] - xy[a])[:, None, :]
        out[name] = box_sdf(seg, centre, half).min(axis=1) - RADII[name] * H
    return out


def turning_points(x: np.ndarray, amplitude: float = 3.0) -> int:
    """Interior turning points of a curve, counting only reversals of more than ``amplitude``."""
    count, ref, trend = 0, x[0], 0
    for v in x[1:]:
        if trend == 0:
            if abs(v - ref) > amplitude:
                trend, ref = (1 if v > ref else -1), v
        elif (v - ref) * trend > 0:
            ref = v
        elif abs(v - ref) > amplitude:
            count, trend, ref = count + 1, -trend, v
    return count


def zigzag(moments: np.ndarray) -> float:
    """Share of interior nodes where a moment's second difference flips sign, mean of joints."""
    d2 = np.diff(moments, 2, axis=0)
    return float((np.sign(d2[1:]) * np.sign(d2[:-1]) < 0).mean(axis=0).mean())


@pytest.fixture(scope="module")
def smooth_solution():
    """The paper's constraint set with strong smoothing weights (a short solve)."""
    from liftsim.ocp.strategy.solve import solve
    from liftsim.scenario import load_scenario

    sc = load_scenario(PAPER_TOML)
    # The criterion's own answer, not the smoother's (which raises both weights).
    options = replace(sc.options, constraints=Constraints.paper(), jerk_weight=0.01,
                      jerk_change_weight=30.0, raise_smoothing=False)
    return solve(sc.subject, sc.task, options)


def test_defaults_keep_the_box_out_of_the_body(paper_solution):
    sol = paper_solution
    assert sol.options.constraints.box_head and sol.options.constraints.box_shin
    worst = {k: float(v.min()) for k, v in clearances(sol).items()}
    print("box clearance [cm]:", {k: round(100 * v, 2) for k, v in worst.items()})
    assert min(worst.values()) >= -BODY_TOLERANCE, worst
    # At the enforced instants (nodes and midpoints) the rule holds to the solver's tolerance.
    nodes = {k: v.min() for k, v in clearances(sol, per_interval=2).items()}
    assert min(nodes.values()) >= -1e-6, nodes


def test_the_paper_set_lets_the_box_pass_through_the_body():
    """Without the body obstacles the box goes through thighs or trunk: the rule matters."""
    from liftsim.ocp.strategy.solve import solve
    from liftsim.scenario import load_scenario

    sc = load_scenario(PAPER_TOML)
    sol = solve(sc.subject, sc.task, replace(sc.options, constraints=Constraints.paper()))
    assert not sol.options.constraints.stability and not sol.options.constraints.box_thigh
    worst = min(float(v.min()) for v in clearances(sol).values())
    print(f"paper set: deepest box overlap with the body {-100 * worst:.1f} cm")
    assert worst < -0.05


def test_defaults_keep_the_centre_of_pressure_on_the_feet(paper_solution):
    sol = paper_solution
    assert sol.options.constraints.stability
    dyn = dynamics_for(load_model(sol.subject.height, sol.subject.mass))
    heel, toe = support(dyn)
    margin = sol.options.stability_margin
    # The OCP keeps the margin at nodes and midpoints, the fixed ends excepted.
    h = sol.time[1] - sol.time[0]
    inner = np.concatenate([sol.time[1:-1], sol.time[:-1] + h / 2])
    cop = sol.sample(inner)["cop_x"]
    assert cop.min() >= heel + margin - 1e-6 and cop.max() <= toe - margin + 1e-6
    # Everywhere, end postures included, the CoP stays on the feet.
    dense = sol.dense(per_interval=DENSE)["cop_x"]
    print(f"CoP {dense.min():.3f}..{dense.max():.3f} m, feet {heel:.3f}..{toe:.3f} m")
    assert dense.min() >= heel - 1e-6 and dense.max() <= toe + 1e-6


@pytest.fixture(scope="module")
def pure_solution():
    """The paper's constraint set and pure criterion (no smoothing)."""
    from liftsim.ocp.strategy.solve import solve
    from liftsim.scenario import load_scenario

    sc = load_scenario(PAPER_TOML)
    options = replace(sc.options, constraints=Constraints.paper(), jerk_weight=0.0,
                      jerk_change_weight=0.0, box_path_weight=0.0)
    return solve(sc.subject, sc.task, options)


def _turns(sol) -> list[int]:
    dense = sol.dense(per_interval=10)
    return [turning_points(np.degrees(dense["q"][:, j])) for j in range(5)]


@pytest.mark.parametrize("fixture", ["paper_solution", "paper_no_table_solution"])
def test_defaults_turn_each_joint_at_most_twice_without_zigzag(fixture, request, pure_solution):
    """The default jerk weight gives a smooth lift: <= 2 turns of > 3 deg per joint, no zig-zag."""
    sol = request.getfixturevalue(fixture)
    assert sol.success, sol.summary()
    assert sol.extra["criterion"]["jerk_weight"] == sol.options.jerk_weight > 0
    turns, share = _turns(sol), zigzag(sol.moments)
    pure_turns, pure_share = _turns(pure_solution), zigzag(pure_solution.moments)
    print(f"{fixture}: turning points {turns} (pure criterion {pure_turns}), zig-zag share "
          f"{share:.2f} ({pure_share:.2f}), effort {sol.effort:.4f}")
    assert max(turns) <= 2, turns
    assert share <= 0.25 and share < pure_share


def test_the_jerk_change_weight_damps_the_zigzag(smooth_solution, pure_solution):
    """The jerk-change weight alone also removes the node-to-node zig-zag and the arms' swinging."""
    assert smooth_solution.success, smooth_solution.summary()
    turns, pure_turns = _turns(smooth_solution), _turns(pure_solution)
    share, pure_share = zigzag(smooth_solution.moments), zigzag(pure_solution.moments)
    print(f"turning points {turns} (pure criterion {pure_turns}), zig-zag share {share:.2f} "
          f"({pure_share:.2f}), effort {smooth_solution.effort:.4f} ({pure_solution.effort:.4f})")
    assert share <= 0.25 and share < pure_share
    assert max(turns[3:]) <= 2  # shoulder and elbow
    assert sum(turns) < sum(pure_turns)
    assert smooth_solution.extra["criterion"]["jerk_change_weight"] == 30.0


def test_the_pure_criterion_is_one_switch_away(smooth_solution, pure_solution):
    """Both weights zero give the paper's criterion: the objective is the effort."""
    sol = pure_solution
    crit = sol.extra["criterion"]
    assert crit["objective"] == pytest.approx(sol.effort, rel=1e-12)
    # Smoothing costs effort: the pure criterion's optimum has the lower effort.
    assert sol.effort <= smooth_solution.effort


def test_the_pure_criterion_skips_the_coarse_first_pass(pure_solution):
    # Without smoothing the coarse motion led to higher optima (Options.coarse_intervals).
    assert not any(s.name.startswith("coarse-") for s in pure_solution.stages)
