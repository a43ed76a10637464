"""meshcat playback: scene, real-time animation, offline HTML in a real browser, live server."""

from __future__ import annotations

import shutil
import subprocess
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from liftsim.errors import InputError

meshcat = pytest.importorskip("meshcat")
umsgpack = pytest.importorskip("umsgpack")

from liftsim.body.model import load_model  # noqa: E402
from liftsim.viewer import playback as viewer  # noqa: E402
from liftsim.viewer._server import Recorder  # noqa: E402

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-gpu-sandbox", "--disable-background-networking", "--disable-component-update",
    "--disable-sync", "--no-first-run",
]


def _recorded(solutions, **kwargs) -> Recorder:
    recorder = Recorder()
    viewer.populate(meshcat.Visualizer(window=recorder), solutions, **kwargs)
    return recorder


def _objects(recorder: Recorder) -> dict[str, dict]:
    return {path: umsgpack.unpackb(data) for path, data in recorder._objects.items()}


def test_scene_has_body_box_table_floor(paper_solution):
    objects = _objects(_recorded(paper_solution))
    human = load_model(paper_solution.subject.height, paper_solution.subject.mass)
    body = [p for p in objects if "/lift0/body/" in p and "/outline/" not in p]
    assert len(body) == len(human.visual_model().geometryObjects)
    meshes = [p for p in body if objects[p]["object"]["geometries"][0]["type"] == "BufferGeometry"]
    assert len(meshes) == len(body), "every visual is an example-robot-data mesh"
    for name in ("lift0/box", "lift0/table/top", "lift0/table/leg0", "floor", "lift0/box_path"):
        assert any(p.endswith(name) for p in objects), name
    box = next(v for p, v in objects.items() if p.endswith("lift0/box"))["object"]["geometries"][0]
    assert box["width"] == pytest.approx(paper_solution.task.box_width)
    assert box["depth"] == pytest.approx(paper_solution.task.box_height)


def test_outline_head_and_capsules_ride_on_the_joint_frames(paper_solution):
    import pinocchio as pin

    from liftsim.body.outline import CAPSULE_RADIUS, HEAD_RADIUS, obstacles

    recorder = _recorded(paper_solution)
    objects = _objects(recorder)
    height = paper_solution.subject.height
    outline = {p.split("/outline/")[1]: v for p, v in objects.items() if "/outline/" in p}
    assert set(outline) == {"head"} | {f"{n}/{part}" for n in CAPSULE_RADIUS
                                       for part in ("core", "a", "b")}
    head = outline["head"]["object"]["geometries"][0]
    assert head["type"] == "SphereGeometry"
    assert head["radius"] == pytest.approx(HEAD_RADIUS * height)
    for name, r in CAPSULE_RADIUS.items():
        assert outline[f"{name}/core"]["object"]["geometries"][0]["radiusTop"] == pytest.approx(
            r * height)

    def local(key: str) -> np.ndarray:
        """Offset of an outline node in its joint frame, from the recorded transform."""
        path = next(p for p in recorder._transforms if p.endswith("/outline/" + key))
        matrix = np.array(umsgpack.unpackb(recorder._transforms[path])["matrix"])
        return matrix.reshape(4, 4).T[:3, 3]  # three.js matrices are column-major

    # Moved by the joint frames at t = 0, the nodes land on liftsim.body.outline's shapes.
    human = load_model(height, paper_solution.subject.mass)
    data = human.model.createData()
    pin.forwardKinematics(human.model, data, paper_solution.q[0])
    shapes = {s.name: s for s in obstacles(paper_solution.sample(np.array([0.0]))["points"],
                                           height)}
    pose = {j: data.oMi[human.model.getJointId(j)] for j in ("ankle", "knee", "hip")}
    assert pose["hip"].act(local("head"))[[0, 2]] == pytest.approx(shapes["head"].a[0], abs=1e-9)
    for name, joint in (("shin", "ankle"), ("thigh", "knee"), ("trunk", "hip")):
        assert pose[joint].act(local(f"{name}/a"))[[0, 2]] == pytest.approx(shapes[name].a[0],
                                                                           abs=1e-9)
        assert pose[joint].act(local(f"{name}/b"))[[0, 2]] == pytest.approx(shapes[name].b[0],
                                                                           abs=1e-9)


