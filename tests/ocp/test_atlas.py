"""The atlas of solved lifts, starts from it, and the solve's strategy around it."""

import re
from dataclasses import replace

import numpy as np
import pytest
from helpers import paper_runner

from liftsim.errors import InputError
from liftsim.ocp.formulation.motion import sample
from liftsim.ocp.strategy import atlas

RNG = np.random.default_rng(19)


def _lift(name: str, kind: str = "open", **feats: float) -> atlas.AtlasLift:
    base = {"start_x": 0.25, "start_z": 0.08, "end_x": 0.3, "end_z": 0.8, "box_width": 0.17,
            "box_height": 0.17, "load": 0.1, "duration": 2.6, "weakest": 1.0}
    if kind != "none":
        base |= {"table_top": 0.76, "table_edge": 0.19}
    base.update(feats)
    z = np.zeros((3, 5))
    return atlas.AtlasLift(name, base, kind, np.arange(3.0), z, z, z, z[:2])


def test_the_nearest_lifts_come_in_order_of_scaled_distance_and_kind():
    near, far = _lift("near", load=0.12), _lift("far", load=0.3)
    closed, bare = _lift("closed", "closed"), _lift("bare", "none")
    lib = (far, closed, near, bare)
    query = dict(near.features)
    found = atlas.nearest(query, "open", count=3, atlas=lib)
    assert [lift.name for lift, _ in found] == ["near", "far", "closed"]
    assert found[0][1] == pytest.approx(0.0)
    assert found[1][1] == pytest.approx(0.18 / atlas.SCALES["load"])
    # Another kind of table counts, but further away; no table is another space.
    assert found[2][1] == pytest.approx(0.02 / atlas.SCALES["load"] + atlas.KIND_PENALTY)
    assert [lift.name for lift, _ in atlas.nearest(bare.features, "none", 5, lib)] == ["bare"]


def test_features_are_fractions_of_stature_and_body_mass():
    from liftsim.task import Posture, Table, Task

    task = Task(load=8.0, box_width=0.3, box_height=0.3, duration=2.0,
                start=Posture(box_center=(0.45, 0.15)), end=Posture(box_center=(0.55, 1.52)),
                table=Table(front_edge_x=0.35, top_height=1.37))
    f = atlas.features(2.0, 80.0, task, np.array([0.4, 0.2]), np.array([0.6, 1.5]), 0.5)
    assert f["start_x"] == pytest.approx(0.2) and f["end_z"] == pytest.approx(0.75)
    assert f["table_top"] == pytest.approx(1.37 / 2) and f["load"] == pytest.approx(0.1)
    assert f["duration"] == 2.0 and f["weakest"] == 0.5 and set(f) == set(atlas.SCALES)


def test_an_entry_stores_the_start_and_the_jerks_and_reads_back_the_same_motion(tmp_path):
    n, duration = 20, 2.0
    jerk = RNG.normal(0.0, 30.0, (n, 5))
    jerk -= jerk.mean(axis=0)  # keep the motion small; any jerks will do
    time = np.linspace(0.0, duration, n + 1)
    q0 = RNG.uniform(-1, 1, 5)
    feats = dict(_lift("x").features, duration=duration)
    e = atlas.entry("x", "open", feats, np.vstack([q0] * (n + 1)), jerk, digits=12)
    path = tmp_path / "atlas.json"
    path.write_text(__import__("json").dumps({"format": atlas.FORMAT, "lifts": [e]}))
    (lift,) = atlas.lifts(path)
    np.testing.assert_allclose(lift.q[0], q0, atol=1e-6)
    np.testing.assert_allclose(lift.qd[0], 0.0)
    # The nodes follow the exact motion of the stored jerks.
    q, qd, qdd = sample(lift.time, lift.q, lift.qd, lift.qdd, lift.jerk, time[-1:] - 1e-12)
    np.testing.assert_allclose(lift.q[-1], q[0], atol=1e-8)
    np.testing.assert_allclose(lift.jerk, jerk, rtol=1e-10)


