"""The one-page lift report: its numbers, its self-contained HTML, the CLI, Chromium."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from liftsim.analysis.lowback import ACTION_LIMIT, MAX_PERMISSIBLE_LIMIT, SHEAR_LIMIT  # noqa: E402
from liftsim.report import render, to_pdf, write_report  # noqa: E402
from liftsim.report.content import (  # noqa: E402
    balance_summary,
    joint_peaks,
    low_back_checks,
    top_constraints,
)

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def test_joint_peaks_are_the_exact_peaks_with_their_time(small_solution):
    peaks = joint_peaks(small_solution)
    # Read between the nodes too, so never below the node peaks.
    assert all(p.ratio >= r - 1e-9 for p, r in zip(peaks, small_solution.peak_ratios, strict=True))
    for j, p in enumerate(peaks):
        at = small_solution.sample(np.array([p.time]))
        assert abs(p.moment) / p.strength == pytest.approx(p.ratio)
        assert p.moment == pytest.approx(at["moments"][0, j])
        assert p.percent == pytest.approx(100 * p.time / small_solution.task.duration)


def test_low_back_flags_follow_the_limits(small_solution):
    comp, mpl, shear = low_back_checks(small_solution)
    assert comp.value >= small_solution.peak_l5s1_compression - 1e-6
    assert comp.value == pytest.approx(small_solution.exact_peaks.compression)
    assert (comp.limit, mpl.limit, shear.limit) == (ACTION_LIMIT, MAX_PERMISSIBLE_LIMIT,
                                                    SHEAR_LIMIT)
    assert comp.passed == (comp.value <= 3400) and mpl.passed == (mpl.value <= 6400)
    assert shear.value >= np.abs(small_solution.l5s1_shear).max() - 1e-6


def test_balance_and_constraints(small_solution):
    b = balance_summary(small_solution)
    assert b["heel_x"] < 0 < b["toe_x"], "the ankle is over the foot"
    inside = (small_solution.cop_x >= b["heel_x"]) & (small_solution.cop_x <= b["toe_x"])
    assert b["inside_share"] == pytest.approx(inside.mean())
    top = top_constraints(small_solution, per_unit=2)
    assert top and all(sum(t.unit == g.unit for t in top) <= 2 for g in top)


def test_report_html_is_self_contained_and_complete(small_solution):
    page = render(small_solution)
    assert "<script src" not in page and "<link" not in page
    assert not re.search(r"(src|href)=\"https?:", page), "nothing is fetched"
    assert page.count("data:image/png;base64,") >= 4, "sticks, L5/S1, CoP, sensitivity"
    for text in ("paper_lift", "3400", "6400", "1000", "RWL", "Frequency", "coupling",
                 "heel", "peak |M|/S", "percent capable", "Anderson",
                 "strength of", "the paper&#x27;s subject", "shoulder", "elbow",
                 "<b>Effort</b>, the criterion"):
        assert text in page, text
    # The details page holds the rest, and only when asked.
    assert 'class="details"' not in page and "can disagree" not in page
    full = render(small_solution, details=True)
    for text in ("can disagree", "Harbo", "M [N m]", "criterion saved", "per unit", "box_table",
                 "asymmetry deg"):
        assert text in full, text
    li = small_solution.niosh().lifting_index
    assert f"LI {li:.2f}" in page
    # The verdict comes first, and a converged lift carries no stamp.
    verdict = small_solution.verdict
    assert page.index(verdict.reason) < page.index("<h2>Inputs</h2>")
    assert "NOT A VALID LIFT" not in page


@pytest.fixture(scope="module")
def failed_solution():
    """The paper's lift stopped after two iterations: not converged."""
    from dataclasses import replace

    from helpers import PAPER_TOML

    from liftsim.ocp.strategy.solve import solve
    from liftsim.scenario import load_scenario

    s = load_scenario(PAPER_TOML)
    sol = solve(s.subject, s.task, replace(s.options, intervals=12, max_iterations=2,
                                           atlas_starts=0))
    assert not sol.success
    return sol


