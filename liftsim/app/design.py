"""The workbench's design: the form's fields, the scenario they make, and its TOML file.

The page sends a *design*: the worker (by sex and percentile, or by height and
mass), the box, the lift time, the table and where the box starts and ends. A
design becomes a :class:`~liftsim.scenario.Scenario` through the same
constructors a scenario file goes through, so a bad value raises the
:class:`~liftsim.errors.InputError` the command line reports, naming the same
field (``task.table.top_height``, ``subject.mass``, ...). Keys of a loaded
scenario file that the form does not show (a weakened knee, a criterion) ride
along in ``base`` and are written back to the TOML file.
"""

from __future__ import annotations

import copy
import math
import statistics
import sys
from collections.abc import Mapping
from typing import Any

from liftsim._validation import check_bool, check_int, check_range
from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import POINT_INDEX, model_for
from liftsim.body.posture import resolve_posture
from liftsim.errors import InputError
from liftsim.ocp.formulation.preflight import points_at_rest
from liftsim.scenario import Scenario, scenario_from_dict
from liftsim.sweep.population import STATURE
from liftsim.task import Table, check_layout

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

#: ANSUR II body mass [kg], 5th / 50th / 95th percentile, the same source and sample as
#: :data:`liftsim.sweep.population.STATURE` (scenarios/population_sweep.toml cites it).
BODY_MASS = {"female": (51.3, 66.8, 87.1), "male": (64.4, 84.6, 110.7)}
SEXES = ("female", "male")
#: Percentiles the survey's figures cover; beyond them the fit would extrapolate.
PERCENTILE_RANGE = (5.0, 95.0)
#: The 95th percentile of the standard normal [-].
Z95 = statistics.NormalDist().inv_cdf(0.95)
#: Where the box rests on the table by default: its rear edge this far past the front edge
#: [m] (the paper's lift: 0.05 m).
DEFAULT_INSET = 0.05
#: The form's fields, as scenario keys; the rest of a scenario is the design's ``base``.
FORM_KEYS = {"subject": ("height", "mass"),
             "task": ("load", "box_width", "box_height", "duration", "start", "end", "table"),
             "options": ("intervals",)}


def at_percentile(sex: str, percentile: float) -> tuple[float, float]:
    """Stature [m] and body mass [kg] of a worker at a percentile of both.

    A normal on each side of the median, fitted to the 5th and the 95th
    percentile, so the three survey figures are met exactly and an asymmetric
    spread (body mass) is kept. Stature and mass are paired by percentile, the
    usual small / median / large design figure (no real person need be both).

    Args:
        sex: ``"female"`` or ``"male"``
        percentile: in [5, 95] [%]

    Raises:
        InputError: naming ``worker.sex`` or ``worker.percentile``.
    """
    if sex not in SEXES:
        raise InputError("worker.sex", sex, f"one of {SEXES}")
    p = check_range("worker.percentile", percentile, *PERCENTILE_RANGE, "%")
    z = statistics.NormalDist().inv_cdf(p / 100.0)
    out = []
    for low, mid, high in (STATURE[sex], BODY_MASS[sex]):
        spread = (mid - low) if z < 0 else (high - mid)
        out.append(mid + z * spread / Z95)
    return round(out[0], 4), round(out[1], 2)


def _number(data: Mapping[str, Any], key: str, field: str) -> float | int:
    value = data.get(key)
    if isinstance(value, str):
        # A typed field arrives as text; an empty or non-numeric one is the field's error.
        try:
            value = int(value) if value.strip().lstrip("-").isdigit() else float(value)
        except ValueError:
            raise InputError(field, value, "a number") from None
    if value is None or isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(field, value, "a number")
    if not math.isfinite(value):
        raise InputError(field, value, "a finite number")
    # An integer stays one, so that a message repeats the value as typed (70, not 70.0),
    # as the command line does for the same value in a file.
    return value


