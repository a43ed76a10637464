"""Compiled, cached kernels: equal to the uncompiled functions, built once, safe without cc."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from liftsim.body.dynamics import dynamics_for
from liftsim.errors import InputError
from liftsim.ocp.backend import kernels, toolchain

needs_compiler = pytest.mark.skipif(kernels.find_compiler() is None, reason="no C compiler")

#: A process that compiles the reference subject's RNEA and reports on it.
CHILD = textwrap.dedent("""
    import json, sys
    from pathlib import Path
    from liftsim.body.dynamics import dynamics_for
    from liftsim.body.model import load_model
    from liftsim.ocp.backend import kernels, toolchain
    kernel = kernels.compiled(dynamics_for(load_model(1.8, 96.8)).rnea,
                              cache_dir=Path(sys.argv[1]))
    tau = kernel([0.1, 0.5, 0.3, 1.0, 0.8], [0.2] * 5, [1.0] * 5, 8.86, [0.0, 0.0, -20.0])
    print(json.dumps({"compiled": kernels.is_compiled(kernel), "builds": kernels.build_count(),
                      "tau": [float(t) for t in tau.full().ravel()]}))
""")


@pytest.fixture(autouse=True)
def _fresh_state(monkeypatch):
    """Each test sees no memo of loaded libraries and no earlier warnings."""
    monkeypatch.setattr(kernels, "_loaded", {})
    monkeypatch.setattr(kernels, "_warned", set())
    monkeypatch.setattr(kernels, "_pace", {})
    monkeypatch.delenv(kernels.ENV_NO_COMPILE, raising=False)


@pytest.fixture(scope="module")
def rnea(reference_human):
    return dynamics_for(reference_human).rnea


def _random_args(function: ca.Function, rng: np.random.Generator) -> list[np.ndarray]:
    return [rng.normal(size=function.size_in(i)) for i in range(function.n_in())]


def _outputs(function: ca.Function, args: list) -> list[np.ndarray]:
    out = function.call([ca.DM(a) for a in args])
    return [np.array(o.full()) for o in out]


def _child(cache: Path, env: dict | None = None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", CHILD, str(cache)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, **(env or {})})


def _report(proc: subprocess.Popen) -> dict:
    import json

    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1])


@needs_compiler
def test_compiled_rnea_and_its_derivatives_equal_the_virtual_machine(rnea, tmp_path):
    kernel = kernels.compiled(rnea, cache_dir=tmp_path)
    assert kernels.is_compiled(kernel) and not kernels.is_compiled(rnea)
    assert kernel.name_in() == rnea.name_in() and kernel.name_out() == rnea.name_out()
    rng = np.random.default_rng(11)
    pairs = [(kernel, rnea), (kernel.forward(1), rnea.forward(1)),
             (kernel.reverse(1), rnea.reverse(1)),
             (kernel.reverse(1).forward(1), rnea.reverse(1).forward(1))]
    for ours, reference in pairs:
        for _ in range(20):
            args = _random_args(reference, rng)
            for a, b in zip(_outputs(ours, args), _outputs(reference, args), strict=True):
                np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)


@needs_compiler
def test_an_mx_graph_over_the_mapped_kernel_has_the_exact_jacobian_and_hessian(rnea, tmp_path):
    # What nlpsol does with an MX NLP over compiled kernels: differentiate the
    # graph twice. The compiled and the SX kernel must give the same numbers.
    kernel = kernels.compiled(rnea, cache_dir=tmp_path)
    nodes = 7
    z = ca.MX.sym("z", 15, nodes)
    rng = np.random.default_rng(3)
    weights = rng.uniform(0.5, 2.0, size=(5, 1))

    def derivatives(fun: ca.Function) -> ca.Function:
        tau = fun.map(nodes)(z[0:5, :], z[5:10, :], z[10:15, :], 8.86, np.zeros(3))
        cost = ca.sum2(ca.sum1(weights * tau**2))
        flat = ca.vec(z)
        return ca.Function("d", [z], [ca.jacobian(ca.vec(tau), flat), ca.hessian(cost, flat)[0]])

    ours, reference = derivatives(kernel), derivatives(rnea)
    for _ in range(5):
        point = rng.normal(size=(15, nodes))
        for a, b in zip(_outputs(ours, [point]), _outputs(reference, [point]), strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-8)


@needs_compiler
def test_a_second_process_loads_the_library_without_building_it(tmp_path):
    first = _report(_child(tmp_path))
    libraries = list(tmp_path.glob("rnea_*.so"))
    assert first["compiled"] and first["builds"] == 1 and len(libraries) == 1
    stamp = libraries[0].stat().st_mtime_ns
    second = _report(_child(tmp_path))
    assert second["compiled"] and second["builds"] == 0
    assert libraries[0].stat().st_mtime_ns == stamp
    np.testing.assert_array_equal(second["tau"], first["tau"])


@needs_compiler
def test_two_processes_compiling_at_once_build_one_library(tmp_path):
    # A compiler that is slow and counts its builds, so the two processes overlap.
    real = kernels.find_compiler().command[0]
    count = tmp_path / "compiles.log"
    slow = tmp_path / "slowcc"
    # A build compiles each function's file (-c), then links them once.
    slow.write_text(textwrap.dedent(f"""\
        #!/bin/sh
        case " $* " in *" --version "*) ;; *" -c "*) sleep 2 ;;
            *) echo link >> {count}; sleep 2 ;; esac
        exec {real} "$@"
    """))
    slow.chmod(0o755)
    cache = tmp_path / "cache"
    procs = [_child(cache, {"CC": str(slow)}) for _ in range(2)]
    reports = [_report(p) for p in procs]
    assert sum(r["builds"] for r in reports) == 1
    assert count.read_text().count("link") == 1
    assert len(list(cache.glob("rnea_*.so"))) == 1
    assert not list(cache.glob(".build-*")), "temporary build folders are cleaned up"
    assert all(r["compiled"] for r in reports)
    np.testing.assert_array_equal(reports[0]["tau"], reports[1]["tau"])


def test_without_a_compiler_the_function_itself_is_returned_with_one_warning(
        rnea, tmp_path, monkeypatch, caplog):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    with caplog.at_level(logging.WARNING, logger=kernels.__name__):
        first = kernels.compiled(rnea, cache_dir=tmp_path)
        second = kernels.compiled(rnea, cache_dir=tmp_path)
    assert first is rnea and second is rnea
    assert len([r for r in caplog.records if "no C compiler" in r.getMessage()]) == 1
    assert not list(tmp_path.iterdir())


def test_a_path_without_compilers_falls_back_too(rnea, tmp_path, monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    assert kernels.find_compiler() is None
    assert kernels.compiled(rnea, cache_dir=tmp_path) is rnea


def test_a_failing_compiler_falls_back_with_a_warning(rnea, tmp_path, monkeypatch, caplog):
    broken = tmp_path / "brokencc"
    broken.write_text('#!/bin/sh\n[ "$1" = "--version" ] && echo broken 1.0 && exit 0\n'
                      'echo "internal compiler error" >&2\nexit 3\n')
    broken.chmod(0o755)
    monkeypatch.setenv("CC", str(broken))
    with caplog.at_level(logging.WARNING, logger=kernels.__name__):
        result = kernels.compiled(rnea, cache_dir=tmp_path / "cache")
    assert result is rnea
    messages = [r.getMessage() for r in caplog.records]
    assert len(messages) == 1 and "internal compiler error" in messages[0]
    assert not list((tmp_path / "cache").glob("*.so"))


def test_compilation_can_be_switched_off(rnea, tmp_path, monkeypatch):
    monkeypatch.setenv(kernels.ENV_NO_COMPILE, "1")
    assert kernels.compilation_disabled()
    assert kernels.compiled(rnea, cache_dir=tmp_path) is rnea
    assert not list(tmp_path.iterdir())
    monkeypatch.setenv(kernels.ENV_NO_COMPILE, "0")
    assert not kernels.compilation_disabled()


@needs_compiler
def test_an_unloadable_cached_library_is_rebuilt(tmp_path):
    first = _report(_child(tmp_path))
    (library,) = tmp_path.glob("rnea_*.so")
    # Replaced, not overwritten in place: a loaded library must never change under
    # a process that maps it, and liftsim itself only ever replaces files.
    junk = tmp_path / "junk"
    junk.write_bytes(b"not a shared library")
    os.replace(junk, library)
    second = _report(_child(tmp_path))
    assert second["compiled"] and second["builds"] == 1
    np.testing.assert_array_equal(second["tau"], first["tau"])


@needs_compiler
def test_the_key_follows_the_function_and_the_options(rnea):
    compiler = kernels.find_compiler()
    x = ca.SX.sym("x")
    one, two = ca.Function("k", [x], [2 * x]), ca.Function("k", [x], [3 * x])
    keys = {kernels.cache_key([one], True, compiler), kernels.cache_key([two], True, compiler),
            kernels.cache_key([one], False, compiler),
            kernels.cache_key([one], True, compiler, flags=("-O2", "-fPIC", "-shared"))}
    assert len(keys) == 4
    again = ca.Function("k", [x], [2 * x])
    assert kernels.cache_key([again], True, compiler) == kernels.cache_key([one], True, compiler)
    # A fingerprint stands in for the bodies, not for the signatures.
    assert (kernels.cache_key([one], True, compiler, fingerprint="v1")
            == kernels.cache_key([two], True, compiler, fingerprint="v1"))
    assert (kernels.cache_key([one], True, compiler, fingerprint="v1")
            != kernels.cache_key([one], True, compiler, fingerprint="v2"))
    y = ca.SX.sym("y", 2)
    wider = ca.Function("k", [y], [2 * y[0]])
    assert (kernels.cache_key([one], True, compiler, fingerprint="v1")
            != kernels.cache_key([wider], True, compiler, fingerprint="v1"))


def test_the_cache_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(kernels.ENV_CACHE_DIR, str(tmp_path / "mine"))
    assert kernels.cache_directory() == tmp_path / "mine"
    monkeypatch.delenv(kernels.ENV_CACHE_DIR)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert kernels.cache_directory() == tmp_path / "xdg" / "liftsim" / "kernels"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert kernels.cache_directory() == Path.home() / ".cache" / "liftsim" / "kernels"


def test_only_casadi_functions_are_accepted():
    with pytest.raises(InputError, match="function"):
        kernels.compiled(lambda x: x)  # type: ignore[arg-type]


@needs_compiler
def test_a_build_clears_folders_that_killed_builds_left_behind(tmp_path):
    old, recent = tmp_path / ".build-old", tmp_path / ".build-recent"
    old.mkdir()
    recent.mkdir()  # may belong to a build running now
    day_ago = old.stat().st_mtime - 2 * 86400
    os.utime(old, (day_ago, day_ago))
    x = ca.SX.sym("x")
    kernels.compiled(ca.Function("tiny", [x], [x**2]), cache_dir=tmp_path)
    assert not old.exists() and recent.exists()


@needs_compiler
def test_cflags_choose_the_optimisation_and_enter_the_key(monkeypatch):
    compiler = kernels.find_compiler()
    x = ca.SX.sym("x")
    one = ca.Function("k", [x], [2 * x])
    monkeypatch.setenv(kernels.ENV_CFLAGS, "")
    assert kernels.compile_flags() == (*kernels.OPTIMISATION, "-fPIC", "-shared")
    default = kernels.cache_key([one], True, compiler)
    monkeypatch.setenv(kernels.ENV_CFLAGS, "-O2 -march=native")
    assert kernels.compile_flags() == ("-O2", "-march=native", "-fPIC", "-shared")
    assert kernels.cache_key([one], True, compiler) != default


def _two_kernels() -> list[ca.Function]:
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p")
    return [ca.Function("ktest_value", [x, p], [ca.sin(x) * p + x[0] * x[1]]),
            ca.Function("ktest_norm", [x], [ca.sumsqr(x) * ca.cos(x[2])])]


@needs_compiler
def test_a_kernel_library_is_built_once_and_a_linked_graph_calls_into_it(tmp_path):
    calls = []

    def members():
        calls.append(1)
        return _two_kernels()

    names = ["ktest_value", "ktest_norm"]
    lib = kernels.library("kernels", names, members, fingerprint="test-1", cache_dir=tmp_path)
    assert lib is not None and lib.path.parent == tmp_path and calls == [1]
    again = kernels.library("kernels", names, members, fingerprint="test-1", cache_dir=tmp_path)
    assert again.path == lib.path and calls == [1]  # loaded, not built
    # A graph over the compiled kernels, mapped, compiled into a library that links it.
    X, P = ca.MX.sym("X", 3, 4), ca.MX.sym("P")
    value, norm = lib.functions["ktest_value"], lib.functions["ktest_norm"]
    graph = ca.Function("glue", [X, P], [value.map(4)(X, P), ca.sum2(norm.map(4)(X))])
    glue = kernels.compiled(graph, derivatives=False, cache_dir=tmp_path, fingerprint="g",
                            link=[lib])
    assert kernels.is_compiled(glue)
    reference = [f for f in _two_kernels()]
    plain = ca.Function("plain", [X, P], [reference[0].map(4)(X, P),
                                          ca.sum2(reference[1].map(4)(X))])
    rng = np.random.default_rng(5)
    args = [rng.normal(size=(3, 4)), rng.normal()]
    for a, b in zip(_outputs(glue, args), _outputs(plain, args), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-14)
    # The link is by name beside it: the folder can move.
    moved = tmp_path.parent / (tmp_path.name + "-moved")
    tmp_path.rename(moved)
    try:
        (library,) = moved.glob("glue_*.so")
        np.testing.assert_allclose(_outputs(ca.external("glue", str(library)), args)[1],
                                   _outputs(plain, args)[1], rtol=1e-14)
    finally:
        moved.rename(tmp_path)


@needs_compiler
def test_a_kernel_library_follows_its_fingerprint_and_refuses_misnamed_members(tmp_path):
    names = ["ktest_value", "ktest_norm"]
    one = kernels.library("kernels", names, _two_kernels, fingerprint="a", cache_dir=tmp_path)
    two = kernels.library("kernels", names, _two_kernels, fingerprint="b", cache_dir=tmp_path)
    assert one.path != two.path
    with pytest.raises(InputError, match="members"):
        kernels.library("kernels", names[::-1], _two_kernels, fingerprint="c",
                        cache_dir=tmp_path)


def test_without_compiling_a_kernel_library_is_none(tmp_path, monkeypatch):
    monkeypatch.setenv(kernels.ENV_NO_COMPILE, "1")
    assert kernels.library("kernels", ["ktest_value", "ktest_norm"], _two_kernels,
                           fingerprint="a", cache_dir=tmp_path) is None
    assert not list(tmp_path.iterdir())


@needs_compiler
def test_a_linked_library_outside_the_cache_folder_is_refused(tmp_path):
    lib = kernels.library("kernels", ["ktest_value", "ktest_norm"], _two_kernels,
                          fingerprint="a", cache_dir=tmp_path / "one")
    X = ca.MX.sym("X", 3)
    graph = ca.Function("glue", [X], [lib.functions["ktest_norm"](X)])
    # The caller's mistake, not a build problem: raised, not a fallback to the VM.
    with pytest.raises(InputError, match="link"):
        kernels.compiled(graph, derivatives=False, cache_dir=tmp_path / "two", link=[lib])


# -- the staged build: -O0 first, -O1 by a background process ----------------------------
@pytest.fixture()
def staged(monkeypatch):
    """The default staged build (the suite sets LIFTSIM_CFLAGS=-O0), its worker not started.

    Returns the folders the build asked a worker for; tests run the queue themselves.
    """
    monkeypatch.delenv(kernels.ENV_CFLAGS, raising=False)
    monkeypatch.setenv(kernels.ENV_BACKGROUND, "1")
    started: list[Path] = []
    monkeypatch.setattr(kernels, "_start_worker", started.append)
    return started


O1 = (*kernels.OPTIMISATION, *toolchain.LINK_FLAGS)
O0 = (*kernels.FIRST_BUILD, *toolchain.LINK_FLAGS)


def _graph(lib: kernels.Library) -> ca.Function:
    X = ca.MX.sym("X", 3, 4)
    P = ca.MX.sym("P")
    value, norm = lib.functions["ktest_value"], lib.functions["ktest_norm"]
    return ca.Function("glue", [X, P], [value.map(4)(X, P), ca.sum2(norm.map(4)(X))])


def _glue_args() -> list:
    return [np.arange(12.0).reshape(3, 4) / 10, 0.7]


def test_the_levels_follow_the_environment(monkeypatch):
    monkeypatch.delenv(kernels.ENV_CFLAGS, raising=False)
    monkeypatch.delenv(kernels.ENV_BACKGROUND, raising=False)
    assert kernels.build_levels() == (O1, O0)  # the default: staged
    monkeypatch.setenv(kernels.ENV_BACKGROUND, "0")
    assert kernels.build_levels() == (O1,)  # the optimised level only, in the foreground
    monkeypatch.setenv(kernels.ENV_BACKGROUND, "1")
    monkeypatch.setenv(kernels.ENV_CFLAGS, "-O2")
    assert kernels.build_levels() == (("-O2", *toolchain.LINK_FLAGS),)  # what was asked for


@needs_compiler
def test_each_optimisation_level_has_a_key_and_a_library_of_its_own(tmp_path, staged):
    compiler = kernels.find_compiler()
    x = ca.SX.sym("x")
    one = ca.Function("k", [x], [2 * x])
    assert kernels.cache_key([one], True, compiler, flags=O1) != \
        kernels.cache_key([one], True, compiler, flags=O0)
    names = ["ktest_value", "ktest_norm"]
    lib = kernels.library("kernels", names, _two_kernels, fingerprint="lv", cache_dir=tmp_path)
    assert lib is not None and lib.optimised is not None and lib.optimised != lib.path
    assert lib.path.exists() and not lib.optimised.exists()
    (job,) = toolchain.queued(tmp_path)
    assert job.name.endswith(lib.optimised.name) and staged == [tmp_path]
    assert json.loads((job / "job.json").read_text())["flags"] == list(O1)
    # One C file per SX function, built in parallel; the queue keeps them for -O1.
    assert sorted(p.name for p in job.glob("*.c")) == ["ktest_value_0.c", "ktest_value_1.c"]


@needs_compiler
def test_the_background_build_replaces_o0_by_o1_for_later_loads(tmp_path, staged):
    names = ["ktest_value", "ktest_norm"]
    fast = kernels.library("kernels", names, _two_kernels, fingerprint="up", cache_dir=tmp_path)
    glue_fast = kernels.compiled(_graph(fast), derivatives=False, cache_dir=tmp_path,
                                 fingerprint="g", link=[fast])
    assert kernels.is_compiled(glue_fast)
    assert len(toolchain.queued(tmp_path)) == 2  # the kernels, then the glue over their -O1
    expected = _outputs(glue_fast, _glue_args())
    assert toolchain.run_upgrades(tmp_path) == 2
    assert not toolchain.queued(tmp_path) and fast.optimised.exists()
    builds = kernels.build_count()
    kernels._loaded.clear()

    def never() -> list[ca.Function]:
        raise AssertionError("the -O1 library is loaded, not built")

    best = kernels.library("kernels", names, never, fingerprint="up", cache_dir=tmp_path)
    assert best.path == fast.optimised and best.optimised is None
    glue_best = kernels.compiled(_graph(best), derivatives=False, cache_dir=tmp_path,
                                 fingerprint="g", link=[best])
    assert kernels.build_count() == builds  # both loaded from the background's builds
    for a, b in zip(_outputs(glue_best, _glue_args()), expected, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-14)
    assert not toolchain.queued(tmp_path)


@needs_compiler
def test_without_background_builds_one_optimised_library_is_built(tmp_path, monkeypatch):
    monkeypatch.delenv(kernels.ENV_CFLAGS, raising=False)
    monkeypatch.setenv(kernels.ENV_BACKGROUND, "0")
    started: list[Path] = []
    monkeypatch.setattr(kernels, "_start_worker", started.append)
    lib = kernels.library("kernels", ["ktest_value", "ktest_norm"], _two_kernels,
                          fingerprint="off", cache_dir=tmp_path)
    assert lib.optimised is None and [p.name for p in tmp_path.glob("*.so")] == [lib.path.name]
    assert not toolchain.queued(tmp_path) and not started
    compiler = kernels.find_compiler()
    key = kernels._digest(kernels._LAYOUT, "library", ca.__version__, compiler.identity,
                          " ".join(O1), "off", "ktest_value", "ktest_norm")
    assert lib.path.name == f"kernels_{key}.so"  # the staged build's -O1 file


@needs_compiler
def test_a_failed_background_build_leaves_the_o0_library_in_use(tmp_path, staged, monkeypatch):
    # A compiler that fails at -O1 only.
    real = kernels.find_compiler().command[0]
    picky = tmp_path / "pickycc"
    picky.write_text(textwrap.dedent(f"""\
        #!/bin/sh
        for word in "$@"; do [ "$word" = "-O1" ] && echo "out of memory" >&2 && exit 4; done
        exec {real} "$@"
    """))
    picky.chmod(0o755)
    monkeypatch.setenv("CC", str(picky))
    cache = tmp_path / "cache"
    names = ["ktest_value", "ktest_norm"]
    fast = kernels.library("kernels", names, _two_kernels, fingerprint="f", cache_dir=cache)
    kernels.compiled(_graph(fast), derivatives=False, cache_dir=cache, fingerprint="g",
                     link=[fast])
    assert toolchain.run_upgrades(cache) == 0
    log = (cache / toolchain.WORKER_LOG).read_text()
    assert "out of memory" in log and "is not built" in log  # the glue's job is dropped
    assert not toolchain.queued(cache) and not list(cache.glob(".build-*"))
    kernels._loaded.clear()
    again = kernels.library("kernels", names, _two_kernels, fingerprint="f", cache_dir=cache)
    assert again.path == fast.path and kernels.is_compiled(again.functions["ktest_norm"])
    assert not toolchain.queued(cache)  # not queued again: the -O0 library stays


@needs_compiler
def test_the_detached_background_process_finishes_on_its_own(tmp_path, monkeypatch):
    monkeypatch.delenv(kernels.ENV_CFLAGS, raising=False)
    monkeypatch.setenv(kernels.ENV_BACKGROUND, "1")
    x = ca.SX.sym("x")
    kernel = kernels.compiled(ca.Function("tiny", [x], [x**2]), cache_dir=tmp_path)
    assert kernels.is_compiled(kernel)
    assert toolchain.wait_for_upgrades(tmp_path, timeout=120)
    assert not toolchain.worker_running(tmp_path) and not toolchain.queued(tmp_path)
    assert len(list(tmp_path.glob("tiny_*.so"))) == 2  # -O0 and -O1
    assert "built tiny_" in (tmp_path / toolchain.WORKER_LOG).read_text()
    kernels._loaded.clear()
    best = kernels.compiled(ca.Function("tiny", [x], [x**2]), cache_dir=tmp_path)
    assert float(best(3.0)) == 9.0


@needs_compiler
def test_builds_are_announced_with_their_size_level_and_time(tmp_path, staged):
    lines: list[str] = []
    with kernels.reporting(lines.append):
        kernels.library("kernels", ["ktest_value", "ktest_norm"], _two_kernels,
                        fingerprint="say", cache_dir=tmp_path)
    kernels.library("kernels", ["ktest_value", "ktest_norm"], _two_kernels,
                    fingerprint="quiet", cache_dir=tmp_path)
    (line,) = lines
    assert line.startswith("compiling the stage kernels of a new problem shape: ")
    assert "MB of C at -O0" in line and " s (-O1 follows in the background)" in line


@needs_compiler
def test_a_process_picks_up_the_o1_library_once_it_exists(tmp_path, staged):
    x = ca.SX.sym("x")
    tiny = ca.Function("tinyup", [x], [ca.sin(x) * x])
    fast = kernels.compiled(tiny, cache_dir=tmp_path)
    assert kernels.compiled(tiny, cache_dir=tmp_path) is fast  # memoised while -O1 is missing
    assert toolchain.run_upgrades(tmp_path) == 1
    best = kernels.compiled(tiny, cache_dir=tmp_path)
    assert best is not fast and kernels.is_compiled(best) and len(kernels._loaded) == 2
    assert float(best(0.5)) == pytest.approx(float(fast(0.5)), rel=1e-15)


@needs_compiler
def test_a_fast_build_left_by_a_single_level_process_gets_its_optimised_build_queued(
        tmp_path, monkeypatch, staged):
    """A -O0 library built with LIFTSIM_CFLAGS=-O0 (the test suite) is upgraded later."""
    names = ["ktest_value", "ktest_norm"]
    monkeypatch.setenv(kernels.ENV_CFLAGS, " ".join(kernels.FIRST_BUILD))
    only = kernels.library("kernels", names, _two_kernels, fingerprint="rq", cache_dir=tmp_path)
    assert only.optimised is None and not toolchain.queued(tmp_path)
    monkeypatch.delenv(kernels.ENV_CFLAGS)
    kernels._loaded.clear()
    staged_lib = kernels.library("kernels", names, _two_kernels, fingerprint="rq",
                                 cache_dir=tmp_path)
    # The -O0 file of the staged build is the one the single-level process left.
    assert staged_lib.path == only.path and not staged_lib.optimised.exists()
    (job,) = toolchain.queued(tmp_path)
    assert job.name.endswith(staged_lib.optimised.name) and tmp_path in staged
    assert toolchain.run_upgrades(tmp_path) == 1 and staged_lib.optimised.exists()
    # Queued once only: a later process finds the marker (and here the -O1 itself).
    assert staged_lib.optimised.with_suffix(kernels.REQUEUED_SUFFIX).exists()
