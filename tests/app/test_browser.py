"""The workbench in a real browser: Playwright drives Debian's chromium against ``liftsim app``.

The page is set up as a user would (typing, clicking), solved, and checked: the
3-D playback draws something, the verdict's numbers are the command line's for
the same scenario, and bad input and an infeasible task are said at their place.
"""

from __future__ import annotations

import io
import json
import shutil
import subprocess
import time

import numpy as np
import pytest

sync_api = pytest.importorskip("playwright.sync_api")
pytest.importorskip("fastapi")

from test_lifetime import free_port, start_app  # noqa: E402

from liftsim.cli import main  # noqa: E402

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None,
                                reason="chromium is not installed (.ci/run installs it)")
#: Software WebGL, so that meshcat's canvas draws in a headless browser.
FLAGS = ["--headless=new", "--use-angle=swiftshader-webgl", "--enable-unsafe-swiftshader",
         "--no-sandbox", "--disable-background-networking", "--disable-component-update"]
#: A first solve may build kernels on an empty cache; then seconds.
SOLVE_TIMEOUT_MS = 240_000


@pytest.fixture(scope="module")
def server():
    port = free_port()
    proc, _ = start_app("--port", str(port))
    yield f"http://127.0.0.1:{port}"
    proc.terminate()
    try:
        proc.wait(30)
    except subprocess.TimeoutExpired:
        proc.kill()


@pytest.fixture(scope="module")
def page(server):
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        page = browser.new_page(viewport={"width": 1400, "height": 1100})
        outside = []
        page.on("request", lambda r: None if r.url.startswith((server, "data:", "about:",
                                                              "blob:")) else outside.append(r.url))
        page.goto(server + "/")
        page.outside_requests = outside
        yield page
        browser.close()


def wait_for_solve(page, before: str | None) -> str:
    """Wait until a solve newer than job ``before`` has ended; return the page's state."""
    page.wait_for_function(
        "([before]) => document.body.dataset.job && document.body.dataset.job !== before "
        "&& ['lift', 'no-lift', 'input-error'].includes(document.body.dataset.state)",
        arg=[before], timeout=SOLVE_TIMEOUT_MS)
    return page.evaluate("document.body.dataset.state")


def test_the_first_lift_plays_in_3d(page):
    assert wait_for_solve(page, None) == "lift"
    frame = page.frame_locator("#playback")
    frame.locator("canvas").first.wait_for(timeout=60_000)
    page.wait_for_timeout(1500)  # a few animation frames
    assert_drawn(page)
    assert page.outside_requests == [], "nothing is fetched from outside the workbench"


def assert_drawn(page, within_s: float = 30.0) -> None:
    """The playback frame's 3-D view (left of its curves panel) is shaded, not blank.

    Software WebGL on a loaded machine can take seconds for its first frames
    (two lifts' meshes for a comparison), so the view is looked at again, each
    second, until ``within_s`` has passed.
    """
    from PIL import Image

    deadline = time.monotonic() + within_s
    while True:
        png = page.locator("#playback").screenshot()
        pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
        view = pixels[60:, : int(pixels.shape[1] * 0.6)]
        colours = len({tuple(c) for c in view.reshape(-1, 3)[::7]})
        if (colours > 200 and view.std() > 15) or time.monotonic() > deadline:
            break
        page.wait_for_timeout(1000)
    assert colours > 200, "the 3-D view is not blank: body, box, table and floor are shaded"
    assert view.std() > 15


def _set(page, name: str, value: str) -> None:
    page.fill(f"#form [name={name}]", value)
    page.dispatch_event(f"#form [name={name}]", "change")


