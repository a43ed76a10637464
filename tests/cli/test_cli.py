"""The command line: exit statuses, messages, files."""

from __future__ import annotations

import argparse
import csv
import json

import numpy as np
import pinocchio as pin
import pytest
from helpers import PAPER_TOML

from liftsim.body.angles import segment_deg_to_joint
from liftsim.body.model import JOINT_NAMES
from liftsim.cli import EXIT_INPUT, EXIT_OK, EXIT_SOLVER, build_parser, main

PAPER_TEXT = PAPER_TOML.read_text()

#: Segment angles [deg] with the knee flexed 140 deg (ROM 0..135), every other joint inside:
#: ankle 15, knee 140, hip 120, shoulder 30, elbow 20 deg.
KNEE_TOO_FLEXED = "[75.0, 215.0, 95.0, -55.0, -35.0]"


def scenario(tmp_path, *replacements: tuple[str, str], name: str = "case") -> str:
    """The paper scenario with some text replaced, written to a file."""
    text = PAPER_TEXT
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return str(path)


def run(capsys, argv):
    status = main(argv)
    out, err = capsys.readouterr()
    return status, out, err


# -- bad input: exit 2, one line naming the field -----------------------------------------------
BAD_INPUTS = {
    "unknown-key": ([("tolerance = 0.02", "tolerance = 0.02\ncolour = \"red\"")], "task.colour"),
    "unknown-table": ([("[options]", "[lighting]\nlux = 300\n\n[options]")], "lighting"),
    "nan": ([("load = 8.86", "load = nan")], "task.load"),
    "negative-load": ([("load = 8.86", "load = -2.0")], "task.load"),
    "zero-duration": ([("duration = 2.6", "duration = 0.0")], "task.duration"),
    "negative-duration": ([("duration = 2.6", "duration = -1.5")], "task.duration"),
    "knee-beyond-rom": ([("box_center = [0.45, 0.15]",
                          f"segment_angles_deg = {KNEE_TOO_FLEXED}")],
                        "task.start.segment_angles_deg"),
    "unreachable-box": ([("box_center = [0.45, 0.15]", "box_center = [1.6, 0.5]")],
                        "task.start.box_center"),
    "bad-solver": ([("intervals = 50", "intervals = 50\nsolver = \"snopt\"")], "options.solver"),
}


def test_knee_case_is_only_the_knee():
    q = np.degrees(segment_deg_to_joint(np.array(json.loads(KNEE_TOO_FLEXED))))
    np.testing.assert_allclose(q, [15.0, 140.0, 120.0, 30.0, 20.0], atol=1e-9)


@pytest.mark.parametrize("case", list(BAD_INPUTS), ids=list(BAD_INPUTS))
def test_bad_scenario_exits_2_with_one_line(tmp_path, capsys, case):
    replacements, field = BAD_INPUTS[case]
    path = scenario(tmp_path, *replacements)
    status, out, err = run(capsys, ["solve", path, "--out", str(tmp_path / "out")])
    assert status == EXIT_INPUT == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("liftsim: bad input: ")
    assert field in lines[0], lines[0]
    assert "accepted" in lines[0]
    assert not (tmp_path / "out" / "solution.json").exists()


def test_rom_message_names_the_joint_and_range(tmp_path, capsys):
    path = scenario(tmp_path, ("box_center = [0.45, 0.15]",
                               f"segment_angles_deg = {KNEE_TOO_FLEXED}"))
    _, _, err = run(capsys, ["solve", path, "--out", str(tmp_path)])
    assert "knee" in err and "[0, 135] deg" in err and "140.0 deg" in err


def test_missing_file_exits_2(tmp_path, capsys):
    status, _, err = run(capsys, ["solve", str(tmp_path / "missing.toml"), "--out",
                                  str(tmp_path)])
    assert status == 2 and "scenario" in err and len(err.strip().splitlines()) == 1


# -- infeasible: exit 3 naming the constraint group -------------------------------------------
def test_held_posture_beyond_strength_exits_3(tmp_path, capsys):
    path = scenario(
        tmp_path,
        ("load = 8.86", "load = 40.0"),
        ("mass = 96.8", "mass = 96.8\n\n[subject.strength_multiplier]\nknee = 0.05\nhip = 0.05"),
    )
    status, out, err = run(capsys, ["solve", path, "--out", str(tmp_path / "out")])
    assert status == EXIT_SOLVER == 3
    assert "kinetic.strength" in err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert "exceeds its strength" in err
    assert not (tmp_path / "out" / "solution.json").exists()


