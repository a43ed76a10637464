"""The package's shape: every module imports alone, no import circles, a light core,
and the rooms of liftsim.ocp import one way."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "liftsim"
#: Subpackages that only show or drive results; the core never imports them.
VIEWS = ("liftsim.plots", "liftsim.viewer", "liftsim.report", "liftsim.cli", "liftsim.app")
#: Modules the computing core is made of.
CORE = ("liftsim.body", "liftsim.ocp", "liftsim.analysis", "liftsim.errors", "liftsim.subject",
        "liftsim.task", "liftsim.options", "liftsim.scenario", "liftsim.solution",
        "liftsim._validation", "liftsim._optional")
#: The rooms of liftsim.ocp and what each may import from the other two: the
#: strategy uses the formulation, and the backend's stop flag only (to stop or
#: move a solve that runs); the formulation reaches the backend through its
#: stage library and its oracle only; the backend knows neither.
OCP_ROOMS: dict[str, tuple[str, ...]] = {
    "liftsim.ocp.formulation": ("liftsim.ocp.backend.stage_library",
                                "liftsim.ocp.backend.oracle"),
    "liftsim.ocp.strategy": ("liftsim.ocp.formulation", "liftsim.ocp.backend.stop_flag"),
    "liftsim.ocp.backend": (),
}


def _modules() -> list[str]:
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def _imports(module: str) -> set[str]:
    """liftsim modules that ``module`` imports, at module level or inside functions."""
    path = PACKAGE.parent / Path(*module.split("."))
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    known = set(_modules())
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("liftsim"):
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in known else node.module)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("liftsim")}
    return found - {module}


def _graph() -> dict[str, set[str]]:
    # A subpackage's __init__ re-exports its children; an edge to it from inside the
    # subpackage is the child's own business, so only imports between modules count.
    # The top package is not such a parent: a module that imports ``liftsim`` itself
    # (its version, say) closes a circle through liftsim/__init__.py.
    return {m: {d for d in _imports(m) if d == "liftsim" or not m.startswith(d + ".")}
            for m in _modules()}


def test_the_import_graph_has_no_cycle():
    graph = _graph()
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        path.append(node)
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                cycle = path[path.index(dep):] + [dep]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if state.get(dep) is None:
                visit(dep)
        path.pop()
        state[node] = 2

    for module in graph:
        if module not in state:
            visit(module)


def test_the_core_never_imports_the_views():
    for module, deps in _graph().items():
        if module.startswith(CORE):
            bad = sorted(d for d in deps if d.startswith(VIEWS))
            assert not bad, f"{module} imports {bad}"


def _room(module: str) -> str | None:
    return next((r for r in OCP_ROOMS if module == r or module.startswith(r + ".")), None)


def _room_violations(graph: dict[str, set[str]]) -> list[str]:
    """Imports between the rooms of liftsim.ocp that :data:`OCP_ROOMS` does not allow."""
    bad = []
    for module, deps in graph.items():
        room = _room(module)
        if room is None:
            continue
        for dep in sorted(deps):
            # The subpackage package itself (``from liftsim.ocp import strategy``) counts too.
            other = _room(dep) or ("liftsim.ocp" if dep == "liftsim.ocp" else None)
            if other is None or other == room:
                continue
            if not any(dep == ok or dep.startswith(ok + ".") for ok in OCP_ROOMS[room]):
                bad.append(f"{module} imports {dep}")
    return bad


def test_the_ocp_rooms_import_one_way():
    assert _room_violations(_graph()) == []


def test_every_ocp_module_lives_in_a_room():
    loose = [m for m in _modules() if m.startswith("liftsim.ocp.") and _room(m) is None]
    assert loose == [], f"modules of liftsim.ocp outside its rooms {list(OCP_ROOMS)}: {loose}"


@pytest.mark.parametrize("module, dep", [
    ("liftsim.ocp.formulation.problem", "liftsim.ocp.strategy.solve"),
    ("liftsim.ocp.formulation.rules", "liftsim.ocp.strategy"),
    ("liftsim.ocp.formulation.problem", "liftsim.ocp.backend.kernels"),
    ("liftsim.ocp.formulation.nlp_graph", "liftsim.ocp.backend"),
    ("liftsim.ocp.backend.kernels", "liftsim.ocp.formulation.motion"),
    ("liftsim.ocp.backend.oracle", "liftsim.ocp.strategy.stages"),
    ("liftsim.ocp.strategy.stages", "liftsim.ocp.backend.oracle"),
    ("liftsim.ocp.strategy.solve", "liftsim.ocp"),
])
def test_a_back_import_between_the_rooms_is_caught(module, dep):
    graph = _graph()
    assert module in graph
    graph[module] = graph[module] | {dep}
    assert _room_violations(graph) == [f"{module} imports {dep}"]


def test_function_level_imports_say_why():
    """An import inside a function is an exception to the layering; it carries a comment."""
    for module in _modules():
        path = PACKAGE.parent / Path(*module.split("."))
        path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
        lines = path.read_text().splitlines()
        for node in ast.walk(ast.parse("\n".join(lines))):
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            for inner in ast.walk(node):
                if isinstance(inner, ast.ImportFrom) and (inner.module or "").startswith("liftsim"):
                    above = lines[inner.lineno - 2].strip() if inner.lineno > 1 else ""
                    same = lines[inner.lineno - 1]
                    assert above.startswith("#") or "#" in same, (
                        f"{module}:{inner.lineno} imports {inner.module} inside a function "
                        "without saying why")


@pytest.mark.parametrize("module", [m for m in _modules() if not m.endswith("__main__")])
def test_every_module_imports_alone_in_a_fresh_interpreter(module):
    # ``__main__`` modules run the command line when imported; the CLI tests run them.
    subprocess.run([sys.executable, "-c", f"import {module}"], check=True, timeout=120)


def test_import_liftsim_is_light():
    code = ("import sys, liftsim; heavy = [m for m in ('matplotlib', 'meshcat', 'dask', "
            "'distributed', 'pandas', 'IPython', 'fastapi', 'uvicorn', 'starlette') "
            "if m in sys.modules]; print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True, timeout=120).stdout.strip()
    assert out == ""


def test_every_public_name_is_importable_from_the_top():
    import liftsim

    for name in liftsim.__all__:
        assert getattr(liftsim, name) is not None
