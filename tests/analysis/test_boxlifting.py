"""The Beca-Filip/box-lifting loader against synthetic files of a known motion.

The fixtures (tests/data/boxlifting/, written by make_boxlifting_fixtures.py)
copy the data set's file layouts; their motion, box path, table and centre of
pressure are analytic, so the loader must give them back to the writing precision
of the files (1 um for positions, so about 1e-3 deg for angles).
"""

from __future__ import annotations

import importlib.util
import logging
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from liftsim.analysis._xlsx import read_xlsx
from liftsim.analysis.boxlifting import (
    BOX_HEIGHT,
    BOX_MASS,
    BOX_WIDTH,
    detect_lifts,
    fill_gaps,
    find_trials,
    load_dataset,
    load_trial,
    missing_trials,
)
from liftsim.analysis.boxlifting_io import (
    read_forceplate,
    read_markers,
    read_segmentation,
    read_subjects,
)
from liftsim.errors import InputError
from liftsim.task import Table

DATA = Path(__file__).resolve().parents[1] / "data" / "boxlifting"
RAW = DATA / "raw_data"
_spec = importlib.util.spec_from_file_location("fixtures", DATA / "make_boxlifting_fixtures.py")
fx = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fx)

ANGLE_TOL = 2e-3  # [deg], from 1 um positions on 0.26 m segments
POS_TOL = 2e-6  # [m]


@pytest.fixture(scope="module")
def lifts():
    return {lift.name: lift for lift in load_dataset(DATA, subjects=(1, 3))}


def _truth(subject: str):
    if subject == "S1":
        return fx.S1_REPS, fx.S1_FRAMES, fx.S1_BOX_FLOOR, 1
    return fx.S3_REPS, fx.S3_FRAMES, 0.0, -1


def test_every_lift_is_found_once(lifts):
    assert sorted(lifts) == ["S1/SquatLifting/set1/rep1", "S3/SquatLifting1/set1/rep1",
                             "S3/SquatLifting1/set1/rep2"]


@pytest.mark.parametrize("name", ["S1/SquatLifting/set1/rep1", "S3/SquatLifting1/set1/rep1",
                                  "S3/SquatLifting1/set1/rep2"])
def test_a_lift_gives_back_the_known_motion(lifts, name):
    lift = lifts[name]
    reps, frames, floor, facing = _truth(lift.subject_id)
    _, t2, t3, _, _ = reps[lift.repetition - 1]
    assert lift.frames == (t2, t3)
    assert lift.facing == facing
    assert lift.duration == pytest.approx((t3 - t2) / fx.RATE, abs=1e-12)
    np.testing.assert_allclose(lift.measured.time, np.arange(t3 - t2 + 1) / fx.RATE, atol=1e-12)

    truth = fx.angles(frames, reps)[t2:t3 + 1]
    error = np.abs(lift.measured.segment_angles_deg - truth)
    gap = np.zeros(len(truth), bool)
    if name == "S3/SquatLifting1/set1/rep1":  # the elbow marker has a 5-frame gap here
        gap[20:25] = True
        assert 1e-2 < error[gap].max() < 0.5  # filled linearly, so close but not exact
    assert error[~gap].max() < ANGLE_TOL
    positions = fx.landmarks(truth)
    np.testing.assert_allclose(lift.measured.joint_positions[~gap], positions[~gap],
                               atol=POS_TOL)

    box = fx.box_path(frames, reps, floor)[t2:t3 + 1]
    np.testing.assert_allclose(lift.box_center, box, atol=POS_TOL)
    assert lift.box_peak_z == pytest.approx(fx.TABLE_TOP + fx.BOX_OVERSHOOT + BOX_HEIGHT / 2,
                                            abs=POS_TOL)
    assert lift.floor_rest_z == pytest.approx(floor, abs=POS_TOL)
    assert lift.table.top_height == pytest.approx(fx.TABLE_TOP, abs=POS_TOL)
    assert lift.table.front_edge_x == pytest.approx(fx.EDGE_FROM_ANKLE, abs=POS_TOL)
    assert (lift.heel_x, lift.toe_x) == pytest.approx((-0.04, 0.19), abs=POS_TOL)
    assert (lift.box_width, lift.box_height, lift.load) == (BOX_WIDTH, BOX_HEIGHT, BOX_MASS)


def test_subject_and_force_plate(lifts):
    s3 = lifts["S3/SquatLifting1/set1/rep2"]
    assert (s3.height, s3.mass) == (1.90, 112.0)
    _, t2, t3, _, _ = fx.S3_REPS[1]
    np.testing.assert_allclose(s3.cop_x, fx.cop(fx.S3_FRAMES)[t2:t3 + 1], atol=POS_TOL)
    s1 = lifts["S1/SquatLifting/set1/rep1"]
    assert (s1.height, s1.mass) == (1.85, 83.6)
    assert s1.cop_x is None  # no force-plate file
    assert s1.segmentation == {}
    assert s3.segmentation["t2"] == t2 and s3.segmentation["t3"] == t3


