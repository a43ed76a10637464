"""Rows far from binding: left out of a warm stage, checked at its end.

fatrop's Riccati recursion folds every inequality row of a stage into that
stage's Hessian block, a cost proportional to the rows times (nx + nu)^2, and
it is the largest part of an iteration (45 % on the paper lift). The body
outlines of the trunk, thighs and shins (the box against three capsules: 36 of
the 97 inequalities of an interval) are a third of them, and from a warm start
nearly all are far from binding.

A warm stage therefore leaves out the rows of :data:`FAR_GROUPS` whose slack at
its start exceeds :data:`FAR_MARGIN` (CasADi's fatrop interface drops a row
whose bounds are both infinite). At the stage's end they are evaluated again:
when every one still holds, the answer is a KKT point of the whole problem (a
row that holds without being imposed has a zero multiplier), and when one does
not, the stage runs again from its answer with all its rows.
"""

from __future__ import annotations

import numpy as np

from liftsim.ocp.formulation.problem import StageProblem

#: The groups whose rows may be left out: the box against the trunk, thighs and
#: shins. Not the head: a box lifted onto a high table passes it closely, and
#: from starts 5-15 cm clear of it the answers of 3 of 5 population lifts
#: (d050, d066, d094) cut the head by 0.4-4.7 cm, each costing a second solve.
FAR_GROUPS: tuple[str, ...] = ("layout.box_trunk", "layout.box_thigh", "layout.box_shin")
#: A row is left out when its slack at the stage's start exceeds this [m]. A
#: warm stage from an atlas lift moves the box by centimetres: at 5 cm one of
#: the 12 stages of 10 population lifts broke two thigh rows by 2 mm
#: (d100-light), at 10 cm none did, with 90-100 % of the rows left out. Over
#: the population benchmark, 13 of 229 warm stages broke one at 10 cm and ran
#: again (15-73 iterations); the median solver time fell from 0.203 to 0.152 s.
FAR_MARGIN = 0.10
#: A left-out row counts as violated at the end beyond this [m] (the
#: stages' own feasibility check allows 1e-5).
FAR_TOLERANCE = 1e-6


#: Other groups whose rows may be left out, with their own margins (in the
#: rows' units).
FAR_OTHER: dict[str, float] = {"kinetic.strength": 0.75}


def _margins(problem: StageProblem, margin: float) -> tuple[np.ndarray, np.ndarray]:
    slices = problem.group_slices()
    parts = [(slices[name], margin) for name in FAR_GROUPS if name in slices]
    parts += [(slices[name], m) for name, m in FAR_OTHER.items() if name in slices]
    if not parts:
        return np.zeros(0, dtype=int), np.zeros(0)
    rows = np.concatenate([r for r, _ in parts])
    margins = np.concatenate([np.full(r.size, m) for r, m in parts])
    order = np.argsort(rows)
    return rows[order], margins[order]


def candidate_rows(problem: StageProblem) -> np.ndarray:
    """Row indices of :data:`FAR_GROUPS` in ``problem`` (sorted; empty if none)."""
    return _margins(problem, FAR_MARGIN)[0]


def far_rows(problem: StageProblem, w0: np.ndarray, params: np.ndarray, lbg: np.ndarray,
             ubg: np.ndarray, margin: float | None = None) -> np.ndarray:
    """The candidate rows whose slack at ``w0`` exceeds ``margin``.

    Args:
        problem: the stage's NLP
        w0: its start, within the variable bounds
        params: the NLP's parameter vector
        lbg: lower bounds of the rows
        ubg: upper bounds of the rows
        margin: the slack beyond which a row is left out [m]; default
            :data:`FAR_MARGIN`

    Returns:
        Row indices (a subset of :func:`candidate_rows`; rows already free are
        not listed).
    """
    rows, margins = _margins(problem, FAR_MARGIN if margin is None else margin)
    if rows.size == 0:
        return rows
    g = np.asarray(problem.constraint_function(w0, params)).ravel()[rows]
    lo, hi = lbg[rows], ubg[rows]
    bounded = np.isfinite(lo) | np.isfinite(hi)
    slack = np.minimum(g - lo, hi - g)  # inf where a side is open
    return rows[bounded & (slack > margins)]


def left_out(lbg: np.ndarray, ubg: np.ndarray, rows: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """Copies of the row bounds with ``rows`` free."""
    lbg, ubg = lbg.copy(), ubg.copy()
    lbg[rows], ubg[rows] = -np.inf, np.inf
    return lbg, ubg


def broken(problem: StageProblem, w: np.ndarray, params: np.ndarray, lbg: np.ndarray,
           ubg: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The left-out ``rows`` that ``w`` violates by more than :data:`FAR_TOLERANCE`."""
    if rows.size == 0:
        return rows
    g = np.asarray(problem.constraint_function(w, params)).ravel()[rows]
    over = np.maximum(lbg[rows] - g, g - ubg[rows])
    return rows[over > FAR_TOLERANCE]