def test_table_closed_below_is_one_block(paper_solution):
    from dataclasses import replace

    task = replace(paper_solution.task, table=replace(paper_solution.task.table, open_below=False))
    closed = replace(paper_solution, task=task)
    objects = _objects(_recorded(closed))
    assert not any("table/leg" in p for p in objects)
    top = next(v for p, v in objects.items() if p.endswith("table/top"))["object"]["geometries"][0]
    assert top["depth"] == pytest.approx(task.table.top_height), "solid from the floor to the top"


def test_animation_runs_at_real_time_and_follows_the_grip(paper_solution):
    recorder = _recorded(paper_solution, fps=25)
    anim = umsgpack.unpackb(recorder._animation)
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    box_clip = next(c for p, c in clips.items() if p.endswith("lift0/box"))
    assert box_clip["fps"] == 25
    keys = box_clip["tracks"][0]["keys"]
    times = np.array([k["time"] for k in keys]) / box_clip["fps"]
    assert times[0] == 0.0
    assert times[-1] == pytest.approx(paper_solution.task.duration)
    assert np.allclose(np.diff(times[:-1]), 1 / 25)
    position = next(t for t in box_clip["tracks"] if t["name"] == ".position")
    first, last = position["keys"][0]["value"], position["keys"][-1]["value"]
    assert [first[0], first[2]] == pytest.approx(paper_solution.box_center[0], abs=1e-6)
    assert [last[0], last[2]] == pytest.approx(paper_solution.box_center[-1], abs=1e-6)
    assert sum(p.count("/body/") for p in clips) == 5, "one animated frame per joint"


def test_side_by_side_and_overlay(paper_solution, paper_no_table_solution):
    both = [paper_solution, paper_no_table_solution]
    side = {p: umsgpack.unpackb(d) for p, d in _recorded(both)._transforms.items()}
    x0 = side[next(p for p in side if p.endswith("/lift0"))]["matrix"][12]
    x1 = side[next(p for p in side if p.endswith("/lift1"))]["matrix"][12]
    assert x1 - x0 > 1.0, "the second lift stands beside the first"
    over = _objects(_recorded(both, layout="overlay"))
    assert sum(p.endswith("table/top") for p in over) == 1, "one shared table"
    ghost = next(v for p, v in over.items() if "/lift1/body/" in p)["object"]["materials"][0]
    assert ghost["transparent"] and ghost["opacity"] < 1


def test_bad_arguments_are_refused(paper_solution):
    with pytest.raises(InputError, match="layout"):
        viewer.to_html(paper_solution, layout="stacked")
    with pytest.raises(InputError, match="fps"):
        viewer.to_html(paper_solution, fps=0)
    with pytest.raises(InputError, match="solutions"):
        viewer.to_html([])
    with pytest.raises(InputError, match="labels"):
        viewer.to_html(paper_solution, labels=["a", "b"])


def test_html_is_self_contained(paper_solution, tmp_path):
    page = viewer.to_html(paper_solution, tmp_path / "lift.html")
    assert (tmp_path / "lift.html").read_text() == page
    assert "MeshCat.Viewer" in page and "handle_command_bytearray" in page
    assert "<script src" not in page and "<link" not in page, "every script is inline"
    scene = page.split("var viewer = new MeshCat.Viewer", 1)[1]  # after meshcat's own script
    for external in ("http://", "https://", "fetch(", "viewer.connect(", "WebSocket"):
        assert external not in scene, external


def _skin_pixels(png: Path) -> tuple[int, float]:
    """Pixels of the body's skin colour below the legend, and the height they span [-]."""
    from PIL import Image

    im = np.asarray(Image.open(png).convert("RGB")).astype(float)[110:]
    r, g, b = im[..., 0], im[..., 1], im[..., 2]
    r1 = np.maximum(r, 1.0)
    skin = (r > 90) & (r > g) & (g > b) & (b / r1 > 0.55) & (b / r1 < 0.85) \
        & (g / r1 > 0.72) & (g / r1 < 0.92)
    rows = np.nonzero(skin.any(axis=1))[0]
    return int(skin.sum()), (rows.max() - rows.min()) / im.shape[0] if rows.size else 0.0


def _screenshot(html: Path, png: Path, profile: Path) -> None:
    cmd = [CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--screenshot={png}",
           "--window-size=800,600", "--virtual-time-budget=1500", html.as_uri() + "#t=1.0"]
    for _attempt in range(3):  # software GL under load occasionally stalls; retry
        try:
            subprocess.run(cmd, capture_output=True, timeout=90, check=False)
        except subprocess.TimeoutExpired:
            continue
        if png.is_file() and png.stat().st_size > 0:
            return
    pytest.fail(f"chromium wrote no screenshot of {html}")


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt-get install chromium;"
                                             " .ci/run installs it)")
