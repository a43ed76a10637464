"""Compiled CasADi kernels, cached on disk and shared between processes.

:func:`compiled` turns a ``casadi.Function`` into a ``casadi.external`` over a
shared library that CasADi's ``CodeGenerator`` wrote and the system C compiler
built. The library is kept in the user's cache folder under a key that hashes
everything it depends on (the serialized function, the CasADi version, the
compiler and its flags), so a second process loads it in milliseconds instead of
compiling again. Where no compiler exists, or compiling fails, the function is
returned unchanged and CasADi's virtual machine evaluates it (one warning per
process, never an exception).

The environment that chooses the folder, the compiler and its flags is
described in :mod:`liftsim.ocp.backend.toolchain`.

Staged build (the default; :func:`liftsim.ocp.backend.toolchain.build_levels`): a
library missing from the cache is compiled at -O0 (SX functions one
translation unit each, in parallel on the machine's cores) so that the solve
can start;
its C then goes to a queue in the cache folder that a detached background
process compiles at -O1 at the lowest priority. Each level has its own key
(the flags are part of it): a library is loaded at -O1 when that file exists,
else at -O0, so later problems (new shapes in the same process, every problem
of a later one) pick up the optimised library as soon as it is there. An
oracle that links against -O0 kernels is queued at -O1 linked against the -O1
kernels (:attr:`Library.optimised`). A background build that fails only
leaves the -O0 library in use. On the paper lift's first solve (2 cores, an
empty cache, under a load of 3-4) the time to a solution went from 46 s to
10 s (from 78 s to 22 s when it built two shapes), the -O1 libraries
following 25-50 s later (``benchmarks/bench_fresh_cache.py``). Each build is announced to
:func:`reporting`'s listeners with its size, level and an estimate of its time.

Concurrency: a library is written to a temporary file in the cache folder and
moved into place with ``os.replace`` (atomic), so a reader sees either no
library or a whole one; an ``fcntl`` lock per key makes a second process wait
for the first one's build instead of compiling the same kernel twice (the
background process takes the same locks). The folder may be deleted at any
time; nothing prunes it (a library is 0.1-3 MB).

How the problem builder should use it (measured with ``benchmarks/bench_kernels.py``:
liftsim's RNEA and a squared-ratio cost at 101 nodes, jerk-controlled gaps,
strength limits; figures in its docstring):

1. Recommended: :func:`liftsim.ocp.backend.oracle.nlp_oracle`. Write the stage values,
   Jacobians and Lagrangian Hessians as small SX functions of one node or
   interval, compile them once into a :func:`library` (keyed by what they
   depend on, not by the number of stages), map the loaded kernels, place the
   mapped blocks in the NLP's sparse matrices with
   :func:`liftsim.ocp.backend.oracle.place_blocks`, and compile that placement into an
   oracle library per solver and N that links against the kernels (``link``).
   Function evaluation then costs about a sixth of the expanded SX NLP's per
   iteration (Hessian and Jacobian alike). On the paper lift's full stage the
   kernel library is 2 MB of C, 1.2 MB of it the stage's Hessian (in one file:
   52-61 s at -O1, 7-11 s at -O0; a file per function on 2 cores: about 40 s
   and 4-5 s, the Hessian's file the longest), the placement at N = 50 another
   2 MB, mostly sparsity tables (about 2 s at either level); a warm load takes
   milliseconds. Per solver iteration -O0 costs about twice -O1. Pass a
   ``fingerprint`` (a hash of what the kernels and the layout depend on) so
   that a warm start serializes nothing.
2. Simplest, any solver: build the NLP as MX from ``compiled(kernel).map(n)``
   and let nlpsol differentiate it; ``compiled`` then also generates the
   derivatives CasADi looks up by name, ``fwd1_``, ``adj1_`` and ``fwd1_adj1_``
   (the last for the exact Hessian). The kernels themselves evaluate 3-10x
   faster, but the MX graph's Jacobian and Hessian by AD cost about as much as
   the SX NLP's, so the solve gains little. Compile only the heavy nonlinear
   kernels this way: a library looks dense to CasADi's sparsity analysis, so a
   compiled linear or sparse kernel (the gap-closing step) makes it slower.
3. In both, everything that differs between tasks (load, geometry, bounds,
   step) must be an input, not a constant: a constant changes the key and
   forces a new build.
4. Never put a compiled kernel into an SX expression: an external function has
   no SX body. Without a compiler ``nlp_oracle`` returns the expanded SX
   NLP, today's speed; for way 2, expand the MX NLP when :func:`is_compiled` is
   false.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from liftsim.cache_folder import ENV_CACHE_DIR, cache_directory
from liftsim.errors import InputError
from liftsim.ocp.backend import toolchain
from liftsim.ocp.backend.toolchain import (
    COMPILE_TIMEOUT,
    ENV_BACKGROUND,
    ENV_CFLAGS,
    ENV_NO_COMPILE,
    FIRST_BUILD,
    LINK_FLAGS,
    OPTIMISATION,
    Compiler,
    build_levels,
    compilation_disabled,
    compile_flags,
    find_compiler,
)

#: The toolchain's names stay reachable here, where the kernels' callers look for them.
__all__ = [
    "COMPILE_TIMEOUT", "ENV_BACKGROUND", "ENV_CACHE_DIR", "ENV_CFLAGS", "ENV_NO_COMPILE",
    "FIRST_BUILD", "OPTIMISATION", "Compiler", "Library", "build_count", "build_levels",
    "cache_directory", "cache_key", "compilation_disabled", "compile_flags", "compiled",
    "find_compiler", "is_compiled", "kernel_functions", "library", "reporting",
]

log = logging.getLogger(__name__)

#: Part of every key: bump it when the set of generated functions changes.
_LAYOUT = "kernels-1"
_SUFFIX = ".dll" if sys.platform == "win32" else ".so"
#: Seconds to compile a megabyte of the generated C on one core, by optimisation
#: flag: of SX functions (straight-line code: the paper lift's kernels, 2 MB,
#: took 7-8 s at -O0 and 52-61 s at -O1 with gcc 12 on the 2-core reference
#: machine) and of the rest (an oracle's placement, mostly sparsity tables: 2 MB
#: in about 2 s at either level). Each build corrects the estimates of its kind.
_SECONDS_PER_MB = {
    True: {"-O0": 3.8, "-Og": 20.0, "-O1": 28.0, "-O2": 35.0, "-O3": 40.0, "-Os": 30.0},
    False: {"-O0": 1.0, "-Og": 1.1, "-O1": 1.1, "-O2": 1.3, "-O3": 1.3, "-Os": 1.2},
}

_loaded: dict[str, ca.Function] = {}
_warned: set[str] = set()
_builds = 0
_listeners: list[Callable[[str], None]] = []
#: Measured over estimated build time, by kind (SX or not) and flag, in this process.
_pace: dict[tuple[bool, str], float] = {}


def kernel_functions(function: ca.Function, derivatives: bool = True) -> list[ca.Function]:
    """The function and the derivatives that go into its library.

    ``casadi.external`` looks derivatives up by name in the same library:
    ``fwd1_<name>`` and ``adj1_<name>`` for first derivatives, and, for the
    exact Hessian that ``nlpsol`` builds by forward-over-reverse differentiation
    of an MX graph, ``fwd1_adj1_<name>``. With these four, IPOPT and fatrop run
    on an MX NLP over the mapped kernel. Adding ``jac_<name>``, ``jac_adj1_<name>``
    or 8- and 16-direction forward derivatives changed the RNEA benchmark's
    function time by less than the noise and made the build 1.6 to 17 times longer.
    """
    if not derivatives:
        return [function]
    adjoint = function.reverse(1)
    return [function, function.forward(1), adjoint, adjoint.forward(1)]


def cache_key(functions: Sequence[ca.Function], derivatives: bool, compiler: Compiler,
              flags: Sequence[str] | None = None, fingerprint: str | None = None) -> str:
    """Hex digest of everything a library of ``functions`` depends on.

    The derivatives are not serialized: CasADi derives them deterministically
    from the function, and its version is part of the key. A ``fingerprint``
    replaces the serialized functions (their signatures stay in the key). The
    flags (default :func:`compile_flags`) are part of it, so each optimisation
    level has a library of its own.
    """
    flags = compile_flags() if flags is None else flags
    bodies = [fingerprint] if fingerprint is not None else [f.serialize() for f in functions]
    return _key(functions, derivatives, compiler, flags, bodies)


def _key(functions: Sequence[ca.Function], derivatives: bool, compiler: Compiler,
         flags: Sequence[str], bodies: Sequence[str]) -> str:
    return _digest(_LAYOUT, ca.__version__, compiler.identity, " ".join(flags), str(derivatives),
                   *(str(f) for f in functions), *bodies)


def _digest(*parts: str) -> str:
    digest = hashlib.sha256()
    for part in parts:
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:32]


#: Beside a library whose optimised build was queued after the fact (:func:`_queue_missing`).
REQUEUED_SUFFIX = ".requeued"


@dataclass(frozen=True)
class _Upgrade:
    """The optimised library a fast build queues for the background process.

    Args:
        path: the library it writes
        flags: its flags
        link: file names of the libraries it links against (their optimised ones)
    """

    path: Path
    flags: tuple[str, ...]
    link: tuple[str, ...] = ()


def compiled(function: ca.Function, *, derivatives: bool = True,
             cache_dir: Path | None = None, companions: Sequence[ca.Function] = (),
             fingerprint: str | None = None, link: Sequence[Library] = ()) -> ca.Function:
    """A compiled equivalent of ``function`` from the cache, built on first use.

    Args:
        function: any code-generatable CasADi function (SX or MX over SX)
        derivatives: also compile the first and second derivatives CasADi asks
            for when the result is differentiated (see :func:`kernel_functions`)
        cache_dir: folder of the libraries (default :func:`cache_directory`)
        companions: more functions for the same library; CasADi finds them by
            name (an NLP oracle's ``nlp_hess_l`` and the like)
        fingerprint: a cheaper stand-in for serializing the functions into the
            key, for big MX graphs over small kernels (serializing the RNEA
            oracle's seven functions takes 0.15 s): the caller promises that an
            equal fingerprint means equal functions, e.g. a hash of the SX
            kernels' ``serialize()`` and of how the graph is laid out
        link: libraries whose functions ``function`` calls (loaded from
            :func:`library`); they must sit in the same folder, which the new
            library finds them in at load time (``$ORIGIN``). Over a linked
            library that is not optimised yet (:attr:`Library.optimised`), the
            result is the -O0 build over it, and its -O1 build, over the -O1
            libraries, is queued for the background process.

    Returns:
        A ``casadi.external`` with the same inputs and outputs, or ``function``
        itself when compiling is disabled, impossible or failed (logged once).
    """
    if not isinstance(function, ca.Function):
        raise InputError("function", type(function).__name__, "a casadi.Function")
    compiler = _usable_compiler(function.name())
    if compiler is None:
        return function
    try:
        members = [function, *companions]
        serialized = None if fingerprint is not None else [f.serialize() for f in members]

        def key(flags: Sequence[str], names: Sequence[str]) -> str:
            bodies = (serialized if fingerprint is None
                      else [fingerprint + "".join(f"link:{name}" for name in names)])
            return _key(members, derivatives, compiler, flags, bodies)

        now = tuple(lib.path.name for lib in link)
        best = tuple((lib.optimised or lib.path).name for lib in link)
        levels = build_levels()
        # Over libraries still at -O0, only the -O0 level of this one can load.
        final = all(lib.optimised is None for lib in link)
        keys = [key(flags, now) for i, flags in enumerate(levels)
                if final or i == len(levels) - 1]
        folder = Path(cache_dir) if cache_dir is not None else cache_directory()
        prefix = f"{function.name()}_"
        candidates = [(folder / f"{prefix}{k}{_SUFFIX}", flags)
                      for k, flags in zip(keys, levels if final else levels[-1:], strict=True)]
        for k, (path, _) in zip(keys, candidates, strict=True):
            if k in _loaded:
                return _loaded[k]
            if path.exists():  # a better level than the one loaded before, say
                break
        if any(lib.path.parent != folder for lib in link):
            raise InputError("link", [str(lib.path) for lib in link], f"libraries in {folder}")
        upgrade = (None if len(levels) == 1 else
                   _Upgrade(folder / f"{prefix}{key(levels[0], best)}{_SUFFIX}", levels[0], best))
        kernels, path = _load_or_build(
            [function.name()], candidates, compiler, [lib.path for lib in link],
            lambda: kernel_functions(function, derivatives) + list(companions), upgrade)
        kernel = kernels[function.name()]
    except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
        _build_failed(function.name(), exc)
        return function
    _loaded[keys[[p for p, _ in candidates].index(path)]] = kernel
    return kernel


def _usable_compiler(name: str) -> Compiler | None:
    """The compiler to build ``name`` with; None (and why, logged) to leave it to the VM."""
    if compilation_disabled():
        log.debug("%s=1: %s is evaluated by CasADi's virtual machine", ENV_NO_COMPILE, name)
        return None
    compiler = find_compiler()
    if compiler is None:
        _warn_once("no-compiler", "no C compiler found (CC=%r); CasADi functions are "
                   "evaluated by its virtual machine, which is slower",
                   os.environ.get("CC", ""))
    return compiler


def _build_failed(name: str, exc: Exception) -> None:
    _warn_once("build-failed", "compiling %s failed, so CasADi's virtual machine "
               "evaluates it (later failures are logged at debug level): %s", name, exc)
    log.debug("compiling %s failed: %s", name, exc)


@dataclass(frozen=True)
class Library:
    """A compiled library of several functions, loaded.

    Args:
        path: the shared library in the cache folder
        functions: its functions (``casadi.external``) by name
        optimised: where its optimised (-O1) build goes, when this one is the
            staged build's -O0 library (queued for the background process);
            None when it is the final build
    """

    path: Path
    functions: dict[str, ca.Function]
    optimised: Path | None = None


def library(name: str, names: Sequence[str], members: Callable[[], Sequence[ca.Function]],
            fingerprint: str, cache_dir: Path | None = None) -> Library | None:
    """The functions ``names`` compiled into one library, built only on a cache miss.

    Args:
        name: the library's name (the start of its file name)
        names: the functions to load from it, in the order ``members()`` returns them
        members: builds the functions, called only when the library is not in
            the cache (building the SX functions is most of a first build)
        fingerprint: stands in for the functions in the cache key; the caller
            promises that equal fingerprints mean equal functions
        cache_dir: see :func:`compiled`

    Returns:
        The loaded library (its -O1 build when that exists, else its -O0 one,
        built now if need be, with the -O1 build queued: see the module's
        docstring), or None when compiling is disabled, impossible or failed
        (logged once): the caller then evaluates ``members()`` in the VM.
    """
    compiler = _usable_compiler(name)
    if compiler is None:
        return None
    folder = Path(cache_dir) if cache_dir is not None else cache_directory()
    levels = build_levels()
    keys = [_digest(_LAYOUT, "library", ca.__version__, compiler.identity, " ".join(flags),
                    fingerprint, *names) for flags in levels]
    paths = [folder / f"{name}_{key}{_SUFFIX}" for key in keys]
    upgrade = _Upgrade(paths[0], levels[0]) if len(levels) > 1 else None

    def checked() -> Sequence[ca.Function]:
        functions = list(members())
        if [f.name() for f in functions] != list(names):
            raise InputError("members", [f.name() for f in functions], f"functions {list(names)}")
        return functions

    try:
        functions, path = _load_or_build(names, list(zip(paths, levels, strict=True)), compiler,
                                         (), checked, upgrade)
    except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
        _build_failed(name, exc)
        return None
    return Library(path, functions, None if path == paths[0] else paths[0])


def is_compiled(function: ca.Function) -> bool:
    """True if ``function`` is a loaded library (a ``casadi.external``)."""
    return function.class_name() == "External"


def build_count() -> int:
    """How many libraries this process has compiled (cache misses; not the background's)."""
    return _builds


@contextlib.contextmanager
def reporting(say: Callable[[str], None]) -> Iterator[None]:
    """Pass a line to ``say`` as each build starts: what, how much C, at which level, how long.

    For progress output (``liftsim demo``); the lines are logged at INFO level too.
    """
    _listeners.append(say)
    try:
        yield
    finally:
        _listeners.remove(say)


def _load_or_build(names: Sequence[str], candidates: Sequence[tuple[Path, Sequence[str]]],
                   compiler: Compiler, link: Sequence[Path],
                   members: Callable[[], Sequence[ca.Function]], upgrade: _Upgrade | None = None
                   ) -> tuple[dict[str, ca.Function], Path]:
    """Externals of ``names`` and the library they come from.

    ``candidates``: (library, flags), best first: the first that exists and
    loads is used; when none does, the last is built (and ``upgrade`` queued).
    """
    stale = set()
    for path, _ in candidates:
        if path.exists():
            try:
                functions = _externals(names, path)
            except RuntimeError as exc:  # truncated by a full disk, say: build it again
                log.info("cached %s does not load (%s)", path.name, exc)
                stale.add(path)
                continue
            if upgrade is not None and path != upgrade.path:
                if not upgrade.path.exists():
                    _queue_missing(upgrade, members, compiler)
                _resume_upgrades(path.parent)
            return functions, path
    path, flags = candidates[-1]
    path.parent.mkdir(parents=True, exist_ok=True)
    with _locked(path.with_suffix(".lock")):
        # Another process may have finished the same build while this one waited.
        if path in stale or not path.exists():
            _build(list(members()), path, compiler, link, flags=tuple(flags), upgrade=upgrade)
    return _externals(names, path), path


def _externals(names: Sequence[str], path: Path) -> dict[str, ca.Function]:
    return {name: ca.external(name, str(path)) for name in names}


def _build(members: list[ca.Function], library: Path, compiler: Compiler,
           link: Sequence[Path] = (), *, flags: Sequence[str] | None = None,
           upgrade: _Upgrade | None = None) -> None:
    """Generate the C of ``members`` (a file per SX function), compile it into ``library``.

    ``flags``: default :func:`compile_flags`. With an ``upgrade``, the C files
    are then queued for the background process (:func:`toolchain.queue_upgrade`).
    """
    global _builds
    flags = compile_flags() if flags is None else tuple(flags)
    folder = library.parent
    log.info("compiling %s", library.name)
    _remove_abandoned_builds(folder)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as tmp:
        sources = _generate(members, Path(tmp))
        sx, jobs, estimate = _announce_build(members, library, flags, sources, Path(tmp), upgrade)
        target = Path(tmp) / library.name
        start = time.perf_counter()
        toolchain.compile_library(compiler.command, flags, sources, Path(tmp), target,
                                  toolchain.link_words(folder, [p.name for p in link]), jobs)
        _learn(flags, sx, estimate, time.perf_counter() - start)
        os.replace(target, library)
        if upgrade is not None:
            _queue(upgrade, Path(tmp), sources, compiler)
    _builds += 1


def _announce_build(members: Sequence[ca.Function], library: Path, flags: Sequence[str],
                    sources: Sequence[str], folder: Path, upgrade: _Upgrade | None
                    ) -> tuple[bool, int, float]:
    """Tell the listeners what is compiled, how much, at which level, how long; the estimate."""
    sizes = [(folder / source).stat().st_size for source in sources]
    sx = all(member.is_a("SXFunction") for member in members)
    jobs = min(toolchain.parallel_jobs(), len(sources))
    estimate = _estimate(flags, sizes, jobs, sx)
    after = f" ({_level(upgrade.flags)} follows in the background)" if upgrade else ""
    _announce(f"compiling {_describe(library.name)}: {sum(sizes) / 1e6:.1f} MB of C at "
              f"{_level(flags)}{f' on {jobs} cores' if jobs > 1 else ''}, "
              f"~{max(estimate, 1.0):.0f} s{after}")
    return sx, jobs, estimate


def _generate(members: Sequence[ca.Function], folder: Path) -> list[str]:
    """The C of ``members`` in ``folder``: the files' names, largest first.

    SX functions get a file each, a translation unit of its own, so that a
    build compiles them in parallel (CasADi prefixes a file's helper symbols
    with its name, so they do not clash when linked together). Functions over
    other functions (MX: an oracle over mapped kernels) share one file, since
    each file would repeat the functions they call (an oracle's C grew 2-3x).
    """
    stem = members[0].name()
    if not all(member.is_a("SXFunction") for member in members):
        groups = [(f"{stem}.c", list(members))]
    else:
        groups = [(f"{stem}_{i}.c", [member]) for i, member in enumerate(members)]
    for source, group in groups:
        generator = ca.CodeGenerator(source, {"with_header": False})
        for member in group:
            generator.add(member)
        generator.generate(str(folder) + os.sep)
    return sorted((source for source, _ in groups), key=lambda s: -(folder / s).stat().st_size)


def _queue(upgrade: _Upgrade, sources_from: Path, sources: Sequence[str],
           compiler: Compiler) -> None:
    """Queue ``upgrade`` and start the background process; a failure only costs the -O1.

    The marker beside it says it was queued once (:func:`_queue_missing`).
    """
    folder = upgrade.path.parent
    try:
        upgrade.path.with_suffix(REQUEUED_SUFFIX).touch()
        toolchain.queue_upgrade(folder, sources_from, sources, upgrade.path.name,
                                compiler.command, upgrade.flags, upgrade.link)
        _start_worker(folder)
    except (OSError, subprocess.SubprocessError) as exc:
        log.info("could not queue %s for the background build: %s", upgrade.path.name, exc)


def _queue_missing(upgrade: _Upgrade, members: Callable[[], Sequence[ca.Function]],
                   compiler: Compiler) -> None:
    """Queue the optimised build of a library only its fast build is cached for.

    A process that builds at one level only (``LIFTSIM_CFLAGS=-O0``, as the test
    suite does) queues no upgrade, and every later process then loaded that
    build, at about half the speed per iteration, for as long as the cache held
    it. The C is generated again here (the SX functions' cost, once per library)
    and left to the background process. The marker :func:`_queue` leaves makes
    that happen once: an optimised build that then fails is not tried again by
    every process.
    """
    folder = upgrade.path.parent
    marker = upgrade.path.with_suffix(REQUEUED_SUFFIX)
    if marker.exists() or toolchain.is_queued(folder, upgrade.path.name):
        return
    try:
        with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as tmp:
            sources = _generate(list(members()), Path(tmp))
            _queue(upgrade, Path(tmp), sources, compiler)
    except (OSError, RuntimeError) as exc:
        log.info("could not queue %s for the background build: %s", upgrade.path.name, exc)


def _resume_upgrades(folder: Path) -> None:
    """Start a background process for jobs that one which was killed left queued."""
    with contextlib.suppress(OSError, subprocess.SubprocessError):
        if toolchain.queued(folder):
            _start_worker(folder)


def _start_worker(folder: Path) -> None:
    toolchain.start_worker(folder)


def _level(flags: Sequence[str]) -> str:
    return " ".join(f for f in flags if f not in LINK_FLAGS) or "the compiler's default"


def _rate(flags: Sequence[str], sx: bool) -> tuple[tuple[bool, str], float]:
    """The estimate's key and seconds per megabyte of C on one core."""
    level = next((f for f in reversed(flags) if f in _SECONDS_PER_MB[sx]), "-O0")
    return (sx, level), _SECONDS_PER_MB[sx][level]


def _estimate(flags: Sequence[str], sizes: Sequence[int], jobs: int, sx: bool) -> float:
    """Seconds to compile files of ``sizes`` bytes on ``jobs`` cores."""
    key, rate = _rate(flags, sx)
    per_file = [rate * size / 1e6 for size in sizes]
    return _pace.get(key, 1.0) * max(max(per_file, default=0.0),
                                     sum(per_file) / max(1, min(jobs, len(sizes))))


def _learn(flags: Sequence[str], sx: bool, estimate: float, seconds: float) -> None:
    """Correct the estimates of this kind and level by a build's measured time."""
    key, _ = _rate(flags, sx)
    if estimate > 0.5:
        ratio = seconds / (estimate / _pace.get(key, 1.0))
        _pace[key] = 0.5 * _pace.get(key, 1.0) + 0.5 * min(max(ratio, 0.2), 5.0)


def _describe(file_name: str) -> str:
    kind = file_name.rsplit("_", 1)[0]
    return {"kernels": "the stage kernels of a new problem shape",
            "lift": "the NLP of a new grid or solver"}.get(kind, kind)


def _announce(line: str) -> None:
    log.info(line)
    for say in list(_listeners):
        say(line)


def _remove_abandoned_builds(folder: Path, age: float = 86400.0) -> None:
    """Delete what killed processes left behind.

    Build folders older than ``age`` [s], and background jobs queued longer ago
    than :data:`toolchain.QUEUE_MAX_AGE`.
    """
    now = time.time()
    for pattern, limit in ((".build-*", age), (toolchain.QUEUE_PREFIX + "*",
                                               toolchain.QUEUE_MAX_AGE)):
        for stale in folder.glob(pattern):
            with contextlib.suppress(OSError):
                if now - stale.stat().st_mtime > limit:
                    shutil.rmtree(stale, ignore_errors=True)


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    with toolchain.locked(path):
        yield


def _warn_once(tag: str, message: str, *args: object) -> None:
    if tag not in _warned:
        _warned.add(tag)
        log.warning(message, *args)
