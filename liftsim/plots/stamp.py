"""The "NOT A VALID LIFT" stamp on figures of a solve that did not converge.

An unconverged solution still holds a motion, but not one the rules allow (the
box may pass through the table); a figure of it must not read as a lift.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

#: The stamp's colour (the report's FAIL red).
STAMP_COLOUR = "#b00020"


def invalid_text(solutions: Sequence[Any], labels: Sequence[str] | None = None) -> str:
    """The stamp for the lifts among ``solutions`` that did not converge; empty if none.

    Args:
        solutions: :class:`~liftsim.solution.Solution` objects
        labels: their names, used when several lifts share a figure
    """
    bad = [(k, s) for k, s in enumerate(solutions) if not s.success]
    if not bad:
        return ""
    if len(solutions) == 1:
        return bad[0][1].verdict.reason
    names = labels or [f"lift {k + 1}" for k in range(len(solutions))]
    return "NOT A VALID LIFT: " + "; ".join(
        f"{names[k]} ({s.status}, {s.blocking or 'no single rule'})" for k, s in bad)


def stamp(fig: Any, text: str, panels: Sequence[Any] | None = None) -> Any:
    """Write ``text`` across a figure, large and diagonal, and as a banner on top.

    Args:
        fig: a matplotlib Figure
        text: the stamp; nothing is drawn when empty
        panels: the axes of the lifts that did not converge, where each lift
            has a panel of its own (the stick diagrams): the diagonal stamp goes
            across those only, not across a valid lift beside them. Default:
            across the whole figure, whose axes the lifts share

    Returns:
        The figure.
    """
    if not text:
        return fig
    style = {"color": STAMP_COLOUR, "alpha": 0.35, "fontweight": "bold", "rotation": 25,
             "ha": "center", "va": "center", "zorder": 100}
    if panels is None:
        fig.text(0.5, 0.5, "NOT A VALID LIFT", fontsize=30, **style)
    for ax in panels or ():
        ax.text(0.5, 0.5, "NOT A VALID\nLIFT", fontsize=24, transform=ax.transAxes, **style)
    fig.text(0.5, 1.0, text, color=STAMP_COLOUR, fontsize=9, fontweight="bold", ha="center",
             va="bottom", wrap=True, zorder=100)
    return fig
