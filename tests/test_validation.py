"""Strict input types at the Python boundary, and messages with plain numbers."""

from __future__ import annotations

import copy
import json
from dataclasses import replace

import numpy as np
import pytest
import tomllib
from helpers import PAPER_TOML

from liftsim.errors import InputError
from liftsim.ocp.strategy.solve import solve
from liftsim.options import Constraints, Options
from liftsim.scenario import load_scenario, scenario_from_dict
from liftsim.subject import Subject
from liftsim.task import Posture, Table, Task, check_layout

START, END = Posture(box_center=(0.45, 0.15)), Posture(box_center=(0.55, 1.0))


def task(**changes) -> Task:
    values = dict(load=8.0, box_width=0.3, box_height=0.3, duration=2.0, start=START, end=END)
    return Task(**(values | changes))


BAD = {
    "subject-height-bool": (lambda: Subject(height=True), "subject.height"),
    "subject-mass-string": (lambda: Subject(mass="96.8"), "subject.mass"),
    "subject-mass-none": (lambda: Subject(mass=None), "subject.mass"),
    "multiplier-string": (lambda: Subject(strength_multiplier={"knee": "0.5"}),
                          "subject.strength_multiplier.knee"),
    "multiplier-bool-list": (lambda: Subject(strength_multiplier=[1, 1, True, 1, 1]),
                             "subject.strength_multiplier.hip"),
    "rom-string": (lambda: Subject(rom_upper_deg="135"), "subject.rom_upper_deg"),
    "strength-model-unknown-key": (lambda: Subject(strength_model={"kind": "constant", "x": 1}),
                                   "subject.strength_model.x"),
    "strength-model-kind-list": (lambda: Subject(strength_model={"kind": ["constant"]}),
                                 "subject.strength_model.kind"),
    "task-load-bool": (lambda: task(load=True), "task.load"),
    "task-width-string": (lambda: task(box_width="0.3"), "task.box_width"),
    "task-edge-clearance-range": (lambda: task(edge_clearance=0.6), "task.edge_clearance"),
    "task-edge-clearance-bool": (lambda: task(edge_clearance=True), "task.edge_clearance"),
    "task-platform-negative": (lambda: task(platform_height=-0.1), "task.platform_height"),
    "task-start-dict": (lambda: task(start={"box_center": [0.4, 0.2]}), "task.start"),
    "posture-string-angle": (lambda: Posture(segment_angles_deg=[90, 90, 90, "0", 0]),
                             "posture.segment_angles_deg"),
    "posture-bool": (lambda: Posture(box_center=(0.4, False)), "posture.box_center"),
    "posture-3-vector": (lambda: Posture(box_center=np.zeros(3)), "posture.box_center"),
    "table-edge-string": (lambda: Table(front_edge_x="0.4", top_height=1.0),
                          "task.table.front_edge_x"),
    "table-open-below-int": (lambda: Table(front_edge_x=0.4, top_height=1.0, open_below=1),
                             "task.table.open_below"),
    "options-continuation-string": (lambda: Options(continuation="no"), "options.continuation"),
    "options-intervals-float": (lambda: Options(intervals=10.0), "options.intervals"),
    "options-intervals-bool": (lambda: Options(intervals=True), "options.intervals"),
    "options-criterion-list": (lambda: Options(criterion=["effort"]), "options.criterion"),
    "options-tolerance-string": (lambda: Options(tolerance="1e-8"), "options.tolerance"),
    "constraints-int": (lambda: Constraints(strength=1), "options.constraints.strength"),
    "solve-subject-string": (lambda: solve("subject", task()), "subject"),
    "solve-task-dict": (lambda: solve(Subject(), {"load": 8}), "task"),
    "solve-options-dict": (lambda: solve(Subject(), task(), {"intervals": 10}), "options"),
    "solve-progress-string": (lambda: solve(Subject(), task(), None, "print"), "progress"),
    "solve-guess-dict": (lambda: solve(Subject(), task(), initial_guess={}), "initial_guess"),
}


@pytest.mark.parametrize("name", BAD)
def test_bad_python_input_names_its_field(name):
    make, field = BAD[name]
    with pytest.raises(InputError) as info:
        make()
    assert info.value.field == field
    assert "\n" not in str(info.value)


def test_numpy_numbers_are_numbers_and_messages_show_plain_ones():
    assert Subject(height=np.float64(1.7), mass=np.int64(70)).mass == 70
    with pytest.raises(InputError) as info:
        Posture(box_center=np.array([0.45, 9.0]))
    assert "np.float64" not in str(info.value) and "9.0" in str(info.value)
    error = InputError("x", (np.float64(0.45), np.float64(0.05)), "anything")
    assert error.value == (0.45, 0.05) and "(0.45, 0.05)" in str(error)


def test_long_values_are_cut_to_keep_one_line():
    error = InputError("x", list(range(10_000)), "short")
    assert len(str(error)) < 300 and str(error).endswith("accepted short")