def test_a_failed_solve_is_refused_unless_forced_and_then_stamped(failed_solution, tmp_path,
                                                                  capsys):
    from liftsim.cli import EXIT_OK, EXIT_SOLVER, main

    path = failed_solution.to_json(tmp_path / "solution.json")
    out = tmp_path / "report.html"
    assert main(["report", str(path), "-o", str(out)]) == EXIT_SOLVER
    err = capsys.readouterr().err
    assert failed_solution.status in err and failed_solution.blocking in err and "--force" in err
    assert not out.exists()
    assert main(["report", str(path), "-o", str(out), "--force"]) == EXIT_OK
    page = out.read_text()
    stamp = f"NOT A VALID LIFT: {failed_solution.status}, {failed_solution.blocking}"
    assert stamp in page and 'class="stamp"' in page  # fixed: repeated on every printed page
    # Every figure is stamped too: drawn again with the stamp, its PNG differs.
    from liftsim.plots.stamp import invalid_text

    assert invalid_text([failed_solution]) == stamp


def test_a_sweep_manifest_given_to_report_is_named(tmp_path, capsys):
    from liftsim.cli import EXIT_INPUT, main

    manifest = tmp_path / "sweep.json"
    manifest.write_text('{"name": "s", "axes": ["task.load"], "base": {}, "cases": []}')
    assert main(["report", str(manifest)]) == EXIT_INPUT
    err = capsys.readouterr().err
    assert "sweep's manifest" in err and "solutions/<case_id>.json" in err


def test_cli_report_and_missing_file(small_solution, tmp_path):
    from liftsim.cli import EXIT_INPUT, EXIT_OK, main

    path = small_solution.to_json(tmp_path / "solution.json")
    out = tmp_path / "r" / "report.html"
    assert main(["report", str(path), "-o", str(out)]) == EXIT_OK
    assert "liftsim report: paper_lift" in out.read_text()
    assert main(["report", str(tmp_path / "nope.json"), "-o", str(out)]) == EXIT_INPUT


def _red_and_ink(png: Path) -> tuple[int, float]:
    """FAIL-red pixels, and the share of rows with any dark ink."""
    from PIL import Image

    im = np.asarray(Image.open(png).convert("RGB")).astype(int)
    r, g, b = im[..., 0], im[..., 1], im[..., 2]
    red = (r > 150) & (g < 60) & (b < 80)
    ink = (r + g + b) < 300
    return int(red.sum()), float(ink.any(axis=1).mean())


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_report_renders_in_headless_chromium(small_solution, tmp_path):
    html = write_report(small_solution, tmp_path / "report.html")
    png = tmp_path / "report.png"
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
           "--disable-background-networking", f"--user-data-dir={tmp_path / 'profile'}",
           f"--screenshot={png}", "--window-size=1000,2400", html.as_uri()]
    subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    assert png.is_file(), "chromium wrote no screenshot"
    red, ink = _red_and_ink(png)
    failing = sum(not c.passed for c in low_back_checks(small_solution))
    # The compression of this lift exceeds 3400 N, so its flag shows in red.
    assert failing >= 1 and red > 50
    assert ink > 0.3, "text and figures fill the page"


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_report_prints_to_pdf(small_solution, tmp_path):
    html = write_report(small_solution, tmp_path / "report.html")
    pdf = to_pdf(html, tmp_path / "report.pdf")
    data = pdf.read_bytes()
    assert data.startswith(b"%PDF") and len(data) > 20_000


def _stamp_pixels(png: Path) -> int:
    """Pixels of the stamp's own red (#b00020), which no plot colour comes near."""
    from PIL import Image

    im = np.asarray(Image.open(png).convert("RGB")).astype(int)
    return int((np.abs(im - np.array([176, 0, 32])).max(axis=-1) <= 12).sum())


