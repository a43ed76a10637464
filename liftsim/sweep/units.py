"""The unit of every column of a sweep's result table, for ``results.units.json``.

Column names stay as they are (``task.load``, ``effort``): scripts, notebooks and
:func:`~liftsim.sweep.store.read_table` read them by name, and a unit row or a
comment line would break every plain CSV reader. The units go into a sidecar
file next to the table instead, keyed by column name.
"""

from __future__ import annotations

from collections.abc import Iterable

from liftsim.body.model import JOINT_NAMES

#: Unit of each result column: ``"-"`` for a pure number, ``""`` for text.
RESULT_UNITS: dict[str, str] = {
    "case_index": "-", "case_id": "",
    "status": "", "message": "", "blocking": "", "verdict": "", "limiting": "",
    "effort": "s", "criterion": "-", "peak_ratio": "-",
    **{f"peak_ratio_{j}": "-" for j in JOINT_NAMES},
    "l5s1_peak_compression_N": "N", "capable_female_pct": "%", "capable_male_pct": "%",
    "strength": "", "lifting_index": "-", "rwl_kg": "kg", "max_violation": "-",
    "iterations": "-", "warm_start_from": "", "solve_time_s": "s", "build_time_s": "s",
    "wall_time_s": "s", "cpu_time_s": "s", "worker": "", "finished_at": "ISO 8601 UTC",
}

#: Unit of each scenario field a grid can vary, by its dotted name.
FIELD_UNITS: dict[str, str] = {
    "subject.height": "m", "subject.mass": "kg", "subject.age": "years",
    "subject.strength_percentile": "%", "subject.sex": "",
    "task.load": "kg", "task.box_width": "m", "task.box_height": "m", "task.duration": "s",
    "task.tolerance": "m", "task.edge_clearance": "m", "task.platform_height": "m",
    "task.table.front_edge_x": "m", "task.table.top_height": "m",
    "task.table.thickness": "m", "task.table.open_below": "",
    "task.start.box_center": "m", "task.end.box_center": "m",
    "task.start.segment_angles_deg": "deg", "task.end.segment_angles_deg": "deg",
    "task.niosh.frequency": "lifts/min", "task.niosh.duration": "",
    "task.niosh.coupling": "", "task.niosh.asymmetry_origin_deg": "deg",
    "task.niosh.asymmetry_destination_deg": "deg", "task.niosh.significant_control": "",
    "options.intervals": "-", "options.jerk_weight": "-", "options.box_path_weight": "-",
    "options.criterion": "",
    "options.cg_margin": "m", "options.stability_margin": "m",
}


def column_units(columns: Iterable[str]) -> dict[str, str]:
    """The unit of each column, in table order; ``"?"`` for a field without a known unit.

    A varied field is matched by its name, or by its parent for an indexed one
    (``task.end.box_center[1]``); strength tables (``subject.strength_multiplier.knee``)
    are ratios.
    """
    out = {}
    for column in columns:
        base = column.split("[", 1)[0]
        if column in RESULT_UNITS:
            out[column] = RESULT_UNITS[column]
        elif base in FIELD_UNITS:
            out[column] = FIELD_UNITS[base]
        elif base.startswith("subject.strength_multiplier"):
            out[column] = "-"
        elif base.startswith(("subject.flexion_strength", "subject.extension_strength")):
            out[column] = "N m"
        else:
            out[column] = "?"
    return out
