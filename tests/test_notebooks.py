"""The tutorial notebooks: committed without outputs, and every cell runs."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted(p.name for p in (ROOT / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_committed_without_outputs(name):
    nb = nbformat.read(ROOT / "notebooks" / name, as_version=4)
    nbformat.validate(nb)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, \
                f"{name}: strip outputs before committing (cell {cell.get('id')})"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_executes(name, monkeypatch, tmp_path):
    # The kernel imports the liftsim of this checkout, and runs where it can write.
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    # Inline figures even when the calling shell sets MPLBACKEND=Agg.
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = nbformat.read(ROOT / "notebooks" / name, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    start = time.perf_counter()
    client.execute()  # a failing cell raises CellExecutionError
    elapsed = time.perf_counter() - start
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if o.output_type == "error"]
    assert not errors
    images = sum("image/png" in o.get("data", {}) for c in nb.cells if c.cell_type == "code"
                 for o in c.outputs)
    assert images >= 1, f"{name} shows its figures"
    # Reported, not asserted: machines are shared and noisy (benchmarks measure speed).
    print(f"{name} executed in {elapsed:.0f} s")


def test_docs_builder_writes_executed_html(tmp_path):
    """``make docs``: a notebook is executed and written as HTML with its output."""
    pytest.importorskip("nbconvert")
    import importlib.util

    spec = importlib.util.spec_from_file_location("build_notebooks",
                                                  ROOT / "docs" / "build_notebooks.py")
    builder = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(builder)
    folder = tmp_path / "nb"
    folder.mkdir()
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# A title"),
                                         nbformat.v4.new_code_cell("print(6 * 7)")])
    nbformat.write(nb, folder / "tiny.ipynb")
    pages = builder.build(notebooks=folder, out=tmp_path / "html")
    assert [p.name for p in pages] == ["tiny.html"]
    text = pages[0].read_text()
    assert "A title" in text and "42" in text, "the page holds the executed output"
    assert nbformat.read(folder / "tiny.ipynb", as_version=4).cells[1].outputs == [], \
        "the source notebook stays without outputs"
