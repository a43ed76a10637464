"""Rendered URDFs kept on disk: the same text as a fresh render, rendered again when stale."""

from __future__ import annotations

from liftsim.body import model
from liftsim.body.rendered import cached_render, render_key


def test_a_stored_urdf_is_the_rendered_one(tmp_path, monkeypatch):
    monkeypatch.setenv("LIFTSIM_CACHE_DIR", str(tmp_path))
    model.render_urdf.cache_clear()
    first = model.render_urdf(1.71, 63.0)
    stored = list(tmp_path.glob("urdf_*.urdf"))
    assert len(stored) == 1 and stored[0].read_text() == first
    model.render_urdf.cache_clear()
    calls = []
    monkeypatch.setattr(model, "_render", lambda arguments: calls.append(arguments) or "")
    assert model.render_urdf(1.71, 63.0) == first and calls == []  # read, not rendered
    model.render_urdf.cache_clear()


def test_the_key_follows_the_arguments_and_the_xacro(tmp_path):
    xacro = tmp_path / "body.xacro"
    xacro.write_text("<robot name='a'/>")
    a = render_key(xacro, {"height": "1.7"})
    assert a == render_key(xacro, {"height": "1.7"})
    assert a != render_key(xacro, {"height": "1.8"})
    xacro.write_text("<robot name='b'/>")
    assert a != render_key(xacro, {"height": "1.7"})


def test_missing_meshes_or_a_torn_file_mean_a_new_render(tmp_path):
    xacro = tmp_path / "body.xacro"
    xacro.write_text("<robot/>")
    mesh = tmp_path / "foot.stl"
    mesh.write_text("solid")
    text = f'<robot><mesh filename="file://{mesh}"/></robot>'
    renders = []

    def render() -> str:
        renders.append(1)
        return text

    assert cached_render(xacro, {}, render, tmp_path) == text
    assert cached_render(xacro, {}, render, tmp_path) == text and len(renders) == 1
    mesh.unlink()
    assert cached_render(xacro, {}, render, tmp_path) == text and len(renders) == 2
    stored = next(tmp_path.glob("urdf_*.urdf"))
    stored.write_text("")  # an empty or foreign file is not a URDF
    mesh.write_text("solid")
    assert cached_render(xacro, {}, render, tmp_path) == text and len(renders) == 3
    assert not list(tmp_path.glob(".urdf-*"))


def test_an_unwritable_folder_only_costs_the_render(tmp_path):
    xacro = tmp_path / "body.xacro"
    xacro.write_text("<robot/>")
    blocked = tmp_path / "file-not-folder"
    blocked.write_text("x")
    assert cached_render(xacro, {}, lambda: "<robot/>", blocked) == "<robot/>"