def test_verdict_numbers_equal_the_cli_s(page, server, tmp_path, capsys):
    page.select_option("#form [name=sex]", "female")
    page.check("#form input[name=by][value=percentile]")
    _set(page, "percentile", "50")
    _set(page, "load", "10")
    _set(page, "top_height", "1.1")
    before = page.evaluate("document.body.dataset.job")
    page.click("#fresh")  # from the library, as liftsim solve starts
    assert wait_for_solve(page, before) == "lift"
    value = {k: float(page.get_attribute(f"#v-{k}", "data-value"))
             for k in ("li", "rwl", "l5s1", "capable-female", "capable-male")}
    shown = {k: page.inner_text(f"#v-{k}") for k in ("li", "rwl", "l5s1", "capable-female",
                                                     "capable-male")}
    href = page.get_attribute("#dl-scenario-toml", "href")
    toml = page.request.get(server + href).text()
    assert "top_height = 1.1" in toml and "load = 10" in toml
    path = tmp_path / "bench.toml"
    path.write_text(toml)
    assert main(["solve", str(path), "--out", str(tmp_path / "out"), "--report", "-q"]) == 0
    report = capsys.readouterr().out
    cli = json.loads((tmp_path / "out" / "solution.json").read_text())
    assert value["li"] == pytest.approx(cli["niosh"]["lifting_index"], rel=1e-6)
    assert value["rwl"] == pytest.approx(cli["niosh"]["rwl_kg"], rel=1e-6)
    assert value["l5s1"] == pytest.approx(cli["peak_l5s1_compression_N"], rel=1e-6)
    for sex in ("female", "male"):
        assert value[f"capable-{sex}"] == pytest.approx(
            cli["percent_capable"]["whole_lift_percent"][sex], rel=1e-6)
    # The one answer: the page's verdict is the CLI's.
    assert page.inner_text("#v-level").startswith(cli["verdict"]["level"] + ":")
    assert cli["verdict"]["reason"] in page.inner_text("#v-level")
    # And as printed: the page's figures are the report's, digit for digit.
    assert f"peak L5/S1 compression {shown['l5s1'].removesuffix(' N')} N" in report
    assert f"RWL {shown['rwl']}, LI {shown['li']}" in report
    assert (f"female {shown['capable-female']}, male {shown['capable-male']}") in report
    # The playback was shot after a table-height change: the workbench's screenshot.
    assert page.outside_requests == []


def test_a_pinned_design_and_the_current_one_play_together(page):
    page.click("#pin")
    pinned = page.evaluate("document.body.dataset.job")
    _set(page, "top_height", "1.0")
    assert wait_for_solve(page, pinned) == "lift"
    compare = page.inner_text("#compare-body")
    assert "L5/S1" in compare, "the verdicts' differences are listed"
    page.click("#both")
    page.wait_for_function("document.querySelector('#playback').src.includes('/api/compare/')")
    frame = page.frame_locator("#playback")
    frame.locator("canvas").first.wait_for(timeout=60_000)
    page.wait_for_timeout(1500)
    assert_drawn(page)
    page.click("#single")
    page.wait_for_function("document.querySelector('#playback').src.includes('/api/result/')")


def test_bad_input_shows_its_message_at_its_field(page):
    lift = page.locator("#v-li").inner_text()
    _set(page, "load", "70")
    page.wait_for_function("document.body.dataset.state === 'input-error'", timeout=20_000)
    message = page.inner_text(".err[data-for='task.load']")
    assert message == "bad input: task.load = 70 is invalid: accepted [0, 60] kg"
    assert "bad" in page.get_attribute("#form [name=load]", "class")
    assert page.locator("#v-li").inner_text() == lift, "the last lift is not replaced"
    assert "stale" in page.get_attribute("#lift", "class"), "but marked as an earlier design's"
    assert page.locator("#stale-note").is_visible()
    _set(page, "load", "10")
    page.wait_for_function("document.body.dataset.state !== 'input-error'", timeout=20_000)
    assert page.inner_text(".err[data-for='task.load']") == ""


def test_an_infeasible_task_names_its_rule_and_shows_no_lift(page):
    before = page.evaluate("document.body.dataset.job")
    # 25 kg from the floor: the knee cannot hold the start posture (a static check).
    _set(page, "load", "25")
    assert wait_for_solve(page, before) == "no-lift"
    assert page.locator("#lift").is_hidden(), "a failed solve is never shown as a lift"
    assert page.locator("#dl-scenario-toml").count() == 0, "nor downloaded as one"
    text = page.inner_text("#blocked")
    assert "No lift: the task is infeasible" in text
    assert "blocking rule: kinetic.strength (every joint moment within its strength)" in text
    assert "what to change: lighten the load" in text
    assert "infeasible (kinetic.strength): knee moment" in text
    _set(page, "load", "10")
    assert wait_for_solve(page, page.evaluate("document.body.dataset.job")) == "lift"
    assert page.locator("#lift").is_visible() and page.locator("#blocked").is_hidden()
