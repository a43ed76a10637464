"""The kernel cache folder: counted by kind, cleared of liftsim's files only."""

from __future__ import annotations

from liftsim.cli import main
from liftsim.ocp import cache


def _fill(folder):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "kernels_aa.so").write_bytes(b"k" * 3000)
    (folder / "kernels_aa.lock").write_text("")
    (folder / "lift_bb.so").write_bytes(b"o" * 2000)
    (folder / "rnea_cc.so").write_bytes(b"r" * 500)
    (folder / "problem_dd.casadi.gz").write_bytes(b"p" * 1000)
    (folder / "urdf_ee.urdf").write_text("<robot/>")
    (folder / ".urdf-ff.tmp").write_text("<rob")
    (folder / ".build-xyz").mkdir()
    (folder / ".build-xyz" / "lift.c").write_text("int x;")
    (folder / "notes.txt").write_text("not ours")


def test_contents_count_and_size_each_kind(tmp_path):
    _fill(tmp_path)
    got = cache.contents(tmp_path)
    assert got.counts == {"kernel libraries": 1, "stored problems": 1, "rendered models": 1,
                          "other libraries": 2}
    assert got.sizes == {"kernel libraries": 3000, "stored problems": 1000,
                         "rendered models": 8, "other libraries": 2500}
    assert got.total_bytes == 6508
    lines = got.summary().splitlines()
    assert str(tmp_path) in lines[0] and lines[-1].split()[:2] == ["total", "5"]


def test_a_missing_folder_is_empty(tmp_path):
    assert cache.contents(tmp_path / "never").total_bytes == 0


def test_clear_removes_liftsims_files_and_keeps_the_rest(tmp_path):
    _fill(tmp_path)
    before = cache.clear(tmp_path)
    assert sum(before.counts.values()) == 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_the_command_shows_and_clears_the_folder(tmp_path, monkeypatch, capsys):
    _fill(tmp_path)
    monkeypatch.setenv("LIFTSIM_CACHE_DIR", str(tmp_path))
    assert main(["cache"]) == 0
    shown = capsys.readouterr().out
    assert str(tmp_path) in shown and "kernel libraries" in shown
    assert main(["cache", "--clear"]) == 0
    assert "cleared 5 files" in capsys.readouterr().out
    assert cache.contents(tmp_path).total_bytes == 0
