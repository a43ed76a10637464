"""Layout hints: facts about a lift's layout that shape it, said as notes, not errors.

Two facts a reader may not see in the numbers: the box starts under the table
top (so it must first come out behind the edge before it can rise), and an end
posture holds a joint at its range-of-motion limit (the posture, not the
optimisation, decides that joint there).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from liftsim.body.model import JOINT_NAMES

#: How near a range limit a joint counts as at it [deg].
AT_LIMIT_DEG = 1.0


def layout_hints(solution: Any) -> list[str]:
    """Notes on the layout of a solved lift, each one sentence.

    Args:
        solution: a :class:`~liftsim.solution.Solution`

    Returns:
        Zero or more notes.
    """
    notes = []
    task = solution.task
    table = task.table
    box = np.asarray(solution.box_center, dtype=float)
    if table is not None and table.open_below:
        x, z = box[0]
        underside = table.top_height - table.thickness
        if x + task.box_width / 2 > table.front_edge_x and z + task.box_height / 2 <= underside:
            notes.append(f"the box starts under the table top (its top at "
                         f"{z + task.box_height / 2:.3f} m, the underside at {underside:.3f} m): "
                         "its front must come back to "
                         f"{table.front_edge_x - task.table_tolerance:.3f} m (the edge at "
                         f"{table.front_edge_x:.3f} m less {task.table_tolerance:g} m) "
                         "before it can rise")
    low, high = (np.degrees(b) for b in solution.subject.rom_rad())
    for name, row in (("start", 0), ("end", -1)):
        q = np.degrees(solution.q[row])
        for j, joint in enumerate(JOINT_NAMES):
            for bound, limit in (("lower", low[j]), ("upper", high[j])):
                if abs(q[j] - limit) <= AT_LIMIT_DEG:
                    notes.append(f"the {name} posture holds the {joint} at its {bound} range "
                                 f"limit ({q[j]:.1f} deg, limit {limit:g} deg)")
    return notes
