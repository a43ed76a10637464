"""The one-page lift report as a self-contained HTML file (figures inline, no network).

Every figure is a PNG data URI, the style sheet is inline, and nothing is
fetched, so the file can be mailed, archived or printed as it is.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Iterable
from html import escape
from pathlib import Path
from typing import Any

from liftsim.analysis.capability import ASSUMPTIONS, SOURCE
from liftsim.plots._pyplot import pyplot
from liftsim.plots.analysis import plot_low_back, plot_sensitivity
from liftsim.plots.balance import plot_cop
from liftsim.plots.stamp import stamp
from liftsim.plots.sticks import stick_diagram
from liftsim.report.content import (
    NIOSH_VERSUS_BIOMECHANICS,
    balance_summary,
    joint_peaks,
    lift_savings,
    low_back_checks,
    niosh_summary,
    top_constraints,
)
from liftsim.solution import Solution

#: Colour of each verdict level (the stamp's red for a lift that is not valid).
LEVEL_COLOURS = {"acceptable": "#176317", "investigate": "#9a6700", "redesign": "#b00020",
                 "not_valid": "#b00020"}

STYLE = """
body { font: 13px/1.35 system-ui, sans-serif; margin: 18px auto; max-width: 1000px; color: #222 }
h1 { font-size: 20px; margin: 0 0 2px } h2 { font-size: 15px; margin: 12px 0 4px;
 border-bottom: 1px solid #ccc } table { border-collapse: collapse; margin: 3px 0 }
td, th { border: 1px solid #ccc; padding: 2px 6px; text-align: right } th { background: #f2f2f2 }
td.l, th.l { text-align: left } .pass { color: #176317; font-weight: 600 }
.fail { color: #b00020; font-weight: 600 } .grid { display: flex; gap: 14px; flex-wrap: wrap }
.grid > div { flex: 1 1 460px; min-width: 0 } img { max-width: 100%; height: auto }
.small { font-size: 11px; color: #555 } p { margin: 4px 0 } ul { margin: 2px 0 }
.description { font-style: italic } table.nowrap td, table.nowrap th { white-space: nowrap }
.verdict { border: 2px solid; border-radius: 4px; padding: 6px 10px; margin: 6px 0 }
.verdict .level { font-size: 16px; font-weight: 700; text-transform: uppercase }
.stamp { position: fixed; top: 38%; left: 0; right: 0; text-align: center; z-index: 10;
 font: 700 56px system-ui, sans-serif; color: rgba(176, 0, 32, 0.3); transform: rotate(-20deg);
 pointer-events: none }
.banner { background: #b00020; color: #fff; font-weight: 700; padding: 4px 8px }
.details { break-before: page }
@page { size: A4; margin: 7mm }
@media print {
 body { margin: 0; max-width: none; font-size: 9.5px; line-height: 1.2 }
 h1 { font-size: 14px } h2 { font-size: 10.5px; margin: 5px 0 2px }
 td, th { padding: 0 3px } .small { font-size: 8px } .verdict { padding: 2px 6px; margin: 3px 0 }
 .verdict .level { font-size: 12px } .grid { gap: 8px; flex-wrap: nowrap }
 .grid > div { flex: 1 1 50% } .banner { padding: 2px 6px } p { margin: 2px 0 }
 img.keyframes { max-height: 300px } }
"""

def _png(fig: Any, dpi: int = 150, css: str = "plot", mark: str = "") -> str:
    """A matplotlib Figure as an ``<img>`` with a PNG data URI; closes the figure.

    ``mark`` stamps the figure (a lift that is not valid, :func:`liftsim.plots.stamp.stamp`).
    """
    plt = pyplot()
    stamp(fig, mark)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    data = base64.b64encode(buffer.getvalue()).decode("ascii")
    return f'<img alt="figure" class="{css}" src="data:image/png;base64,{data}">'


def _axes_png(draw: Any, *args: Any, size: tuple[float, float] = (4.0, 1.9),
              mark: str = "") -> str:
    # Figures are drawn near the size they print at (half an A4 page is about
    # 3.9 in), so their 7-9 pt labels stay 7-9 pt on paper.
    plt = pyplot()
    fig, ax = plt.subplots(figsize=size)
    draw(*args, ax=ax)
    ax.tick_params(labelsize=7)
    ax.xaxis.label.set_size(8)
    ax.yaxis.label.set_size(8)
    ax.title.set_size(8)
    legend = ax.get_legend()
    if legend is not None:
        for text in legend.get_texts():
            text.set_fontsize(7)
    return _png(fig, mark=mark)


def _table(header: Iterable[str], rows: Iterable[Iterable[Any]], left: int = 1) -> str:
    head = "".join(f'<th class="{"l" if i < left else ""}">{escape(str(h))}</th>'
                   for i, h in enumerate(header))
    body = "".join("<tr>" + "".join(f'<td class="{"l" if i < left else ""}">{c}</td>'
                                    for i, c in enumerate(row)) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _flag(passed: bool) -> str:
    return '<span class="pass">pass</span>' if passed else '<span class="fail">FAIL</span>'


def _verdict_box(sol: Solution) -> str:
    """The answer first: level, reason and, when measures disagree, why."""
    v = sol.verdict
    colour = LEVEL_COLOURS.get(v.level, "#222")
    level = "not a valid lift" if not v.valid else v.level
    return (f'<div class="verdict" style="border-color:{colour}">'
            f'<span class="level" style="color:{colour}">{escape(level)}</span> '
            f"{escape(v.reason if v.valid else v.reason.split(': ', 1)[-1])}"
            + (f"<p>{escape(v.disagreement)}</p>" if v.disagreement else "") + "</div>")


def _measures(sol: Solution) -> str:
    """Each measure of the verdict with its class and limits."""
    rows = []
    for m in sol.verdict.measures:
        limits = (f"{m.investigate:g}" + ("" if m.redesign is None else f" / {m.redesign:g}")
                  + ("" if m.unit in ("-", "%") else f" {m.unit}")
                  + (" %" if m.unit == "%" else ""))
        side = "above" if m.higher_is_worse else "below"
        rows.append((escape(m.label), escape(m.text()),
                     f'<span style="color:{LEVEL_COLOURS[m.level]}">{m.level}</span>',
                     f"{side} {escape(limits)}"))
    return _table(("measure", "value", "class", "investigate / redesign if"), rows)


def _sources(sol: Solution) -> str:
    sources = "; ".join(dict.fromkeys(m.source for m in sol.verdict.measures))
    return (f"<p class=small>Peaks are read on the exact motion between the solver's time "
            f"points. Limits: {escape(sources)}.</p>")


def _inputs(sol: Solution) -> str:
    s, t = sol.subject, sol.task
    table = ("none" if t.table is None else
             f"front edge {t.table.front_edge_x:.3f} m, top {t.table.top_height:.3f} m"
             + (", open below" if t.table.open_below else ", closed below"))

    def posture(p: Any) -> str:
        if p.box_center is not None:
            return f"box centre ({p.box_center[0]:.3f}, {p.box_center[1]:.3f}) m"
        return "segment angles " + ", ".join(f"{a:.1f}" for a in p.segment_angles_deg) + " deg"

    multipliers = {k: v for k, v in s.strength_multiplier.as_dict().items() if v != 1}
    n = t.niosh
    rows = [
        ("subject", f"{s.height:.2f} m, {s.mass:.1f} kg"
                    + (f"; strength multipliers {escape(str(multipliers))}" if multipliers
                       else "")),
        ("strength of", escape(s.strength_label())),
        ("load", f"{t.load:.2f} kg, box {t.box_width:.3f} m x {t.box_height:.3f} m"),
        ("lift", f"in {t.duration:.2f} s from {posture(t.start)} to {posture(t.end)}"),
        ("table", table),
        ("task", f"{n.frequency:g} lifts/min, {escape(str(n.duration))} duration, "
                 f"{escape(str(getattr(n.coupling, 'value', n.coupling)))} coupling, "
                 f"asymmetry {n.asymmetry_origin_deg:g} deg"),
    ]
    return _table(("input", "value"), rows, left=2)


def _joints(sol: Solution) -> str:
    """Per joint: peak |M|/S and when, and the share of women and men strong enough."""
    cap = sol.percent_capable()
    rows = []
    for p in joint_peaks(sol):
        rated = p.joint in cap.per_joint["female"]
        rows.append((p.joint, f"{p.ratio:.2f}", f"{p.percent:.0f}",
                     *((f"{cap.per_joint[sex][p.joint]:.0f}" if rated else "")
                       for sex in ("female", "male"))))
    rows.append(("<b>whole lift</b>", "", "", *(f"<b>{cap.whole_lift[sex]:.0f}</b>"
                                                for sex in ("female", "male"))))
    return _table(("joint", "peak |M|/S", "at % of lift", "women capable %",
                   "men capable %"), rows).replace("<table>", '<table class="nowrap">', 1)


def _peaks(sol: Solution) -> str:
    rows = [(p.joint, f"{p.ratio:.2f}", f"{p.moment:+.0f}", f"{p.strength:.0f}",
             f"{p.time:.2f}", f"{p.percent:.0f}") for p in joint_peaks(sol)]
    return _table(("joint", "peak |M|/S", "M [N m]", "S [N m]", "at [s]", "at [% lift]"), rows)


def _capable_notes(sol: Solution) -> str:
    return (f"<p class=small>Strength distributions: {escape(SOURCE)}. Assumptions: "
            f"{escape('; '.join(ASSUMPTIONS))}.</p>"
            f"<p class=small>Strength modelled in the solve: "
            f"{escape(sol.subject.strength_label())}.</p>")


def _low_back(sol: Solution) -> str:
    checks = low_back_checks(sol)
    if not checks:
        return "<p>No low-back results in this solution.</p>"
    rows = [(c.name, f"{c.value:.0f}", f"{c.limit:.0f}", f"{c.time:.2f}", _flag(c.passed))
            for c in checks]
    return _table(("check", "peak [N]", "limit [N]", "at [s]", ""), rows)


def _niosh(sol: Solution) -> str:
    record = niosh_summary(sol)
    if "error" in record:
        return f"<p>The NIOSH equation does not apply: {escape(record['error'])}</p>"
    o = record["origin"]
    li = record["lifting_index"]
    multipliers = ", ".join(f"{k} {o[k]:.2f}" for k in ("HM", "VM", "DM", "AM", "FM", "CM"))
    a = record["assumptions"]
    return (f"<p><b>RWL {record['rwl_kg']:.1f} kg, LI {li:.2f}</b> "
            f"({_flag(li <= 1.0)} against LI 1) for a {record['load_kg']:.2f} kg load; "
            f"H {100 * record['horizontal_origin_m']:.0f} cm, V "
            f"{100 * record['vertical_origin_m']:.0f} cm at the origin, D "
            f"{100 * abs(record['vertical_destination_m'] - record['vertical_origin_m']):.0f}"
            f" cm; multipliers {multipliers}. Frequency {a['frequency_lifts_per_min']:g} "
            f"lifts/min, {escape(str(a['coupling']))} coupling "
            f"({escape(record['source'])}).</p>")


def _niosh_details(sol: Solution) -> str:
    record = niosh_summary(sol)
    if "error" in record:
        return ""
    assumptions = "".join(f"<li>{escape(k.replace('_', ' '))}: {escape(str(v))}</li>"
                          for k, v in record["assumptions"].items())
    return (f"<p>Assumptions:</p><ul class=small>{assumptions}</ul>"
            f"<p>{escape(NIOSH_VERSUS_BIOMECHANICS)}</p>")


def _balance(sol: Solution) -> str:
    b = balance_summary(sol)
    if "cop_min" not in b:
        return ""
    return (f"<p>Feet from {b['heel_x']:.3f} m (heel) to {b['toe_x']:.3f} m (toe); the centre "
            f"of pressure runs from {b['cop_min']:.3f} to {b['cop_max']:.3f} m, inside the feet "
            f"at {100 * b['inside_share']:.0f} % of the time points (smallest margin "
            f"{1000 * b['margin_min']:.0f} mm; negative = outside: the person would step or "
            "need support).</p>")


def _shapes(sol: Solution, most: int = 3) -> str:
    """What shapes the lift in plain words: the steps that would ease it most."""
    if not sol.success:
        # Multipliers away from an optimum price nothing.
        return ("<p>Not estimated: the solve did not converge, so its multipliers do not "
                "say what the rules cost.</p>")
    found = lift_savings(sol)
    if not found:
        return "<p>No constraint is active: the lift is shaped by the effort alone.</p>"

    def cost(percent: float) -> str:
        if percent >= 50:  # far past where a first-order estimate holds
            return f"far less (first order: {percent:.2g} %, beyond a small change)"
        return f"about {percent:.2g} % less"

    items = "".join(f"<li>{escape(s.group.meaning.capitalize())} ({s.group.active} "
                    f"{'place' if s.group.active == 1 else 'places'}): if "
                    f"{escape(s.change)}, the lift would cost {cost(s.percent)}.</li>"
                    for s in found[:most])
    return (f"<ul>{items}</ul><p class=small>Cost: the criterion (below). First-order "
            "estimates from the solver's multipliers, for small changes; the figure shows "
            "every active rule.</p>")


def _constraints(sol: Solution) -> str:
    groups = top_constraints(sol)
    if not groups:
        return "<p>No constraint is active: the lift is shaped by the effort alone.</p>"
    rows = [(escape(g.name), escape(g.meaning), g.active, f"{g.multiplier_sum:.3g}",
             escape(g.unit)) for g in groups]
    return (_table(("group", "asks that", "active", "criterion saved", "per unit"), rows,
                   left=2)
            + "<p class=small>Criterion saved = first-order decrease of the minimised "
              "criterion if every constraint of the group were relaxed by one unit; compare "
              "within a unit only.</p>")


def _criterion(sol: Solution) -> str:
    """What "effort" means, said once."""
    o = sol.options
    smoothing = (f", plus a smoothing term on the joints' jerk (weight {o.jerk_weight:g}) "
                 "that keeps the motion natural" if o.jerk_weight or o.jerk_change_weight
                 else "")
    if o.box_path_weight:
        smoothing += (f", and one on the box's acceleration (weight {o.box_path_weight:g}), "
                      "which keeps the box on a smooth path as people move a load")
    chosen = ("effort" if o.criterion == "effort"
              else f"the {o.criterion} criterion (the effort is reported all the same)")
    return (f"<p class=small><b>Effort</b>, the criterion: liftsim predicts a lift by optimal "
            f"control of a sagittal 5-link body (Winter's segment table). Among the motions "
            f"that meet the task's rules it picks the one with the least {escape(chosen)}"
            f"{smoothing}. The effort is the time integral of the sum of the squared ratios "
            f"of each joint's moment to its strength: holding every joint at its full "
            f"strength for one second costs 5; this lift costs {sol.effort:.3f}. Strengths "
            f"are model values, not this person's.</p>")


def _details(sol: Solution, name: str) -> str:
    """The optional second page: every number behind the first."""
    return "\n".join([
        '<div class="details">',
        f"<h1>Details: {escape(name)}</h1>",
        '<div class="grid"><div>',
        "<h2>Joint load: peak |moment| / strength</h2>", _peaks(sol),
        "<h2>Percent capable: sources and assumptions</h2>", _capable_notes(sol),
        "</div><div>",
        "<h2>Constraints that shape the lift</h2>", _constraints(sol),
        "</div></div>",
        "<h2>NIOSH lifting equation</h2>", _niosh_details(sol),
        "<h2>Limits of the verdict</h2>", _sources(sol),
        "</div>",
    ])


def render(solution: Solution, title: str | None = None, details: bool = False) -> str:
    """The report of one lift as a self-contained HTML string: one A4 page when printed.

    A solve that did not converge is stamped "NOT A VALID LIFT: <status>, <blocking
    rule>" on every printed page and every figure.

    Args:
        solution: the lift
        title: the heading (default: the scenario's name)
        details: add a second page with the per-joint moments and strengths, the
            sources and assumptions of percent capable and NIOSH, the constraint
            multipliers and the verdict's sources in full
    """
    sol = solution
    name = title or sol.name or "lift"
    created = escape(str(sol.extra.get("created_at", "")))
    description = str(sol.extra.get("description", "")).strip()
    mark = "" if sol.success else sol.verdict.reason
    sections = [
        (f'<div class="stamp">NOT A VALID LIFT</div><p class="banner">{escape(mark)}: this '
         "solve did not converge, so its motion breaks the task's rules; no number below "
         "describes a real lift.</p>") if mark else "",
        f"<h1>liftsim report: {escape(name)}</h1>",
        f'<p class="description">{escape(description)}</p>' if description else "",
        f"<p class=small>{('computed ' + created + '; ') if created else ''}"
        f"{sol.options.intervals} intervals, criterion {escape(sol.options.criterion)}; solver "
        f"status {escape(sol.status)} after {sol.iterations} iterations</p>",
        _verdict_box(sol),
        _measures(sol),
        '<div class="grid"><div>',
        "<h2>Inputs</h2>", _inputs(sol),
        "<h2>Joints: peak |moment| / strength, and percent capable</h2>", _joints(sol),
        "</div><div>",
        _png(stick_diagram(sol, [name], instants=7, width=3.6), css="keyframes", mark=mark),
        "</div></div>",
        '<div class="grid"><div>',
        "<h2>Low back (L5/S1)</h2>", _low_back(sol),
        _axes_png(plot_low_back, sol, size=(4.0, 1.2), mark=mark)
        if sol.l5s1_compression.size else "",
        "</div><div>",
        "<h2>NIOSH lifting equation</h2>", _niosh(sol),
        "<h2>Balance: centre of pressure</h2>", _balance(sol),
        _axes_png(plot_cop, sol, [name], size=(4.2, 1.0), mark=mark) if sol.cop_x.size else "",
        "</div></div>",
        "<h2>What shapes the lift</h2>",
        '<div class="grid"><div>', _shapes(sol), "</div><div>",
        _axes_png(plot_sensitivity, sol, size=(4.0, 1.2), mark=mark)
        if sol.sensitivity and sol.success else "",
        "</div></div>",
        _criterion(sol),
        _sources(sol) if not details else "",
        _details(sol, name) if details else "",
    ]
    return ("<!DOCTYPE html><html lang=en><head><meta charset=utf-8>"
            f"<title>liftsim report: {escape(name)}</title><style>{STYLE}</style></head>"
            "<body>" + "\n".join(s for s in sections if s) + "</body></html>")


def write_report(solution: Solution, path: str | Path, title: str | None = None,
                 details: bool = False) -> Path:
    """Write :func:`render` to ``path``; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render(solution, title, details), encoding="utf-8")
    return path