def _section(data: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise InputError(key, value, "a table of fields")
    return value


def worker_body(worker: Mapping[str, Any]) -> tuple[float, float]:
    """Height [m] and mass [kg] of the design's worker (by percentile or as given)."""
    sex = worker.get("sex")
    if sex not in SEXES:
        raise InputError("worker.sex", sex, f"one of {SEXES}")
    by = worker.get("by", "percentile")
    if by == "percentile":
        return at_percentile(sex, _number(worker, "percentile", "worker.percentile"))
    if by != "measure":
        raise InputError("worker.by", by, "'percentile' or 'measure'")
    return (_number(worker, "height", "subject.height"), _number(worker, "mass", "subject.mass"))


def scenario_dict(design: Mapping[str, Any]) -> dict[str, Any]:
    """The scenario-file dictionary of a design (validated by :func:`to_scenario`)."""
    if not isinstance(design, Mapping):
        raise InputError("design", design, "a table of fields")
    data = copy.deepcopy(dict(design.get("base") or {}))
    height, mass = worker_body(_section(design, "worker"))
    data.setdefault("subject", {}).update(height=height, mass=mass)
    task = data.setdefault("task", {})
    for key in ("load", "box_width", "box_height", "duration"):
        task[key] = _number(design, key, f"task.{key}")
    start = _section(design, "start")
    task["start"] = {"box_center": [_number(start, "x", "task.start.box_center.x"),
                                    _number(start, "z", "task.start.box_center.z")]}
    table = _section(design, "table")
    present = check_bool("task.table", table.get("present", True))
    if present:
        task["table"] = {
            "front_edge_x": _number(table, "front_edge_x", "task.table.front_edge_x"),
            "top_height": _number(table, "top_height", "task.table.top_height"),
            "open_below": check_bool("task.table.open_below", table.get("open_below", True)),
            **({"thickness": task["table"]["thickness"]} if "thickness" in
               (task.get("table") or {}) else {})}
        Table(**task["table"])  # its own errors first: the end position is derived from it
    else:
        task.pop("table", None)
    end = _section(design, "end")
    if check_bool("end.on_table", end.get("on_table", present)):
        if not present:
            raise InputError("end.on_table", True, "False when there is no table")
        inset = check_range("task.end.inset", _number(end, "inset", "task.end.inset"),
                            0.0, 1.5, "m")
        half_w, half_h = task["box_width"] / 2, task["box_height"] / 2
        # The box rests on the top with its rear edge ``inset`` past the front edge.
        task["end"] = {"box_center": [round(task["table"]["front_edge_x"] + inset + half_w, 6),
                                      round(task["table"]["top_height"] + half_h, 6)]}
    else:
        task["end"] = {"box_center": [_number(end, "x", "task.end.box_center.x"),
                                      _number(end, "z", "task.end.box_center.z")]}
    intervals = design.get("intervals", 50)
    if isinstance(intervals, str) and intervals.strip().isdigit():
        intervals = int(intervals)
    data.setdefault("options", {})["intervals"] = check_int("options.intervals", intervals,
                                                            4, 1000)
    name = design.get("name") or "workbench"
    if not isinstance(name, str):
        raise InputError("name", name, "a string")
    data["name"] = name
    return data


def to_scenario(design: Mapping[str, Any]) -> Scenario:
    """The scenario of a design; bad input raises the CLI's :class:`InputError`."""
    return _scenario_of(scenario_dict(design))


def checked_scenario_dict(design: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`scenario_dict`, checked as :func:`to_scenario` checks it (raises InputError)."""
    data = scenario_dict(design)
    _scenario_of(data)
    return data


def _scenario_of(data: dict[str, Any]) -> Scenario:
    scenario = scenario_from_dict(data, name=data["name"])
    # Checked here as solve() would, so the page shows it at its field before a solve.
    check_layout(scenario.task, scenario.subject.height)
    return scenario


def design_from_toml(text: str, sex: str = "male") -> dict[str, Any]:
    """A design from a scenario file's text (what the page's *load* reads).

    The worker is given by measure (a file holds height and mass, not a
    percentile); the box ends on the table when the file puts it there.

    Raises:
        InputError: not TOML, or a value the scenario refuses.
    """
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("scenario", "(uploaded file)", f"valid TOML ({exc})") from None
    scenario = scenario_from_dict(raw, name=str(raw.get("name", "scenario")))
    s, t = scenario.subject, scenario.task
    start, end = (held_box_center(scenario, p, f"task.{name}")
                  for name, p in (("start", t.start), ("end", t.end)))
    base = {root: {k: v for k, v in dict(raw.get(root, {})).items() if k not in keys}
            for root, keys in FORM_KEYS.items()}
    if t.table is not None and "thickness" in raw.get("task", {}).get("table", {}):
        base["task"]["table"] = {"thickness": t.table.thickness}
    design: dict[str, Any] = {
        "name": scenario.name, "base": {k: v for k, v in base.items() if v},
        "worker": {"sex": sex, "by": "measure", "height": s.height, "mass": s.mass,
                   "percentile": 50.0},
        "load": t.load, "box_width": t.box_width, "box_height": t.box_height,
        "duration": t.duration, "intervals": scenario.options.intervals,
        "start": {"x": start[0], "z": start[1]},
        "table": {"present": t.table is not None,
                  "top_height": t.table.top_height if t.table else 0.9,
                  "front_edge_x": t.table.front_edge_x if t.table else 0.4,
                  "open_below": t.table.open_below if t.table else True},
        "end": {"on_table": False, "inset": DEFAULT_INSET, "x": end[0], "z": end[1]},
    }
    angles = [name for name, p in (("start", t.start), ("end", t.end)) if p.box_center is None]
    if angles:
        design["note"] = (f"the {' and '.join(angles)} posture{'s' if len(angles) > 1 else ''}"
                          " of the file, given as segment angles, became the box position"
                          f"{'s' if len(angles) > 1 else ''} it holds; the workbench finds its"
                          " own posture for a box position")
    if t.table is not None:
        inset = end[0] - t.box_width / 2 - t.table.front_edge_x
        resting = abs(end[1] - (t.table.top_height + t.box_height / 2)) < 1e-9
        if resting and 0.0 <= inset <= 1.5:
            design["end"].update(on_table=True, inset=round(inset, 6))
    return design


def held_box_center(scenario: Scenario, posture: Any, field: str) -> tuple[float, float]:
    """Where a posture holds the box's centre (x, z) [m]: given, or from its segment angles.

    The workbench places the box, so a posture given as angles (a measured one,
    say) is shown as the box position its hands hold, rounded to 0.1 mm.

    Raises:
        InputError: the angles leave the range of motion or do not stand on the feet.
    """
    if posture.box_center is not None:
        return float(posture.box_center[0]), float(posture.box_center[1])
    s = scenario.subject
    dynamics = dynamics_for(model_for(s, scenario.task))
    q = resolve_posture(posture, dynamics, s, scenario.task.load, field)
    grip = points_at_rest(dynamics, q)[:, POINT_INDEX["grip"]]
    return round(float(grip[0]), 4), round(float(grip[1]), 4)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value) if math.isfinite(value) else ("nan" if value != value else
                                                          ("inf" if value > 0 else "-inf"))
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise InputError("scenario", value, "numbers, strings, lists and tables")


def _toml_table(lines: list[str], name: str, table: Mapping[str, Any]) -> None:
    lines += ["", f"[{name}]"]
    nested = {k: v for k, v in table.items() if isinstance(v, Mapping) and
              not (name == "subject")}  # subject's per-joint tables stay inline
    lines += [f"{k} = {_toml_value(v)}" for k, v in table.items() if k not in nested]
    for key, value in nested.items():
        _toml_table(lines, f"{name}.{key}", value)


def scenario_toml(data: Mapping[str, Any], comment: str = "") -> str:
    """A scenario-file dictionary as TOML text that :func:`liftsim.load_scenario` reads back.

    Numbers are written with ``repr``, so they read back to the same floats.
    """
    lines = [f"# {line}" for line in comment.splitlines()]
    lines.append(f"name = {_toml_value(str(data.get('name', 'scenario')))}")
    for root in ("subject", "task", "options"):
        if data.get(root):
            _toml_table(lines, root, data[root])
    return "\n".join(lines) + "\n"
