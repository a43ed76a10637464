"""Rows far from binding: left out of a warm stage, checked at its end.

fatrop's Riccati recursion folds every inequality row of a stage into that
stage's Hessian block, a cost proportional to the rows times (nx + nu)^2, and
it is the largest part of an iteration (45 % on the paper lift). Two groups
make up more than half of the 97 inequalities of an interval, and from a warm
start nearly all their rows are far from binding:

- the body outline of the trunk, thighs and shins (the box against three
  capsules, 36 rows), whose slack is a distance;
- the strength rows (flexion and extension at the node and the midpoint, 20
  rows), whose slack is a share of the strength: the rows of the direction a
  joint is not loaded in have more than 1 of it.

A warm stage therefore leaves out the rows of :data:`FAR_GROUPS` whose slack at
its start exceeds their group's margin (CasADi's fatrop interface drops a row
whose bounds are both infinite). At the stage's end they are evaluated again:
when every one still holds, the answer is a KKT point of the whole problem (a
row that holds without being imposed has a zero multiplier), and when one does
not, the stage runs again from its answer with all its rows.
"""

from __future__ import annotations

import numpy as np

from liftsim.ocp.formulation.problem import StageProblem

#: The groups whose rows may be left out, and the slack at the stage's start
#: beyond which they are (in the rows' units).
#:
#: - The box against the trunk, thighs and shins, 0.10 [m]: a warm stage from
#:   an atlas lift moves the box by centimetres. At 5 cm one of the 12 stages
#:   of 10 population lifts broke two thigh rows by 2 mm (d100-light); at 10 cm
#:   none did, with 90-100 % of the rows left out. Over the population
#:   benchmark, 13 of 229 warm stages broke one at 10 cm and ran again (15-73
#:   iterations); the median solver time fell from 0.203 to 0.152 s.
#: - Not the head: a box lifted onto a high table passes it closely, and from
#:   starts 5-15 cm clear of it the answers of 3 of 5 population lifts (d050,
#:   d066, d094) cut the head by 0.4-4.7 cm, each costing a second solve.
#: - Strength, 0.75 [-] (a moment within a quarter of the strength in that
#:   direction): on the population benchmark the median solver time fell from
#:   0.157 to 0.151 s and the p95 from 0.67 to 0.51 s (5.8 against 6.2 ms an
#:   iteration), the same 145 lifts solved with the same effort to 0.07 %.
#: - Not the joint velocity, acceleration and jerk bounds: left out within
#:   half their limits, the paper lift ran 6 % faster, but d100-light took 6.0
#:   against 0.9 s and d070 7.4 against 3.9 s; the limits keep the first steps
#:   in check.
FAR_GROUPS: dict[str, float] = {
    "layout.box_trunk": 0.10,
    "layout.box_thigh": 0.10,
    "layout.box_shin": 0.10,
    "kinetic.strength": 0.75,
}
#: A left-out row counts as violated at the end beyond this (the stages' own
#: feasibility check allows 1e-5).
FAR_TOLERANCE = 1e-6


def candidate_rows(problem: StageProblem) -> tuple[np.ndarray, np.ndarray]:
    """The rows of :data:`FAR_GROUPS` in ``problem`` and their margins.

    Returns:
        (row indices, sorted; each row's margin), both empty if none.
    """
    slices = problem.group_slices()
    parts = [(slices[name], margin) for name, margin in FAR_GROUPS.items() if name in slices]
    if not parts:
        return np.zeros(0, dtype=int), np.zeros(0)
    rows = np.concatenate([r for r, _ in parts])
    margins = np.concatenate([np.full(r.size, m) for r, m in parts])
    order = np.argsort(rows)
    return rows[order], margins[order]


def far_rows(problem: StageProblem, w0: np.ndarray, params: np.ndarray, lbg: np.ndarray,
             ubg: np.ndarray) -> np.ndarray:
    """The candidate rows whose slack at ``w0`` exceeds their group's margin.

    Args:
        problem: the stage's NLP
        w0: its start, within the variable bounds
        params: the NLP's parameter vector
        lbg: lower bounds of the rows
        ubg: upper bounds of the rows

    Returns:
        Row indices (a subset of :func:`candidate_rows`; rows already free are
        not listed).
    """
    rows, margins = candidate_rows(problem)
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


def broken(g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The left-out ``rows`` that the row values ``g`` violate by more than :data:`FAR_TOLERANCE`.

    Args:
        g: the whole constraint vector at the stage's answer
        lbg: the problem's own lower bounds of the rows
        ubg: the problem's own upper bounds of the rows
        rows: the rows the stage left out
    """
    over = np.maximum(lbg[rows] - g[rows], g[rows] - ubg[rows])
    return rows[over > FAR_TOLERANCE]