def test_the_task_holds_the_measured_postures_and_table(lifts):
    lift = lifts["S3/SquatLifting1/set1/rep1"]
    task = lift.task()
    assert task.duration == pytest.approx(lift.duration)
    assert (task.load, task.box_width, task.box_height) == (BOX_MASS, BOX_WIDTH, BOX_HEIGHT)
    np.testing.assert_allclose(task.start.segment_angles_deg, fx.LIFT_OFF, atol=ANGLE_TOL)
    np.testing.assert_allclose(task.end.segment_angles_deg, fx.PLACE, atol=ANGLE_TOL)
    assert task.table == lift.table
    other = Table(front_edge_x=0.5, top_height=0.7)
    assert lift.task(table=other).table == other
    assert lift.subject().height == 1.90


def test_segmentation_events_give_the_same_lifts():
    info = read_subjects(RAW / "subjects_info.xlsx")[3]
    markers, seg, plate = find_trials(DATA, 3)[0]
    assert seg.name == "SquatLifting1_Segmentation.xlsx" and plate is not None
    by_markers = load_trial(markers, info, seg, plate)
    by_file = load_trial(markers, info, seg, plate, events="segmentation")
    assert [lift.frames for lift in by_file] == [lift.frames for lift in by_markers]
    txt = RAW / "S3" / "SquatLifting1_Segmentation.txt"
    with pytest.raises(InputError) as err:
        load_trial(markers, info, txt, events="segmentation")
    assert err.value.field == "boxlifting.segmentation_path"


def test_a_trial_without_markers_is_skipped_with_a_message(tmp_path, caplog):
    # Snapshots of the data set lack the stoop trials' large marker files.
    shutil.copytree(DATA, tmp_path / "data")
    folder = tmp_path / "data" / "raw_data" / "S3"
    shutil.copy(folder / "SquatLifting1_Segmentation.txt", folder / "Lifting_Segmentation.txt")
    shutil.copy(folder / "SquatLifting1_Forceplate.csv", folder / "Calibration_Forceplate.csv")
    assert missing_trials(DATA, 3) == []
    messages = missing_trials(tmp_path / "data", 3)
    assert messages == ["S3/Lifting: no Lifting_Markers.csv (found Segmentation.txt), "
                        "trial skipped"]
    with caplog.at_level(logging.WARNING, logger="liftsim.analysis.boxlifting"):
        found = load_dataset(tmp_path / "data", subjects=(3,))
    assert [lift.name for lift in found] == [lift.name for lift in load_dataset(DATA, (3,))]
    assert [r.getMessage() for r in caplog.records] == messages


def test_segmentation_files():
    rows = read_segmentation(RAW / "S3" / "SquatLifting1_Segmentation.xlsx")
    expected = fx.segmentation_events(fx.S3_REPS)
    assert [(r.set, r.repetition) for r in rows] == [(1, 1), (1, 2)]  # set carried forward
    for row, events in zip(rows, expected, strict=True):
        assert row.events == {k: v - 1 for k, v in events.items()}  # 1-based in the file
        assert row.window == (row.events["t_lift"], row.events["t_lift_end"])
    windows = read_segmentation(RAW / "S3" / "SquatLifting1_Segmentation.txt")
    assert [(r.set, r.repetition, r.window, r.events) for r in windows] == [
        (1, k + 1, r.window, {}) for k, r in enumerate(rows)]


def test_subjects_info_and_xlsx_cells():
    subjects = read_subjects(RAW / "subjects_info.xlsx")
    assert sorted(subjects) == [1, 2, 3]  # the mean row below is skipped
    assert (subjects[2].height, subjects[2].mass, subjects[2].age) == (1.75, 68.0, 29.0)
    table = read_xlsx(RAW / "subjects_info.xlsx")
    assert table[0][:2] == ["Subject", "Name"]
    assert table[5][3] == pytest.approx(183.3)  # a formula cell gives its cached value


def test_marker_and_force_plate_files():
    trial = read_markers(RAW / "S3" / "SquatLifting1_Markers.csv")
    assert trial.rate == 100.0 and trial.take == "gamma_squatlifting1"
    np.testing.assert_array_equal(trial.frame, np.arange(fx.S3_FRAMES))
    assert {"BODY:RANK", "BOX:NEADR", "TABLE:NEAR"} <= set(trial.markers)
    assert np.isnan(trial.markers["BODY:RELB"]).sum() == 15  # the gap, 5 frames x 3
    plate = read_forceplate(RAW / "S3" / "SquatLifting1_Forceplate.csv")
    assert plate.size == pytest.approx((0.40005, 0.599948))  # 15.75 x 23.62 in
    assert np.all(np.isnan(plate.cop[:2]))  # unloaded
    np.testing.assert_allclose(plate.force[5], [0.0, -700.0, 0.0], atol=1e-9)  # pushes down
    np.testing.assert_allclose(plate.cop[5:, 1:], np.tile([0.0, 0.31], (fx.S3_FRAMES - 5, 1)),
                               atol=POS_TOL)


