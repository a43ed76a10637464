"""The workbench's design form: worker percentiles, the scenario it makes, its TOML file."""

from __future__ import annotations

import sys

import pytest

from liftsim.app.design import (
    BODY_MASS,
    at_percentile,
    design_from_toml,
    scenario_dict,
    scenario_toml,
    to_scenario,
)
from liftsim.errors import InputError
from liftsim.scenario import load_scenario
from liftsim.sweep.population import STATURE

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def _design(**changes):
    design = {
        "name": "bench", "worker": {"sex": "male", "by": "measure", "height": 1.8, "mass": 96.8},
        "load": 8.86, "box_width": 0.3, "box_height": 0.3, "duration": 2.6, "intervals": 50,
        "table": {"present": True, "top_height": 1.37, "front_edge_x": 0.35, "open_below": True},
        "start": {"x": 0.45, "z": 0.15}, "end": {"on_table": True, "inset": 0.05},
    }
    design.update(changes)
    return design


@pytest.mark.parametrize("sex", ["female", "male"])
def test_percentiles_meet_the_survey_figures(sex):
    for k, p in enumerate((5.0, 50.0, 95.0)):
        height, mass = at_percentile(sex, p)
        assert height == pytest.approx(STATURE[sex][k], abs=1e-4)
        assert mass == pytest.approx(BODY_MASS[sex][k], abs=0.01)
    # Between them the figures grow with the percentile.
    heights = [at_percentile(sex, p)[0] for p in (5, 25, 50, 75, 95)]
    assert heights == sorted(heights) and len(set(heights)) == 5


@pytest.mark.parametrize("sex, percentile, field", [
    ("female", 2.0, "worker.percentile"), ("male", 99.0, "worker.percentile"),
    ("other", 50.0, "worker.sex")])
def test_percentile_outside_the_survey_is_refused(sex, percentile, field):
    with pytest.raises(InputError) as err:
        at_percentile(sex, percentile)
    assert err.value.field == field


def test_the_box_ends_resting_on_the_table():
    data = scenario_dict(_design())
    # Rear edge 0.05 m past the 0.35 m edge, bottom on the 1.37 m top: the paper's lift.
    assert data["task"]["end"]["box_center"] == pytest.approx([0.55, 1.52])
    paper = load_scenario("paper_lift")
    assert to_scenario(_design()).task == paper.task
    assert to_scenario(_design()).subject == paper.subject


@pytest.mark.parametrize("changes, field, words", [
    ({"load": 70.0}, "task.load", "[0, 60] kg"),
    ({"load": ""}, "task.load", "a number"),
    ({"worker": {"sex": "male", "by": "measure", "height": 2.6, "mass": 80}}, "subject.height",
     "[1, 2.3] m"),
    ({"table": {"present": True, "top_height": 3.0, "front_edge_x": 0.35}},
     "task.table.top_height", "[0.05, 2.5] m"),
    ({"table": {"present": True, "top_height": 1.0, "front_edge_x": 0.05}},
     "task.table.front_edge_x", "in front of the subject's toes"),
    ({"start": {"x": 0.1, "z": 0.15}}, "task.start.box_center", "clear of the feet"),
    ({"intervals": 2}, "options.intervals", "an integer in [4, 1000]"),
])
def test_bad_input_names_its_field(changes, field, words):
    with pytest.raises(InputError) as err:
        to_scenario(_design(**changes))
    assert err.value.field == field
    assert words in str(err.value)


def test_toml_reads_back_to_the_same_scenario(tmp_path):
    design = _design(worker={"sex": "female", "by": "percentile", "percentile": 30.0},
                     load=12.5, base={"subject": {"strength_multiplier": {"knee": 0.5}},
                                      "options": {"criterion": "torque"}})
    scenario = to_scenario(design)
    path = tmp_path / "bench.toml"
    path.write_text(scenario_toml(scenario_dict(design), "a comment\nover two lines"))
    again = load_scenario(path)
    assert again.subject == scenario.subject and again.task == scenario.task
    assert again.options == scenario.options
    assert again.subject.strength_multiplier.knee == 0.5
    assert again.options.criterion == "torque"


def test_a_loaded_file_becomes_the_same_design():
    paper = load_scenario("paper_lift")
    text = (load_scenario.__globals__["scenario_file"]("paper_lift")).read_text()
    design = design_from_toml(text)
    assert design["end"]["on_table"] and design["end"]["inset"] == pytest.approx(0.05)
    assert design["worker"] == {"sex": "male", "by": "measure", "height": 1.8, "mass": 96.8,
                                "percentile": 50.0}
    scenario = to_scenario(design)
    assert scenario.task == paper.task and scenario.subject == paper.subject
    assert scenario.options == paper.options


def test_a_bad_file_is_refused_with_its_field():
    with pytest.raises(InputError) as err:
        design_from_toml("[task]\nload = 99\n")
    assert err.value.field.startswith("task")
    with pytest.raises(InputError) as err:
        design_from_toml("not = [toml")
    assert err.value.field == "scenario"


def test_postures_given_as_angles_load_as_the_box_positions_they_hold():
    from liftsim.body.angles import joint_to_segment_deg
    from liftsim.body.dynamics import dynamics_for
    from liftsim.body.model import load_model
    from liftsim.body.posture import end_postures

    paper = load_scenario("paper_lift")
    s, t = paper.subject, paper.task
    q0, q1 = end_postures(s, t, dynamics_for(load_model(s.height, s.mass)),
                          paper.options.contact_tolerance)
    text = (load_scenario.__globals__["scenario_file"]("paper_lift")).read_text()
    raw = tomllib.loads(text)
    for name, q in (("start", q0), ("end", q1)):
        raw["task"][name] = {"segment_angles_deg": [float(v) for v in joint_to_segment_deg(q)]}
    design = design_from_toml(scenario_toml(raw))
    assert (design["start"]["x"], design["start"]["z"]) == pytest.approx(t.start.box_center,
                                                                         abs=2e-4)
    assert (design["end"]["x"], design["end"]["z"]) == pytest.approx(t.end.box_center, abs=2e-4)
    assert "segment angles" in design["note"] and "start and end postures" in design["note"]
    assert to_scenario(design).task.start.box_center is not None


def test_angles_outside_the_range_of_motion_are_refused_at_their_field():
    text = (load_scenario.__globals__["scenario_file"]("paper_lift")).read_text()
    raw = tomllib.loads(text)
    raw["task"]["start"] = {"segment_angles_deg": [90.0, 90.0, 90.0, -170.0, 170.0]}
    with pytest.raises(InputError) as err:
        design_from_toml(scenario_toml(raw))
    assert err.value.field == "task.start.segment_angles_deg"