@pytest.mark.parametrize("height", [1.5, 1.8, 2.1])
def test_table_edge_must_be_in_front_of_the_toes(height):
    toe = 0.75 * 0.152 * height  # ankle at 25 % of the foot's length from the heel
    check_layout(task(table=Table(front_edge_x=toe + 0.01, top_height=1.0)), height)
    with pytest.raises(InputError) as info:
        check_layout(task(table=Table(front_edge_x=toe - 0.01, top_height=1.0)), height)
    assert info.value.field == "task.table.front_edge_x"
    assert f"{toe:.3f}" in info.value.accepted


def test_a_low_box_must_be_in_front_of_the_toes():
    toe, ankle = 0.75 * 0.152 * 1.8, 0.039 * 1.8
    check_layout(task(start=Posture(box_center=(toe + 0.16, 0.15))), 1.8)  # width 0.3
    check_layout(task(start=Posture(box_center=(toe, ankle + 0.16))), 1.8)  # above the feet
    with pytest.raises(InputError) as info:
        check_layout(task(start=Posture(box_center=(toe + 0.14, 0.15))), 1.8)
    assert info.value.field == "task.start.box_center"


def test_binary_or_folder_csv_is_named_as_the_measured_path(tmp_path):
    from liftsim.analysis.measured import load_measured_csv

    (tmp_path / "m.csv").write_bytes(bytes(range(256)))
    for path in (tmp_path / "m.csv", tmp_path):
        with pytest.raises(InputError) as info:
            load_measured_csv(path)
        assert info.value.field == "measured.path"


def test_a_box_beyond_the_stretched_chain_is_out_of_reach():
    # Chain from the ankle to the grip: 1.8 m x (0.246 + 0.245 + 0.288 + 0.186 + 0.146 + 0.054)
    reach = 1.8 * 1.165
    ankle = 0.039 * 1.8
    check_layout(task(end=Posture(box_center=(reach - 0.01, ankle))), 1.8)
    with pytest.raises(InputError) as info:
        check_layout(task(end=Posture(box_center=(reach + 0.01, ankle))), 1.8)
    assert info.value.field == "task.end.box_center"


@pytest.fixture(scope="module")
def small_solution():
    """The paper's lift at 4 intervals (seconds)."""
    sc = load_scenario("paper_lift")
    return solve(sc.subject, sc.task, replace(sc.options, intervals=4))


def test_solution_files_are_written_together_and_stale_temporaries_removed(tmp_path,
                                                                            small_solution):
    sol = small_solution
    out = tmp_path / "out"
    out.mkdir()
    (out / ".tmp-99999999").mkdir()  # a writer that died (no such pid)
    (out / ".solution.json.99999999.tmp").write_text("half")
    (out / "keep.txt").write_text("mine")
    json_path, csv_path = sol.write_files(out)
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt", "solution.csv", "solution.json"]
    again = type(sol).from_json(json_path)
    np.testing.assert_array_equal(again.q, sol.q)
    assert len(csv_path.read_text().splitlines()) == len(sol.time) + 1


#: Values of every wrong kind, put in turn into every field of a scenario.
WRONG_VALUES = [True, "x", "1.0", None, [], {}, [1, 2], [1.0] * 5, float("nan"), float("inf"),
                -1e300, 1e300, -1, 10**30, {"a": 1}, [[1]], [True] * 5, ["a"] * 2]


def _fields(data: dict, prefix: tuple = ()):
    for key, value in data.items():
        yield (*prefix, key)
        if isinstance(value, dict):
            yield from _fields(value, (*prefix, key))
        elif isinstance(value, list):
            yield from ((*prefix, key, k) for k in range(len(value)))


def test_no_wrong_value_in_any_field_escapes_as_another_error():
    base = tomllib.loads(PAPER_TOML.read_text())
    base["subject"].update(strength_model={"kind": "anderson2007", "floor": 0.1},
                           strength_multiplier={"knee": 1.0}, rom_lower_deg=[-50, 0, -30, -60, 0])
    base["options"].update(constraints={"strength": True}, criterion="effort")
    paths = list(_fields(base))
    assert len(paths) > 30
    rejected = 0
    for path in paths:
        for value in WRONG_VALUES:
            data = copy.deepcopy(base)
            node = data
            for key in path[:-1]:
                node = node[key]
            node[path[-1]] = value
            try:
                scenario = scenario_from_dict(data)
                check_layout(scenario.task, scenario.subject.height)
            except InputError as exc:
                rejected += 1
                assert "\n" not in str(exc)
    assert rejected > 0.8 * len(paths) * len(WRONG_VALUES)


def test_no_wrong_value_in_a_solution_file_escapes_as_another_error(small_solution):
    from liftsim.solution import Solution

    base = json.loads(json.dumps(small_solution.to_dict()))
    for key in list(base):
        variants = [{**base, key: value} for value in WRONG_VALUES]
        variants.append({k: v for k, v in base.items() if k != key})
        for data in variants:
            try:
                sol = Solution.from_dict(data)
                # what view and plot read
                sol.summary(), sol.report(), sol.max_violation, sol.name, sol.dense(2)
            except InputError as exc:
                assert "\n" not in str(exc)
