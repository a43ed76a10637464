"""liftsim.sweep.population: the seeded sample of everyday lifts and its twins."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from liftsim import Subject, Task
from liftsim.body.model import JOINT_NAMES
from liftsim.sweep import population as pop
from liftsim.task import check_layout

SEED = 19
N = 300
DRAWS = pop.draw(SEED, N)
MM = 1e-3  # rounding of the drawn lengths


def test_the_same_seed_gives_the_same_draws():
    assert pop.draw(SEED, N) == DRAWS
    assert pop.population(SEED, 20) == pop.population(SEED, 20)


def test_a_shorter_sample_is_a_prefix_and_another_seed_differs():
    assert pop.draw(SEED, 12) == DRAWS[:12]
    assert pop.draw_one(SEED, 17) == DRAWS[17]
    other = pop.draw(SEED + 1, 12)
    assert all(a != b for a, b in zip(other, DRAWS[:12], strict=True))


def test_ids_are_stable_and_unique():
    assert [d.id for d in DRAWS[:3]] == ["d000", "d001", "d002"]
    ids = [d.id for d in pop.population(SEED, N)]
    assert len(ids) == len(set(ids))


def test_subjects_are_within_the_survey_percentiles():
    sexes = {d.sex for d in DRAWS}
    assert sexes == {"female", "male"}
    women = sum(d.sex == "female" for d in DRAWS)
    assert 0.4 * N < women < 0.6 * N
    for d in DRAWS:
        p5, _, p95 = pop.STATURE[d.sex]
        assert p5 <= d.height <= p95
        bmi = d.mass / d.height**2
        assert pop.BMI_RANGE[0] - 0.05 <= bmi <= pop.BMI_RANGE[1] + 0.05
    # The percentile is uniform, so the heights spread over the band, not just its middle.
    men = sorted(d.height for d in DRAWS if d.sex == "male")
    assert men[0] < 1.67 and men[-1] > 1.84


def test_boxes_start_in_front_of_the_toes_on_the_floor_or_a_pallet():
    on_pallet = 0
    for d in DRAWS:
        assert pop.LOAD_RANGE[0] <= d.load <= pop.LOAD_RANGE[1]
        assert pop.BOX_WIDTH_RANGE[0] <= d.box_width <= pop.BOX_WIDTH_RANGE[1]
        assert pop.BOX_HEIGHT_RANGE[0] <= d.box_height <= pop.BOX_HEIGHT_RANGE[1]
        clearance = d.start_x - d.box_width / 2 - pop.toe_x(d.height)
        assert pop.TOE_CLEARANCE_RANGE[0] - MM <= clearance <= pop.TOE_CLEARANCE_RANGE[1] + MM
        if d.pallet_height:
            on_pallet += 1
            assert pop.PALLET_HEIGHT_RANGE[0] <= d.pallet_height <= pop.PALLET_HEIGHT_RANGE[1]
        assert d.start_z == pytest.approx(d.pallet_height + d.box_height / 2)
        assert pop.DURATION_RANGE[0] <= d.duration <= pop.DURATION_RANGE[1]
    assert 0.35 * N < on_pallet < 0.65 * N


def test_tables_and_the_box_resting_on_them():
    closed = 0
    for d in DRAWS:
        assert pop.TABLE_TOP_FRACTION[0] - MM <= d.table_top / d.height <= (
            pop.TABLE_TOP_FRACTION[1] + MM)
        assert d.end_z == pytest.approx(d.table_top + d.box_height / 2)  # resting on the top
        overhang = d.end_x - d.box_width / 2 - d.table_edge
        assert pop.TABLE_OVERHANG_RANGE[0] - MM <= overhang <= pop.TABLE_OVERHANG_RANGE[1] + MM
        scaled = d.table_edge * pop.REFERENCE_HEIGHT / d.height
        if d.table_open:
            # Drawn in the range, or moved out so the box can come out from under the slab.
            least = d.box_width + pop.LAYOUT_TOLERANCE + pop.EXTRACTION_MARGIN
            assert d.table_edge >= least - MM
            assert (pop.TABLE_EDGE_RANGE[0] - MM <= scaled <= pop.TABLE_EDGE_RANGE[1] + MM
                    or d.table_edge == pytest.approx(least, abs=MM))
            # The start box fits under the slab.
            assert d.start_z + d.box_height / 2 < d.table_top - pop.TABLE_THICKNESS
        else:
            closed += 1
            assert scaled >= pop.TABLE_EDGE_RANGE[0] - MM
            gap = d.table_edge - (d.start_x + d.box_width / 2)  # the box starts before it
            assert gap >= pop.CLOSED_GAP_RANGE[0] - MM
        assert d.table_edge > pop.toe_x(d.height)
    assert 0.2 * N < closed < 0.5 * N


def test_about_one_subject_in_five_has_a_weakened_joint():
    weak = [d for d in DRAWS if d.weak_joint is not None]
    assert 0.1 * N < len(weak) < 0.3 * N
    assert {d.weak_joint for d in weak} <= set(JOINT_NAMES)
    assert len({d.weak_joint for d in weak}) == len(JOINT_NAMES)
    for d in weak:
        assert pop.WEAK_FACTOR_RANGE[0] <= d.weak_factor <= pop.WEAK_FACTOR_RANGE[1]
        factor = d.subject().strength_multiplier.as_dict()
        assert factor[d.weak_joint] == d.weak_factor
        assert all(v == 1.0 for j, v in factor.items() if j != d.weak_joint)
    assert all(d.weak_factor == 1.0 for d in DRAWS if d.weak_joint is None)


def test_every_draw_and_twin_builds_a_valid_subject_and_task():
    for d in pop.population(SEED, 80):
        subject, task = d.subject(), d.task()
        assert isinstance(subject, Subject) and isinstance(task, Task)
        assert (subject.height, subject.mass, task.load, task.duration) == (
            d.height, d.mass, d.load, d.duration)
        assert task.start.box_center == pytest.approx((d.start_x, d.start_z))
        assert task.end.box_center == pytest.approx((d.end_x, d.end_z))
        assert task.table.open_below == d.table_open
        check_layout(task, subject.height)  # raises on a layout no solve could accept
        assert d.description().startswith(d.id + ": ")
        assert "\n" not in d.description()
        # The worker's plain inputs survive JSON and rebuild the same objects.
        inputs = json.loads(json.dumps(d.inputs()))
        assert Subject(**inputs["subject"]) == subject
        assert pop.task_from_inputs(inputs["task"]) == task
        assert pop.Draw.from_dict(json.loads(json.dumps(d.to_dict()))) == d


def test_every_fourth_draw_has_a_lighter_and_a_shorter_twin():
    sample = pop.population(SEED, 12)
    originals = [d for d in sample if d.twin_of is None]
    assert [d.id for d in originals] == [f"d{i:03d}" for i in range(12)]
    assert [d.id for d in originals if pop.has_twins(d)] == ["d000", "d004", "d008"]
    assert len(sample) == 12 + 2 * 3
    for d in originals:
        if not pop.has_twins(d):
            continue
        k = sample.index(d)
        lighter, shorter = sample[k + 1], sample[k + 2]
        assert (lighter, shorter) == pop.twins(d)
        assert lighter.id == f"{d.id}-light" and shorter.id == f"{d.id}-short"
        assert lighter.twin_of == shorter.twin_of == d.id
        assert lighter.load == pytest.approx(max(1.0, 0.6 * d.load), abs=0.01)
        assert shorter.duration == pytest.approx(max(1.2, 0.75 * d.duration), abs=1e-3)
        # One change each, everything else the same.
        assert replace(lighter, id=d.id, twin_of=None, twin_kind=None, load=d.load) == d
        assert replace(shorter, id=d.id, twin_of=None, twin_kind=None,
                       duration=d.duration) == d
        assert not pop.has_twins(lighter)


def test_twins_respect_their_floors():
    d = replace(DRAWS[0], load=1.2, duration=1.5)
    lighter, shorter = pop.twins(d)
    assert lighter.load == 1.0
    assert shorter.duration == 1.2


def _result(effort, success=True):
    return {"success": success, "effort": effort, "outcome": "solved" if success else "x"}


def test_pair_verdicts():
    d = replace(DRAWS[0], load=10.0, duration=3.0)
    lighter, shorter = pop.twins(d)
    verdict = pop.pair_verdict
    assert verdict(d, lighter, _result(1.0), _result(0.9)).verdict == "pass"
    assert verdict(d, lighter, _result(1.0), _result(1.004)).verdict == "pass"  # tolerance
    assert verdict(d, lighter, _result(1.0), _result(1.01)).verdict == "fail"
    assert verdict(d, lighter, _result(1.0), _result(None, False)).verdict == "fail"
    assert verdict(d, lighter, _result(None, False), _result(0.5)).verdict == "n/a"
    # Shorter (2.25 s): effort per second must not drop; 1.0 s in 3 s is 0.333 /s.
    assert verdict(d, shorter, _result(1.0), _result(0.8)).verdict == "pass"  # 0.356 /s
    assert verdict(d, shorter, _result(1.0), _result(0.748)).verdict == "pass"  # within 0.5 %
    assert verdict(d, shorter, _result(1.0), _result(0.7)).verdict == "fail"  # 0.311 /s
    assert verdict(d, shorter, _result(1.0), _result(None, False)).verdict == "fail"
    v = verdict(d, shorter, _result(1.0), _result(0.8))
    assert (v.original, v.twin, v.kind) == (d.id, shorter.id, "shorter")