# -- a successful solve -----------------------------------------------------------------------
def test_solve_writes_json_and_csv(tmp_path, capsys, paper_solution):
    out_dir = tmp_path / "out"
    status, out, err = run(capsys, ["solve", str(PAPER_TOML), "--out", str(out_dir)])
    assert status == EXIT_OK
    summary = out.strip().splitlines()
    assert len(summary) == 1 and summary[0].startswith("paper_lift: success: effort ")
    assert "iterations" in summary[0] and "solve" in summary[0]
    assert "stage warm" in err  # progress on stderr (from the atlas's nearest lift)
    data = json.loads((out_dir / "solution.json").read_text())
    assert data["success"] is True and data["status"] == "success"
    assert data["joint_names"] == list(JOINT_NAMES)
    # Same problem, same start: the same optimum as the API solve.
    assert data["effort"] == pytest.approx(paper_solution.effort, rel=1e-6)
    np.testing.assert_allclose(data["q"], paper_solution.q, atol=1e-6)
    with (out_dir / "solution.csv").open(newline="") as fh:
        rows = list(csv.reader(fh))
    assert len(rows) == 1 + 51 and rows[0][0] == "time_s"


def test_quiet_solve_prints_no_progress(tmp_path, capsys):
    # Constraints all off: fast, single stage; checks --quiet and --intervals.
    path = scenario(tmp_path, ("intervals = 50", "intervals = 50\n\n[options.constraints]\n"
                               + "\n".join(f"{n} = false" for n in (
                                   "box_table", "box_knee", "box_shin", "box_floor",
                                   "cg_behind", "cg_above"))))
    status, out, err = run(capsys, ["solve", path, "--out", str(tmp_path / "o"), "-q",
                                    "--intervals", "20"])
    assert status == EXIT_OK, err
    assert err == ""
    data = json.loads((tmp_path / "o" / "solution.json").read_text())
    assert len(data["time"]) == 21 and data["options"]["intervals"] == 20


# -- model and help ----------------------------------------------------------------------------
def test_model_writes_a_loadable_urdf(tmp_path, capsys):
    path = tmp_path / "human.urdf"
    status, out, _ = run(capsys, ["model", "--height", "1.8", "--mass", "96.8", "-o", str(path)])
    assert status == EXIT_OK and "wrote" in out
    model = pin.buildModelFromUrdf(str(path))
    assert model.nq == 5 and tuple(model.names[1:]) == JOINT_NAMES
    data = model.createData()
    total = sum(model.inertias[i].mass for i in range(model.njoints))
    assert total == pytest.approx(96.8, rel=1e-6)
    pin.forwardKinematics(model, data, np.zeros(5))
    assert 1.2 < data.oMi[model.getJointId("shoulder")].translation[2] < 1.8


def test_model_bad_height_exits_2(tmp_path, capsys):
    status, _, err = run(capsys, ["model", "--height", "3.5", "-o", str(tmp_path / "m.urdf")])
    assert status == EXIT_INPUT and "subject.height" in err


def _subcommands() -> list[str]:
    parser = build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return sorted(action.choices)
    return []


def test_subcommands_exist():
    assert {"model", "solve"} <= set(_subcommands())


@pytest.mark.parametrize("command", [None, *_subcommands()])
def test_help_exits_0(capsys, command):
    argv = ["--help"] if command is None else [command, "--help"]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    assert "usage: liftsim" in capsys.readouterr().out


def test_bad_intervals_override_exits_2(tmp_path, capsys):
    status, _, err = run(capsys, ["solve", str(PAPER_TOML), "--out", str(tmp_path),
                                  "--intervals", "2"])
    assert status == EXIT_INPUT and "options.intervals" in err
    assert len(err.strip().splitlines()) == 1


def test_start_box_inside_the_table_slab_exits_2(tmp_path, capsys):
    # Box centre 1.36 m high, 0.45 m forward: it straddles the slab (1.33-1.37 m) and its
    # front (0.60 m) is past the edge (0.35 m). Few iterations keep the current failure fast.
    path = scenario(tmp_path, ("box_center = [0.45, 0.15]", "box_center = [0.45, 1.36]"),
                    ("intervals = 50", "intervals = 10\nmax_iterations = 5"))
    status, _, err = run(capsys, ["solve", path, "--out", str(tmp_path / "out"), "-q"])
    assert status == EXIT_INPUT
    assert "task.start" in err and len(err.strip().splitlines()) == 1
