"""Stored stage kernels: a problem read back from disk equals one built from scratch."""

from __future__ import annotations

import numpy as np
import pytest

from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import load_model
from liftsim.ocp import kernel_store
from liftsim.ocp.problem import KERNEL_PARTS, StageProblem
from liftsim.ocp.rules import Structure
from liftsim.options import Constraints

N = 4


@pytest.fixture()
def store(tmp_path, monkeypatch):
    monkeypatch.setenv("LIFTSIM_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("LIFTSIM_NO_COMPILE", raising=False)
    return tmp_path


def _structure(**changes) -> Structure:
    base = {"intervals": N, "samples_between_nodes": 1, "constraints": Constraints(),
            "table": True, "open_below": True, "layout_form": "modes"}
    return Structure(**{**base, **changes})


def _inputs(function, rng: np.random.Generator) -> list[np.ndarray]:
    return [rng.uniform(-0.5, 0.5, function.size_in(i)) for i in range(function.n_in())]


def test_a_stored_problem_evaluates_like_a_built_one(store):
    dyn = dynamics_for(load_model(1.8, 96.8))
    built = StageProblem(dyn, _structure())
    files = list(store.glob("problem_*.casadi.gz"))
    assert len(files) == 1 and files[0].name == f"problem_{built.key}.casadi.gz"
    loaded = StageProblem(dyn, _structure())  # a new instance: read from the file
    rng = np.random.default_rng(11)
    for key in ("stage", "last"):
        for part, _ in KERNEL_PARTS:
            a, b = built.kernel[key][part], loaded.kernel[key][part]
            args = _inputs(a, rng)
            for x, y in zip(a(*args) if a.n_out() > 1 else [a(*args)],
                            b(*args) if b.n_out() > 1 else [b(*args)], strict=True):
                np.testing.assert_array_equal(np.array(x), np.array(y))
        assert loaded.kernel[key]["probe_names"] == built.kernel[key]["probe_names"]
    assert loaded.layout == built.layout and loaded.fingerprint() == built.fingerprint()
    assert [g.name for g in loaded.groups] == [g.name for g in built.groups]


def test_the_key_follows_shape_template_and_code(store, monkeypatch):
    dyn = dynamics_for(load_model(1.8, 96.8))
    template = dyn.numbers.template
    key = kernel_store.problem_key(template, _structure())
    assert key == kernel_store.problem_key(template, _structure())
    # Another subject of the same template shares the kernels (its numbers are parameters).
    other = dynamics_for(load_model(1.6, 60.0)).numbers
    assert other.template == template
    assert not np.allclose(other.values, dyn.numbers.values)
    assert kernel_store.problem_key(template, _structure(intervals=N + 1)) != key
    assert kernel_store.problem_key(
        template, _structure(constraints=Constraints().without("box_head"))) != key
    kernel_store.source_digest.cache_clear()
    monkeypatch.setattr(kernel_store, "SOURCES", (*kernel_store.SOURCES, "ocp/solve.py"))
    try:
        assert kernel_store.problem_key(template, _structure()) != key
    finally:
        kernel_store.source_digest.cache_clear()


def test_a_damaged_file_is_rebuilt(store):
    dyn = dynamics_for(load_model(1.8, 96.8))
    built = StageProblem(dyn, _structure(layout_form="disjunction"))
    path = store / f"problem_{built.key}.casadi.gz"
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])  # a full disk, say
    names = tuple(k + s for k in ("stage", "last") for _, s in KERNEL_PARTS)
    assert kernel_store.load(built.key, names) is None
    again = StageProblem(dyn, _structure(layout_form="disjunction"))
    assert again.nw == built.nw
    assert kernel_store.load(built.key, names) is not None  # written whole again


def test_no_compile_leaves_the_store_alone(store, monkeypatch):
    monkeypatch.setenv("LIFTSIM_NO_COMPILE", "1")
    StageProblem(dynamics_for(load_model(1.8, 96.8)), _structure())
    assert not list(store.glob("problem_*"))
