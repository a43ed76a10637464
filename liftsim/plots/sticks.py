"""Figures of predicted lifts: the paper's stick diagrams, time histories, the box path.

matplotlib is imported inside the functions, so ``import liftsim`` never needs
it; install it with ``pip install 'liftsim[plots]'``. Every function returns the
matplotlib Figure; :func:`save_all` writes the whole set as PNG files.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from liftsim.body.anthropometry import LENGTH
from liftsim.body.model import JOINT_NAMES, POINT_INDEX
from liftsim.body.outline import obstacles
from liftsim.errors import InputError
from liftsim.plots._pyplot import pyplot
from liftsim.plots.analysis import plot_low_back, plot_sensitivity
from liftsim.plots.balance import plot_cop
from liftsim.plots.stamp import invalid_text, stamp
from liftsim.solution import Solution, solutions_and_labels

#: The lines of the stick figure, as pairs of named points.
STICK_LINKS = (("heel", "toe"), ("heel", "ankle"), ("ankle", "toe"), ("ankle", "knee"),
               ("knee", "hip"), ("hip", "shoulder"), ("shoulder", "elbow"), ("elbow", "wrist"),
               ("wrist", "grip"))
TABLE_DEPTH = 0.6  # drawn depth of the table top; the Task only gives its front edge [m]
#: What each time-history figure shows: (Solution.sample key, y label, scale to the unit).
QUANTITIES = {
    "angles": ("q", "joint angle [deg]", 180.0 / np.pi),
    "velocities": ("qd", "joint velocity [deg/s]", 180.0 / np.pi),
    "moments": ("moments", "joint moment [N m]", 1.0),
    "ratios": ("ratio", "moment / strength [-]", 1.0),
}


def _with_ratio(sol: Solution, t: np.ndarray) -> dict[str, np.ndarray]:
    """:meth:`Solution.sample` plus the moment/strength ratio at the same instants."""
    s = sol.sample(t)
    s_f, s_e = sol.subject.strengths()
    s["ratio"] = s["moments"] / np.where(s["moments"] >= 0, s_f, s_e)
    return s


def draw_layout(ax: Any, sol: Solution, tolerance_band: bool = False) -> None:
    """Floor and table (top slab and legs, or a block when closed below) on an x-z axis."""
    from matplotlib.patches import Rectangle

    ax.axhline(sol.task.floor_z, color="0.3", lw=1.2)
    if sol.task.platform_height > 0:  # the feet stand on it, the box starts below
        ax.add_patch(Rectangle((-0.15, sol.task.floor_z), 0.4, sol.task.platform_height,
                               fc="0.85", ec="0.4", lw=0.8))
    table = sol.task.table
    if table is None:
        return
    front, top = table.front_edge_x, table.top_height
    if table.open_below:
        ax.add_patch(Rectangle((front, top - table.thickness), TABLE_DEPTH, table.thickness,
                               fc="0.55", ec="0.2", lw=0.8))
        for x in (front + 0.01, front + TABLE_DEPTH - 0.04):
            ax.add_patch(Rectangle((x, 0.0), 0.03, top - table.thickness, fc="0.75", ec="0.4"))
    else:
        ax.add_patch(Rectangle((front, 0.0), TABLE_DEPTH, top, fc="0.7", ec="0.2", lw=0.8))
    if tolerance_band:
        delta = sol.task.table_tolerance
        bottom = top - (table.thickness if table.open_below else top)
        ax.add_patch(Rectangle((front - delta, bottom - delta), TABLE_DEPTH + delta,
                               top - bottom + 2 * delta, fc="tab:red", alpha=0.15, ec="none",
                               label=f"table + tolerance {1000 * delta:.0f} mm", zorder=0))


def draw_stick(ax: Any, points: np.ndarray, color: Any = "k", lw: float = 1.5,
               height: float | None = None, outline: bool = False,
               head_radius: float | None = None) -> None:
    """One stick figure from the named points of one instant, with head and feet.

    The head is the circle of :mod:`liftsim.body.outline` (radius
    :data:`~liftsim.body.outline.HEAD_RADIUS` H = 0.055 H, half the head's
    front-to-back depth), the same one the box must not enter; the feet are the
    sole from heel to toe with the ankle above it.

    Args:
        ax: matplotlib axes in the x-z plane [m]
        points: (3, len(POINT_NAMES)) positions, rows x, y, z [m]
        color: line colour
        lw: line width [pt]
        height: body height H [m]; from the shank length if None
        outline: also draw the trunk, thigh and shin capsules the box must not enter
        head_radius: override the head radius [m] (default 0.055 H)
    """
    from matplotlib.patches import Circle, Polygon

    if height is None:  # the shank is LENGTH["shank"] H long in the model
        shank = points[[0, 2], POINT_INDEX["knee"]] - points[[0, 2], POINT_INDEX["ankle"]]
        height = float(np.linalg.norm(shank)) / LENGTH["shank"]
    for a, b in STICK_LINKS:
        ends = [POINT_INDEX[a], POINT_INDEX[b]]
        ax.plot(points[0, ends], points[2, ends], color=color, lw=lw,
                solid_capstyle="round")
    heel, ankle, toe = (points[[0, 2], POINT_INDEX[n]] for n in ("heel", "ankle", "toe"))
    ax.add_patch(Polygon(np.array([heel, ankle, toe]), closed=True, fc=color, ec=color,
                         alpha=0.35, lw=lw * 0.6))
    shapes = obstacles(points[:, None, :], height)
    head = shapes[0]
    radius = head.radius if head_radius is None else head_radius
    centre = head.a[0]
    shoulder = points[[0, 2], POINT_INDEX["shoulder"]]
    axis = (centre - shoulder) / max(np.linalg.norm(centre - shoulder), 1e-9)
    neck_end = centre - radius * axis
    ax.plot([shoulder[0], neck_end[0]], [shoulder[1], neck_end[1]], color=color, lw=lw)
    ax.add_patch(Circle(tuple(centre), radius, fill=False, ec=color, lw=lw))
    if outline:
        for shape in shapes[1:]:
            draw_capsule(ax, shape.a[0], shape.b[0], shape.radius, color)


def draw_capsule(ax: Any, a: np.ndarray, b: np.ndarray, radius: float, color: Any,
                 alpha: float = 0.12) -> None:
    """A filled capsule (segment a-b swept by a circle of ``radius`` [m]) on x-z axes."""
    from matplotlib.patches import Polygon

    d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    angle = np.arctan2(d[1], d[0])
    arc = np.linspace(np.pi / 2, 3 * np.pi / 2, 16)
    left = np.asarray(a) + radius * np.c_[np.cos(angle + arc), np.sin(angle + arc)]
    right = np.asarray(b) + radius * np.c_[np.cos(angle + arc + np.pi), np.sin(angle + arc + np.pi)]
    ax.add_patch(Polygon(np.vstack([left, right]), closed=True, fc=color, ec="none",
                         alpha=alpha))


def stick_diagram(solutions: Solution | Sequence[Solution], labels: Sequence[str] | None = None,
                  instants: int = 7, cmap: str = "viridis_r", width: float = 4.2,
                  outline: bool = True) -> Any:
    """The paper's Figure 2: stick figures and box at evenly spaced instants.

    Each figure has its head (the obstacle circle of :mod:`liftsim.body.outline`)
    and feet; the first and last also show the trunk, thigh and shin capsules.

    Args:
        solutions: one lift, or several drawn side by side (same axes scale)
        labels: panel titles
        instants: number of instants from t = 0 to t = T, both included
        cmap: matplotlib colormap running from the first instant to the last
        width: width of one panel [in]
        outline: shade the body capsules at the first and last instant

    Returns:
        The Figure.
    """
    plt = pyplot()
    from matplotlib.patches import Rectangle

    sols, names = solutions_and_labels(solutions, labels)
    if not isinstance(instants, int) or not 2 <= instants <= 50:
        raise InputError("instants", instants, "an integer in [2, 50]")
    fig, axes = plt.subplots(1, len(sols), figsize=(width * len(sols), width * 1.05),
                             sharex=True, sharey=True, squeeze=False)
    colors = plt.get_cmap(cmap)(np.linspace(0.15, 0.95, instants))
    for ax, sol, name in zip(axes[0], sols, names, strict=True):
        draw_layout(ax, sol)
        t = np.linspace(sol.time[0], sol.time[-1], instants)
        s = sol.sample(t)
        path = sol.dense(5)["box_center"]
        ax.plot(path[:, 0], path[:, 1], color="tab:red", lw=1.0, ls="--", label="box centre path")
        for i in range(instants):
            draw_stick(ax, s["points"][:, i, :], color=colors[i], height=sol.subject.height,
                       outline=outline and i in (0, instants - 1))
            c = s["box_center"][i]
            ax.add_patch(Rectangle((c[0] - sol.task.box_width / 2, c[1] - sol.task.box_height / 2),
                                   sol.task.box_width, sol.task.box_height, fill=False,
                                   ec=colors[i], lw=1.0))
        ax.set_title(f"{name}\neffort {sol.effort:.3f} s, {sol.status}", fontsize=10)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("z [m]")
    top = max(max(s.subject.height, float(np.max(s.box_center[:, 1])) + s.task.box_height / 2)
              for s in sols)
    axes[0, 0].set_ylim(-0.05, top + 0.08)
    sm = plt.cm.ScalarMappable(cmap=plt.get_cmap(cmap), norm=plt.Normalize(0, sols[0].time[-1]))
    fig.colorbar(sm, ax=list(axes[0]), shrink=0.7, label="time [s]")
    return fig


#: Horizontal axes of the time histories.
TIME_AXES = ("time", "percent")


def time_histories(solutions: Solution | Sequence[Solution], quantity: str = "angles",
                   labels: Sequence[str] | None = None, per_interval: int = 8,
                   time_axis: str = "time", per_kg: bool = False) -> Any:
    """One quantity against time, one panel per joint, one line per solution.

    Args:
        solutions: one lift or several
        quantity: ``"angles"``, ``"velocities"``, ``"moments"`` or ``"ratios"``
        labels: legend entries
        per_interval: samples per solver interval (the motion is exact between nodes)
        time_axis: ``"time"`` [s] or ``"percent"`` of the lift [%], which lines up
            lifts of different durations
        per_kg: moments divided by body mass [N m/kg], to compare subjects

    Returns:
        The Figure.
    """
    plt = pyplot()
    sols, names = solutions_and_labels(solutions, labels)
    if quantity not in QUANTITIES:
        raise InputError("quantity", quantity, f"one of {tuple(QUANTITIES)}")
    if time_axis not in TIME_AXES:
        raise InputError("time_axis", time_axis, f"one of {TIME_AXES}")
    if per_kg not in (True, False):
        raise InputError("per_kg", per_kg, "True or False")
    key, ylabel, scale = QUANTITIES[quantity]
    if per_kg and quantity == "moments":
        ylabel = "joint moment per body mass [N m/kg]"
    fig, axes = plt.subplots(len(JOINT_NAMES), 1, figsize=(7.0, 8.5), sharex=True)
    for k, (sol, name) in enumerate(zip(sols, names, strict=True)):
        n = len(sol.time) - 1
        t = np.linspace(sol.time[0], sol.time[-1], n * per_interval + 1)
        values = _with_ratio(sol, t)[key] * scale
        if per_kg and quantity == "moments":
            values = values / sol.subject.mass
        x = 100.0 * t / sol.time[-1] if time_axis == "percent" else t
        for j, ax in enumerate(axes):
            ax.plot(x, values[:, j], color=f"C{k}", lw=1.5, label=name)
    for j, ax in enumerate(axes):
        if quantity == "ratios":  # the strength constraint |M/S| <= 1
            for y in (-1.0, 1.0):
                ax.axhline(y, color="tab:red", ls=":", lw=1.0)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_ylabel(JOINT_NAMES[j])
        ax.grid(alpha=0.3)
    axes[0].set_title(ylabel + ("" if quantity != "angles" else ", flexion positive"))
    axes[0].legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("time [s]" if time_axis == "time" else "lift [% of its duration]")
    fig.tight_layout()
    return fig


def box_path(solutions: Solution | Sequence[Solution], labels: Sequence[str] | None = None,
             outlines: int = 9) -> Any:
    """The box centre's path in the sagittal plane with the table and its tolerance band.

    Args:
        solutions: one lift or several (drawn on the same axes, with the first one's table)
        labels: legend entries
        outlines: box outlines drawn at evenly spaced instants along each path

    Returns:
        The Figure.
    """
    plt = pyplot()
    from matplotlib.patches import Rectangle

    sols, names = solutions_and_labels(solutions, labels)
    fig, ax = plt.subplots(figsize=(6.0, 6.0))
    draw_layout(ax, sols[0], tolerance_band=True)
    for k, (sol, name) in enumerate(zip(sols, names, strict=True)):
        path = sol.dense(8)["box_center"]
        ax.plot(path[:, 0], path[:, 1], color=f"C{k}", lw=2.0, label=name)
        for c in sol.sample(np.linspace(sol.time[0], sol.time[-1], outlines))["box_center"]:
            ax.add_patch(Rectangle((c[0] - sol.task.box_width / 2, c[1] - sol.task.box_height / 2),
                                   sol.task.box_width, sol.task.box_height, fill=False,
                                   ec=f"C{k}", lw=0.7, alpha=0.6))
        ax.plot(*path[0], "o", color=f"C{k}", ms=5)
        ax.plot(*path[-1], "s", color=f"C{k}", ms=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x, forward of the ankle [m]")
    ax.set_ylabel("z, above the floor [m]")
    ax.set_title("box centre path (o start, s end) and box outlines")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return fig


def save_all(solutions: Solution | Sequence[Solution], out_dir: str | Path,
             labels: Sequence[str] | None = None, prefix: str = "", dpi: int = 120,
             time_axis: str = "time", per_kg: bool = False) -> list[Path]:
    """Write every figure as PNG.

    Sticks, angles, velocities, moments, ratios, box path and centre of pressure
    (``cop.png``) compare the lifts;
    low-back load and constraint sensitivity are drawn for each lift. A figure
    showing a lift whose solve did not converge is stamped "NOT A VALID LIFT"
    with its status and blocking rule (:mod:`liftsim.plots.stamp`).

    Args:
        solutions: one lift or several (compared in every figure)
        out_dir: folder, created when missing
        labels: names of the lifts
        prefix: file name prefix, e.g. ``"paper_"``
        dpi: resolution [dots per inch]
        time_axis: ``"time"`` or ``"percent"`` for the time histories
        per_kg: moments per body mass [N m/kg]

    Returns:
        The paths written, in that order.
    """
    plt = pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures = {"sticks": stick_diagram(solutions, labels)}
    figures |= {q: time_histories(solutions, q, labels, time_axis=time_axis, per_kg=per_kg)
                for q in QUANTITIES}
    figures["box_path"] = box_path(solutions, labels)
    figures["cop"] = plot_cop(solutions, labels)

    sols, names = solutions_and_labels(solutions, labels)
    # A figure with an unconverged lift in it says so across the figure; the
    # sticks, one panel per lift, across that lift's panel only.
    shared = invalid_text(sols, names)
    for name, fig in figures.items():
        panels = ([ax for ax, s in zip(fig.axes, sols, strict=False) if not s.success]
                  if name == "sticks" else None)
        stamp(fig, shared, panels)
    for k, sol in enumerate(sols):
        suffix = f"_{k + 1}" if len(sols) > 1 else ""
        for name, draw in (("low_back", plot_low_back), ("sensitivity", plot_sensitivity)):
            fig, ax = plt.subplots(figsize=(6.5, 3.8))
            draw(sol, ax)
            figures[f"{name}{suffix}"] = stamp(fig, invalid_text([sol]))
    written = []
    for name, fig in figures.items():
        path = out / f"{prefix}{name}.png"
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
        plt.close(fig)
        written.append(path)
    return written