def test_exported_html_renders_the_body_in_headless_chromium(paper_solution, tmp_path):
    html = tmp_path / "lift.html"
    viewer.to_html(paper_solution, html)
    png = tmp_path / "lift.png"
    _screenshot(html, png, tmp_path / "profile")
    count, span = _skin_pixels(png)
    assert count > 4000, f"only {count} body-coloured pixels in {png}"
    assert span > 0.3, f"the body spans only {span:.0%} of the picture height"


def _listening_addresses(port: int) -> set[str]:
    """Local addresses listening on a TCP port, from /proc/net/tcp (IPv4, Linux)."""
    found = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        address, hex_port = local.split(":")
        if state == "0A" and int(hex_port, 16) == port:
            found.add(".".join(str(int(address[i:i + 2], 16)) for i in (6, 4, 2, 0)))
    return found


async def _scene_messages(url: str) -> list[dict]:
    """What the server sends a browser that connects: the whole scene, one command each."""
    import asyncio

    from tornado.websocket import websocket_connect

    conn = await websocket_connect(url)
    messages = []
    while True:
        try:
            message = await asyncio.wait_for(conn.read_message(), timeout=3.0)
        except asyncio.TimeoutError:
            break
        if message is None:
            break
        messages.append(umsgpack.unpackb(message))
    conn.close()
    return messages


def test_live_viewer_answers_on_loopback_only(paper_solution):
    import asyncio

    with viewer.show(paper_solution) as live:
        assert live.url.startswith("http://127.0.0.1:")
        page = urllib.request.urlopen(live.url, timeout=10).read().decode()
        assert "MeshCat" in page
        port = int(live.url.split(":")[2].split("/")[0])
        if Path("/proc/net/tcp").is_file():
            assert _listening_addresses(port) == {"127.0.0.1"}
        messages = asyncio.run(_scene_messages(f"ws://127.0.0.1:{port}/"))
        kinds = [m["type"] for m in messages]
        assert kinds.count("set_animation") == 1
        assert sum(k == "set_object" and "/body/" in m["path"]
                   for k, m in zip(kinds, messages, strict=True)) >= 10
        process = live.server.process
    assert process.poll() is not None, "closing the viewer ends its server"


def test_cli_view_writes_html(paper_solution, tmp_path):
    from liftsim.cli import EXIT_INPUT, EXIT_OK, main

    path = paper_solution.to_json(tmp_path / "solution.json")
    out = tmp_path / "lift.html"
    args = ["view", str(path), str(path), "--html", str(out), "--layout", "overlay"]
    assert main(args) == EXIT_OK
    assert out.stat().st_size > 100_000
    assert main(["view", str(tmp_path / "missing.json"), "--html", str(out)]) == EXIT_INPUT


def test_simple_shapes_stand_in_for_meshes(paper_solution, monkeypatch):
    from liftsim.body.model import model_for
    from liftsim.viewer import scene as viewer_scene

    monkeypatch.setattr(viewer_scene, "model_for", lambda s, t: model_for(s, t, "simple"))
    objects = _objects(_recorded(paper_solution))
    kinds = {v["object"]["geometries"][0]["type"] for p, v in objects.items() if "/body/" in p}
    assert kinds == {"BoxGeometry", "CylinderGeometry", "SphereGeometry"}


@pytest.mark.parametrize("height, mass", [(1.55, 50.0), (1.8, 96.8), (1.95, 100.0)])
def test_the_drawn_box_fills_the_gap_between_the_hands(height, mass):
    # Issue 21: the hands sank 2.5 cm into each side of the drawn box.
    from liftsim.viewer.scene import HAND_GAP, _between_hands, _stl

    human = load_model(height, mass)
    elbow = human.model.getJointId("elbow")
    depth = _between_hands(human)
    for obj in human.visual_model().geometryObjects:
        if obj.parentJoint != elbow:
            continue
        v, _ = _stl(obj.meshPath, tuple(float(s) for s in obj.meshScale))
        lateral = np.abs((v @ obj.placement.rotation.T + obj.placement.translation)[:, 1])
        # no vertex of a forearm or hand inside the box; the nearest one touches it
        assert lateral.min() >= depth / 2
    assert 0.21 * height > depth > 0.15 * height and HAND_GAP < 0.005