def test_the_held_out_subject_is_refused():
    with pytest.raises(InputError) as err:
        load_dataset(DATA, subjects=(2, 3))
    assert err.value.field == "boxlifting.subjects"


def test_detect_lifts_needs_the_table_reached():
    table = Table(front_edge_x=0.5, top_height=0.7)
    t = np.arange(300)
    z = np.where((t > 50) & (t < 120), 0.5, 0.0)  # up to 0.5 m and back: never over the table
    x = np.full(300, 0.4)
    up = (t >= 150) & (t < 250)
    z[up], x[up] = 0.7, 0.8  # then onto the table
    z[t >= 250] = 0.0
    assert detect_lifts(z, x, table) == [(149, 150)]


def test_gaps():
    series = np.arange(10.0)
    holed = series.copy()
    holed[3:5] = np.nan
    np.testing.assert_allclose(fill_gaps(holed, 2), series)
    with pytest.raises(InputError):
        fill_gaps(holed, 1)
    holed[0] = np.nan
    with pytest.raises(InputError):
        fill_gaps(holed, 5)  # a gap at the start cannot be interpolated


def test_bad_files_name_the_field(tmp_path):
    text = (RAW / "S3" / "SquatLifting1_Markers.csv").read_text().splitlines()
    text[0] = text[0].replace("Length Units,Meters", "Length Units,Millimeters")
    path = tmp_path / "mm_Markers.csv"
    path.write_text("\n".join(text))
    with pytest.raises(InputError) as err:
        read_markers(path)
    assert err.value.field == "boxlifting.markers.length_units"
    book = tmp_path / "empty.xlsx"
    with zipfile.ZipFile(RAW / "subjects_info.xlsx") as src, zipfile.ZipFile(book, "w") as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item))
    with pytest.raises(InputError) as err:
        read_segmentation(book)
    assert err.value.field == "boxlifting.segmentation"
    (tmp_path / "broken.xlsx").write_text("not a zip")
    with pytest.raises(InputError) as err:
        read_xlsx(tmp_path / "broken.xlsx")
    assert err.value.field == "xlsx.path"


def test_the_measured_grip_is_the_box_centre_beyond_the_wrist(lifts):
    from dataclasses import replace

    from liftsim.analysis.measured import MARKERS

    lift = lifts["S3/SquatLifting1/set1/rep2"]
    points = lift.measured.joint_positions
    elbow, wrist = points[:, MARKERS.index("elbow")], points[:, MARKERS.index("wrist")]
    forearm = (wrist - elbow) / np.linalg.norm(wrist - elbow, axis=1, keepdims=True)
    hand = 0.108 * lift.height
    # a box hung 1.2 hand lengths beyond the wrist, 2 cm off the forearm's line
    normal = np.stack([-forearm[:, 1], forearm[:, 0]], axis=1)
    held = replace(lift, box_center=wrist + 1.2 * hand * forearm + 0.02 * normal)
    assert held.measured_grip_along_hand == pytest.approx(1.2, abs=1e-9)
    # the task carries the model's grip, the paper's unless it is set
    assert held.task().grip_along_hand == 0.5
    assert replace(held, grip_along_hand=1.2).task().grip_along_hand == 1.2


def test_the_measured_edge_clearance_is_the_room_before_the_edge_as_the_box_clears_the_top(lifts):
    from dataclasses import replace

    lift = lifts["S3/SquatLifting1/set1/rep2"]
    table, hw, hh = lift.table, lift.box_width / 2, lift.box_height / 2
    # a synthetic path: the box rises straight up 7 cm before the edge, then moves over the top
    n = 40
    z = np.concatenate([np.linspace(hh, table.top_height + hh + 0.05, n // 2),
                        np.full(n // 2, table.top_height + hh + 0.05)])
    x0 = table.front_edge_x - 0.07 - hw
    x = np.concatenate([np.full(n // 2, x0), np.linspace(x0, table.front_edge_x + hw, n // 2)])
    path = replace(lift, box_center=np.stack([x, z], axis=1))
    assert path.measured_edge_clearance == pytest.approx(0.07, abs=1e-9)
    # the task keeps the paper's tolerance unless the clearance is set
    assert path.task().edge_clearance is None
    assert path.task().table_tolerance == path.task().tolerance
    assert replace(path, edge_clearance=0.07).task().table_tolerance == 0.07
    # the model's floor is where the box rests at lift-off, below the soles or at them
    assert replace(path, floor_rest_z=-0.08).task().platform_height == pytest.approx(0.08)
    assert replace(path, floor_rest_z=0.004).task().platform_height == 0.0
    # a box that never clears the top has no such room
    low = replace(lift, box_center=np.stack([x, np.full(n, hh)], axis=1))
    with pytest.raises(InputError) as err:
        _ = low.measured_edge_clearance
    assert err.value.field == "box_center"
