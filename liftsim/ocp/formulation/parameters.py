"""The OCP's parameter vector: the task's numbers by name, then the body's.

The problem is parametric (:mod:`liftsim.ocp.formulation.problem`): one built solver serves
every task and subject of one shape, and these are the numbers that change
between them. :func:`liftsim.ocp.formulation.preflight.parameter_values` fills them in.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

#: Parameter vector layout (name, size) of the task; the body's numbers
#: (``Dynamics.numbers.values``) follow as ``body``. ``step`` is the interval
#: length, the lift time over N [s]: a parameter, so the stage kernels do not depend on N.
#: ``table_top`` and ``floor`` are the lowest the box's bottom may be on the table and
#: on the floor: the contact tolerance below the surface [m]. ``tolerance`` keeps the box
#: in front of the knee, ``edge_clearance`` in front of the table's edge (``Task.table_tolerance``).
PARAMS = (
    ("step", 1), ("load", 1), ("box_width", 1), ("box_height", 1),
    ("table_edge", 1), ("table_top", 1), ("table_underside", 1), ("tolerance", 1),
    ("edge_clearance", 1), ("floor", 1),
    ("strength_flexion", 5), ("strength_extension", 5), ("cg_margin", 1), ("mgh", 1),
    ("stability_margin", 1), ("cg_start_x", 1), ("cg_end_z", 1), ("height", 1),
    ("head_axis", 1), ("jerk_weight", 1), ("jerk_change_weight", 1),
    ("box_path_weight", 1),
)


#: Length of the task's part of the parameter vector.
TASK_PARAMS = sum(size for _, size in PARAMS)


def unpack_params(p: ca.SX | np.ndarray) -> dict:
    """The parameter vector split by name, the body's numbers last as ``body``."""
    out, offset = {}, 0
    for name, size in PARAMS:
        out[name] = p[offset:offset + size]
        offset += size
    out["body"] = p[offset:]
    return out


def parameter_vector(values: dict) -> np.ndarray:
    """The parameter vector of values by name (:data:`PARAMS`, then ``body``)."""
    return np.concatenate([np.atleast_1d(np.asarray(values[name], float))
                           for name in (*(n for n, _ in PARAMS), "body")])