def test_plots_of_a_failed_solve_are_stamped(failed_solution, small_solution, tmp_path):
    from liftsim.plots.sticks import save_all

    bad = {p.stem: p for p in save_all(failed_solution, tmp_path / "bad")}
    good = {p.stem: p for p in save_all(small_solution, tmp_path / "good")}
    for name in ("sticks", "moments", "low_back", "cop"):
        assert _stamp_pixels(bad[name]) > 200, name
        assert _stamp_pixels(good[name]) == 0, name
    # Several lifts in one figure: the stamp names the one that failed.
    both = {p.stem: p for p in save_all([small_solution, failed_solution], tmp_path / "both",
                                        ["ok", "stopped"])}
    assert _stamp_pixels(both["sticks"]) > 200 and _stamp_pixels(both["low_back_1"]) == 0
    # ... and in the sticks, one panel per lift, only across the failed lift's panel
    from PIL import Image

    im = np.asarray(Image.open(both["sticks"]).convert("RGB")).astype(int)
    # the diagonal stamp's red at alpha 0.35 over the white background
    pink = 255 - 0.35 * (255 - np.array([176, 0, 32]))
    stamped = np.abs(im - pink).max(axis=-1) <= 20
    left, right = np.array_split(stamped, 2, axis=1)
    assert right.sum() > 200 and left.sum() < right.sum() / 20, (left.sum(), right.sum())


def test_report_is_written_for_a_reader(small_solution):
    """Description, positions to the millimetre, what shapes the lift in steps of 1 cm."""
    from dataclasses import replace

    from liftsim.analysis.sensitivity import objective_of
    from liftsim.report.content import lift_savings

    sol = replace(small_solution, extra={**small_solution.extra,
                                         "description": "Boxes <onto> the shelf"})
    page = render(sol)
    assert '<p class="description">Boxes &lt;onto&gt; the shelf</p>' in page
    x, z = sol.task.start.box_center
    assert f"box centre ({x:.3f}, {z:.3f}) m" in page
    assert f"top {sol.task.table.top_height:.3f} m" in page
    assert "effort saved" not in page and "per m" not in page
    found = lift_savings(sol)
    table = next(s for s in found if s.group.name == "layout.box_table")
    # 1 cm of box-table clearance: the multiplier sum [per m] times 0.01 m, over the
    # objective the multipliers are derivatives of.
    expected = 100 * sol.sensitivity["layout.box_table"]["multiplier_sum"] * 0.01
    assert table.percent == pytest.approx(expected / objective_of(sol))
    assert table.change == "the box could pass 1 cm closer to the table"
    assert [s.percent for s in found] == sorted((s.percent for s in found), reverse=True)
    top = found[0]
    assert f"if {top.change}, the lift would cost about {top.percent:.2g} % less" in page


def test_sensitivity_figure_keeps_its_legend_off_the_bars(small_solution):
    import matplotlib

    matplotlib.use("Agg")
    from liftsim.plots.analysis import plot_sensitivity
    from liftsim.report.content import lift_savings

    ax = plot_sensitivity(small_solution)
    assert ax.get_legend() is None, "each bar names its step instead"
    widths = [p.get_width() for p in ax.patches]
    assert widths == pytest.approx([s.percent for s in lift_savings(small_solution)])
    labels = [t.get_text() for t in ax.texts]
    assert any(text.endswith("% per 1 cm") for text in labels)


def _pdf_pages(pdf: Path) -> int:
    """Page objects in a PDF (``/Type /Page``, not the ``/Pages`` tree node)."""
    return len(re.findall(rb"/Type\s*/Page(?![a-zA-Z])", pdf.read_bytes()))


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_pdf_is_one_a4_page_and_details_add_one(paper_solution, failed_solution, tmp_path):
    """The full-size paper lift and a --force report of a failed solve both print on one page."""
    from dataclasses import replace

    from helpers import PAPER_TOML

    from liftsim.scenario import load_scenario

    description = load_scenario(PAPER_TOML).description
    assert description, "the shipped scenario describes itself"
    for name, sol in (("paper", paper_solution), ("failed", failed_solution)):
        sol = replace(sol, extra={**sol.extra, "name": "paper_lift", "description": description})
        pdf = to_pdf(write_report(sol, tmp_path / f"{name}.html"), tmp_path / f"{name}.pdf")
        assert _pdf_pages(pdf) == 1, name
        data = pdf.read_bytes()
        # A4 in points (595 x 842), as @page asks.
        box = re.search(rb"/MediaBox\s*\[\s*0\s+0\s+([\d.]+)\s+([\d.]+)", data)
        assert box and [float(v) for v in box.groups()] == pytest.approx([595, 842], abs=1), name
        more = to_pdf(write_report(sol, tmp_path / f"{name}_d.html", details=True),
                      tmp_path / f"{name}_d.pdf")
        assert _pdf_pages(more) == 2, name