def test_the_packaged_atlas_holds_lifts_at_rest_that_start_where_their_features_say():
    lifts = atlas.lifts()
    assert len(lifts) >= 16
    assert {lift.kind for lift in lifts} >= {"none", "open", "closed"}
    for lift in lifts:
        assert set(lift.features) == set(atlas.SCALES) - (
            {"table_top", "table_edge"} if lift.kind == "none" else set())
        np.testing.assert_allclose(lift.qd[0], 0.0)
        # Four digits of the jerk keep the end at rest to well within a guess's needs.
        assert np.abs(lift.qd[-1]).max() < 0.05 and np.abs(lift.qdd[-1]).max() < 0.5


def test_a_start_motion_is_stretched_in_time_and_meets_the_new_end_postures_at_rest():
    n, duration = 30, 2.6
    lift = atlas.lifts()[0]
    q0, q1 = lift.q[0] + 0.1, lift.q[-1] - 0.05
    q, qd, qdd, jerk = atlas.start_motion(lift.time, lift.q, lift.qd, lift.qdd, lift.jerk,
                                          q0, q1, duration, n)
    assert q.shape == (n + 1, 5) and jerk.shape == (n, 5)
    np.testing.assert_allclose(q[0], q0, atol=1e-12)
    np.testing.assert_allclose(q[-1], q1, atol=2e-3)  # the stored end, integrated, plus the bend
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=0.05)
    # Halfway through, the motion is the stored one's halfway posture, bent by half the change.
    t_half = lift.time[-1] / 2
    mid = sample(lift.time, lift.q, lift.qd, lift.qdd, lift.jerk, np.array([t_half]))[0][0]
    np.testing.assert_allclose(q[n // 2], mid + 0.1 + 0.5 * (-0.05 - 0.1), atol=1e-9)


def test_the_default_solve_starts_from_the_atlas_and_meets_the_task(paper_solution):
    origin = paper_solution.extra["warm_start"]
    assert origin["from"] == "atlas" and origin["used"] and origin["tried"][0] == origin["name"]
    assert paper_solution.stages[0].name == "warm"
    assert max(paper_solution.violations.values()) <= 1e-6


@pytest.mark.parametrize("jerk_weight", [pytest.param(30.0, marks=pytest.mark.xfail(
    strict=False, reason="issue 19: at jerk weight 30 the atlas start (lifts built at 100) "
    "lands 1.04 % above the cold path's optimum on the paper lift (0.9460 against 0.9363 "
    "with the polished atlas; 2.5 % before it)")),
    100.0])
def test_the_cold_path_reaches_the_atlas_optimum_within_a_percent(paper_solution, jerk_weight):
    """Without the atlas (coarse grid, then the full one) the paper lift lands no lower than 1 %."""
    from liftsim.ocp.strategy.solve import solve
    from liftsim.scenario import load_scenario

    sc = load_scenario("paper_lift")
    options = replace(sc.options, jerk_weight=jerk_weight)
    if jerk_weight != sc.options.jerk_weight:
        paper_solution = solve(sc.subject, sc.task, options)
    cold = solve(sc.subject, sc.task, replace(options, atlas_starts=0))
    assert cold.success, cold.summary()
    assert not any(s.name == "warm" and s is cold.stages[0] for s in cold.stages)
    atlas_objective = paper_solution.extra["criterion"]["objective"]
    cold_objective = cold.extra["criterion"]["objective"]
    print(f"atlas {atlas_objective:.5f} in {paper_solution.iterations} iterations; "
          f"cold {cold_objective:.5f} in {cold.iterations}")
    assert atlas_objective <= cold_objective * 1.01
    np.testing.assert_allclose(cold.q[[0, -1]], paper_solution.q[[0, -1]], atol=1e-9)


def test_an_unknown_guess_name_is_refused():
    from liftsim.ocp.strategy.solve import solve
    from liftsim.scenario import load_scenario

    sc = load_scenario("paper_lift")
    with pytest.raises(InputError, match="initial_guess"):
        solve(sc.subject, sc.task, sc.options, initial_guess="nearest")


def test_warm_stages_stop_at_their_budget_and_the_next_start_is_tried(monkeypatch):
    from liftsim.ocp.strategy import solve as solve_module
    from liftsim.ocp.strategy import warm
    from liftsim.scenario import load_scenario

    monkeypatch.setattr(warm, "warm_iteration_budget", lambda intervals: 2)
    sc = load_scenario("paper_lift")
    sol = solve_module.solve(sc.subject, sc.task, replace(sc.options, intervals=12))
    warm = [s for s in sol.stages if s.name == "warm"]
    # Each budget holds, restoration included (fatrop kept its options).
    assert len(warm) >= 2 and all(s.iterations <= 3 for s in warm[:2]), sol.stages
    assert len(sol.extra["warm_start"]["tried"]) == sc.options.atlas_starts
    assert sol.success, sol.summary()  # the coarse and cold stages take over


@pytest.mark.parametrize("duration", [1.5])
def test_a_lift_too_fast_to_keep_balance_is_infeasible_by_the_balance_rule(duration):
    """The paper lift in 1.5 s solves only without the balance rule (issue 19)."""
    from liftsim.ocp.strategy.solve import solve
    from liftsim.scenario import load_scenario

    sc = load_scenario("paper_lift")
    sol = solve(sc.subject, replace(sc.task, duration=duration), replace(sc.options, intervals=30))
    assert sol.status == "infeasible" and not sol.success
    assert sol.blocking == "balance.stability", sol.message
    assert "without balance.stability the lift solves" in sol.message
    assert sol.violations["balance.stability"] > 1e-3
    # Every other rule holds on the motion it found.
    others = {k: v for k, v in sol.violations.items()
              if k not in ("balance.stability", "bounds") and not k.startswith("transcription")}
    assert max(others.values()) <= 1e-6, others


def test_a_heavy_lift_too_fast_for_balance_and_strength_names_both():
    """d088-short (20 kg onto a 1 m table in 1.2 s): it solves without balance and
    strength together, never without either alone, and the answer says so."""
    from liftsim.ocp.strategy.solve import solve
    from liftsim.options import Options
    from liftsim.sweep.population import population

    draw = next(d for d in population(19, 89) if d.id == "d088-short")
    sol = solve(draw.subject(), draw.task(), Options(lift_time_ladder=False))
    assert sol.status == "infeasible", sol.message
    assert "without balance.stability and kinetic.strength the lift solves" in sol.message
    assert sol.blocking in ("balance.stability", "kinetic.strength")
    assert sol.violations[sol.blocking] > 1e-3
    others = {k: v for k, v in sol.violations.items()
              if k not in ("balance.stability", "kinetic.strength", "bounds")
              and not k.startswith("transcription")}
    assert max(others.values()) <= 1e-6, others


def test_joint_families_follow_the_single_ones_and_only_with_their_rules_on(monkeypatch):
    from types import SimpleNamespace

    from liftsim.ocp.strategy import diagnosis
    from liftsim.options import Constraints, Options

    monkeypatch.setattr(diagnosis, "violations", lambda failed, params: {})

    def families(constraints: Constraints) -> list[tuple[str, ...]]:
        run = SimpleNamespace(options=Options(constraints=constraints), params=None)
        return diagnosis.suspects(run, None)

    assert families(Constraints()) == [("balance.stability",), ("kinetic.strength",),
                                       diagnosis.BALANCE_AND_STRENGTH, diagnosis.JOINT_FAMILY]
    assert diagnosis.BALANCE_AND_STRENGTH not in families(Constraints().without("strength"))
    no_balance = families(Constraints().without("stability"))
    assert not any("balance.stability" in f for f in no_balance)


@pytest.mark.parametrize(("limit", "reserved"), [(10.0, 4.0), (2.0, 0.0), (None, None)])
def test_the_search_leaves_the_diagnosis_its_share_of_the_time_limit(monkeypatch, limit,
                                                                     reserved):
    """A task no start solves still gets its blocking rule named in time (issue 19)."""
    import time

    from liftsim.ocp.strategy import search as search_module
    from liftsim.ocp.strategy import solve as solve_module
    from liftsim.scenario import load_scenario

    seen = {}
    search = search_module._search

    def spy(run, *args):
        seen["left"] = None if run.deadline is None else run.deadline - time.perf_counter()
        seen["run"] = run
        return search(run, *args)

    monkeypatch.setattr(search_module, "_search", spy)
    sc = load_scenario("paper_lift")
    t0 = time.perf_counter()
    sol = solve_module.solve(sc.subject, sc.task, replace(sc.options, intervals=12,
                                                         time_limit=limit))
    assert sol.success, sol.summary()
    if limit is None:
        assert seen["left"] is None and seen["run"].deadline is None
        return
    # The search's deadline is the reserve earlier than the solve's (a 2 s limit
    # is too short to split); the solve's holds again after the search.
    assert limit - reserved - 1.0 < seen["left"] <= limit - reserved
    assert seen["run"].deadline == pytest.approx(t0 + limit, abs=1.0)


def test_a_task_whose_diagnosis_finds_nothing_says_what_was_tried(monkeypatch):
    from liftsim.ocp.strategy import solve as solve_module
    from liftsim.ocp.strategy import warm
    from liftsim.scenario import load_scenario

    # Every start (the diagnosis's included) gets one iteration: nothing solves.
    monkeypatch.setattr(warm, "warm_iteration_budget", lambda intervals: 1)
    monkeypatch.setattr(warm, "MORE_BUDGETS", 0)
    sc = load_scenario("paper_lift")
    options = replace(sc.options, intervals=12, coarse_intervals=0, max_iterations=1)
    sol = solve_module.solve(sc.subject, sc.task, options)
    assert not sol.success
    assert sol.stages[-1].name == "unsolved"
    assert "nor did it solve without balance.stability" in sol.message, sol.message
    assert "kinetic.strength" in sol.message


def test_starts_that_cut_the_table_rank_behind_a_farther_one_that_does_not(paper_solution):
    """The ranking of atlas starts: distance plus 100 x the start's violation (issue 19)."""
    from liftsim.ocp.formulation.motion import minimum_jerk
    from liftsim.ocp.strategy import starts
    from liftsim.ocp.strategy.warm import structure_for

    dynamics, run = paper_runner()
    s = paper_solution
    solved = atlas.AtlasLift("solved", {}, "open", s.time, s.q, s.qd, s.qdd, s.jerk)
    time, q, qd, qdd, jerk = minimum_jerk(run.q0, run.q1, run.task.duration, 50)
    straight = atlas.AtlasLift("straight", {}, "open", time, q, qd, qdd, jerk)
    problem = run.problem(dynamics, structure_for(run.options, run.task, run.subject, "modes"))
    ranked = starts.ranked(run, problem, [(straight, 2.0), (solved, 2.5)])
    by_name = {lift.name: (d, v) for lift, d, v in ranked}
    # The solved motion breaks no rule beyond the contact tolerance it was solved with
    # (the box may rest that deep in a surface); the straight one goes through the slab.
    assert by_name["solved"][1] <= run.options.contact_tolerance
    assert by_name["straight"][1] > 0.05
    assert [lift.name for lift, _, _ in ranked] == ["solved", "straight"]
    merits = [d + starts.START_VIOLATION_WEIGHT * v for _, d, v in ranked]
    assert merits == sorted(merits)


def test_the_atlas_starts_tried_are_the_best_ranked_of_the_nearest(paper_solution):
    from liftsim.ocp.strategy import starts
    from liftsim.ocp.strategy.warm import structure_for

    dynamics, run = paper_runner()
    nearest = starts.nearest_lifts(run.subject, run.task, dynamics, run.q0, run.q1,
                                   starts.SCREENED_STARTS)
    problem = run.problem(dynamics, structure_for(run.options, run.task, run.subject, "modes"))
    ranked = starts.ranked(run, problem, nearest)
    assert sorted(lift.name for lift, _, _ in ranked) == sorted(lift.name for lift, _ in nearest)
    assert all(v >= 0 for _, _, v in ranked)
    origin = paper_solution.extra["warm_start"]
    assert origin["tried"][0] == ranked[0][0].name
    assert origin["start_violation"] == pytest.approx(ranked[0][2], abs=1e-4)


def test_the_atlas_grid_lifts_are_the_tasks_the_builder_describes():
    """A rebuild solves the same grid lifts again: their stored features are their tasks'."""
    from liftsim.body.dynamics import dynamics_for
    from liftsim.body.model import POINT_INDEX, model_for
    from liftsim.body.posture import end_postures
    from liftsim.ocp.formulation.preflight import points_at_rest
    from liftsim.options import Options
    from liftsim.sweep.atlas_build import grid

    stored = {lift.name: lift for lift in atlas.lifts()}
    lifts = grid()
    assert len(lifts) == 16 and all(g.id in stored for g in lifts)
    # every other lift is a population draw of the builder's seed
    names = {g.id for g in lifts}
    assert all(name in names or re.fullmatch(r"d\d{3}", name) for name in stored)
    for g in lifts:
        subject, task = g.subject(), g.task()
        dyn = dynamics_for(model_for(subject, task))
        q0, q1 = end_postures(subject, task, dyn, Options().contact_tolerance)
        boxes = [points_at_rest(dyn, q)[:, POINT_INDEX["grip"]] for q in (q0, q1)]
        found = atlas.features(g.height, g.mass, task, *boxes)
        kept = stored[g.id]
        assert kept.kind == atlas.table_kind(task.table)
        assert set(found) == set(kept.features)
        for key, value in kept.features.items():
            assert found[key] == pytest.approx(value, abs=1e-5), (g.id, key)


def test_a_start_still_converging_gets_more_budgets_only_after_the_other_starts_failed(
        monkeypatch):
    """More budgets go to the start nearest feasibility, once no start solved (issue 19)."""
    from types import SimpleNamespace

    from liftsim.ocp.strategy import search as search_module

    dynamics, run = paper_runner()
    violations = iter([0.3, 0.05, 0.2, 0.5])
    tried, continued = [], []

    def first_budgets(run, dynamics, lifts, wanted=1):
        for lift in lifts:
            assert not continued
            tried.append(lift.name)
            v = next(violations)
            yield lift, SimpleNamespace(success=False, still_converging=v < 0.4, lift=lift.name,
                                        violation=lambda params, v=v: v)

    def finished(run, stage):
        continued.append(stage.lift)
        return SimpleNamespace(success=True, still_converging=False)

    monkeypatch.setattr(search_module.parallel_starts, "first_budgets", first_budgets)
    monkeypatch.setattr(search_module, "finished", finished)
    stage, origin = search_module._from_atlas(run, dynamics, 4)
    assert len(tried) == 4 and continued == [tried[1]]
    assert stage.success and origin["name"] == tried[1] and origin["continued"]
    assert origin["tried"] == tried


@pytest.mark.parametrize(("best_of", "expected"), [(1, 0), (2, 2), (4, 2)])
def test_best_of_keeps_the_lowest_optimum_of_that_many_starts_that_solve(monkeypatch, best_of,
                                                                         expected):
    """atlas_best_of: starts go on after a success, and the lowest optimum is kept."""
    from types import SimpleNamespace

    from liftsim.ocp.strategy import search as search_module

    dynamics, run = paper_runner()
    run.options = replace(run.options, atlas_best_of=best_of)
    # Four starts: solved at 1.5, failed, solved at 1.1, solved at 1.3.
    outcomes = iter([1.5, None, 1.1, 1.3])
    tried = []

    def first_budgets(run, dynamics, lifts, wanted=1):
        for lift in lifts:
            tried.append(lift.name)
            objective = next(outcomes)
            yield lift, SimpleNamespace(success=objective is not None, still_converging=False,
                                        stats=SimpleNamespace(objective=objective),
                                        violation=lambda params: 1.0)

    monkeypatch.setattr(search_module.parallel_starts, "first_budgets", first_budgets)
    monkeypatch.setattr(search_module, "finished", lambda run, stage, more=None: stage)
    stage, origin = search_module._from_atlas(run, dynamics, 4)
    assert stage.success
    assert origin["name"] == tried[expected] and origin["used"]
    # Starts stop once best_of have solved (the fourth is never needed for 2).
    assert origin["tried"] == tried and len(tried) == {1: 1, 2: 3, 4: 4}[best_of]
    assert stage.stats.objective == min(o for o in [1.5, None, 1.1, 1.3][:len(tried)] if o)


def test_best_of_is_checked():
    from liftsim.options import Options

    with pytest.raises(InputError, match="atlas_best_of"):
        Options(atlas_best_of=0)
