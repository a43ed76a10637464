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
described in :mod:`liftsim.ocp.toolchain`.

Concurrency: a library is written to a temporary file in the cache folder and
moved into place with ``os.replace`` (atomic), so a reader sees either no
library or a whole one; an ``fcntl`` lock per key makes a second process wait
for the first one's build instead of compiling the same kernel twice. The
folder may be deleted at any time; nothing prunes it (a library is 0.1-1 MB).

How the problem builder should use it (measured with ``benchmarks/bench_kernels.py``:
liftsim's RNEA and a squared-ratio cost at 101 nodes, jerk-controlled gaps,
strength limits; figures in its docstring):

1. Recommended: :func:`liftsim.ocp.oracle.nlp_oracle`. Write the stage values,
   Jacobians and Lagrangian Hessians as small SX functions of one node or
   interval, compile them once into a :func:`library` (keyed by what they
   depend on, not by the number of stages), map the loaded kernels, place the
   mapped blocks in the NLP's sparse matrices with
   :func:`liftsim.ocp.oracle.place_blocks`, and compile that placement into an
   oracle library per solver and N that links against the kernels (``link``).
   Function evaluation then costs about a sixth of the expanded SX NLP's per
   iteration (Hessian and Jacobian alike). On the paper lift's full stage the
   kernel library is 2 MB of C (52 s at -O1, 11 s at -O0), the placement at
   N = 50 another 2 MB, mostly sparsity tables (2.2 s at -O1); a warm load
   takes milliseconds. Pass a ``fingerprint`` (a hash of what the kernels and
   the layout depend on) so that a warm start serializes nothing.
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
from liftsim.ocp.toolchain import (
    ENV_CFLAGS,
    ENV_NO_COMPILE,
    OPTIMISATION,
    Compiler,
    compilation_disabled,
    compile_flags,
    find_compiler,
)

#: The toolchain's names stay reachable here, where the kernels' callers look for them.
__all__ = [
    "COMPILE_TIMEOUT", "ENV_CACHE_DIR", "ENV_CFLAGS", "ENV_NO_COMPILE", "OPTIMISATION",
    "Compiler", "Library", "build_count", "cache_directory", "cache_key", "compilation_disabled",
    "compile_flags", "compiled", "find_compiler", "is_compiled", "kernel_functions", "library",
]

log = logging.getLogger(__name__)

#: A build that takes longer is abandoned (and the function evaluated by the VM) [s].
COMPILE_TIMEOUT = 900.0
#: Part of every key: bump it when the set of generated functions changes.
_LAYOUT = "kernels-1"
_SUFFIX = ".dll" if sys.platform == "win32" else ".so"

_loaded: dict[str, ca.Function] = {}
_warned: set[str] = set()
_builds = 0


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
    replaces the serialized functions (their signatures stay in the key).
    """
    digest = hashlib.sha256()
    flags = compile_flags() if flags is None else flags
    bodies = [fingerprint] if fingerprint is not None else [f.serialize() for f in functions]
    for part in (_LAYOUT, ca.__version__, compiler.identity, " ".join(flags), str(derivatives),
                 *(str(f) for f in functions), *bodies):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:32]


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
            library finds them in at load time (``$ORIGIN``)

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
        linked = "".join(f"link:{lib.path.name}" for lib in link)
        key = cache_key([function, *companions], derivatives, compiler,
                        fingerprint=None if fingerprint is None else fingerprint + linked)
        if key in _loaded:
            return _loaded[key]
        folder = Path(cache_dir) if cache_dir is not None else cache_directory()
        if any(lib.path.parent != folder for lib in link):
            raise InputError("link", [str(lib.path) for lib in link], f"libraries in {folder}")
        path = folder / f"{function.name()}_{key}{_SUFFIX}"
        kernel = _load_or_build([function.name()], path, compiler, [lib.path for lib in link],
                                lambda: kernel_functions(function, derivatives) + list(companions))
        kernel = kernel[function.name()]
    except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
        _build_failed(function.name(), exc)
        return function
    _loaded[key] = kernel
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
    """

    path: Path
    functions: dict[str, ca.Function]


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
        The loaded library, or None when compiling is disabled, impossible or
        failed (logged once): the caller then evaluates ``members()`` in the VM.
    """
    compiler = _usable_compiler(name)
    if compiler is None:
        return None
    digest = hashlib.sha256()
    for part in (_LAYOUT, "library", ca.__version__, compiler.identity,
                 " ".join(compile_flags()), fingerprint, *names):
        digest.update(part.encode())
        digest.update(b"\0")
    key = digest.hexdigest()[:32]
    folder = Path(cache_dir) if cache_dir is not None else cache_directory()
    path = folder / f"{name}_{key}{_SUFFIX}"

    def checked() -> Sequence[ca.Function]:
        functions = list(members())
        if [f.name() for f in functions] != list(names):
            raise InputError("members", [f.name() for f in functions], f"functions {list(names)}")
        return functions

    try:
        functions = _load_or_build(names, path, compiler, (), checked)
    except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
        _build_failed(name, exc)
        return None
    return Library(path, functions)


def is_compiled(function: ca.Function) -> bool:
    """True if ``function`` is a loaded library (a ``casadi.external``)."""
    return function.class_name() == "External"


def build_count() -> int:
    """How many libraries this process has compiled (cache misses)."""
    return _builds


def _load_or_build(names: Sequence[str], path: Path, compiler: Compiler,
                   link: Sequence[Path], members: Callable[[], Sequence[ca.Function]]
                   ) -> dict[str, ca.Function]:
    """Externals of ``names`` from the library at ``path``, built from ``members()`` if absent."""
    stale = False
    if path.exists():
        try:
            return _externals(names, path)
        except RuntimeError as exc:  # truncated by a full disk, say: build it again
            log.info("cached %s does not load (%s); rebuilding it", path.name, exc)
            stale = True
    path.parent.mkdir(parents=True, exist_ok=True)
    with _locked(path.with_suffix(".lock")):
        # Another process may have finished the same build while this one waited.
        if stale or not path.exists():
            _build(list(members()), path, compiler, link)
    return _externals(names, path)


def _externals(names: Sequence[str], path: Path) -> dict[str, ca.Function]:
    return {name: ca.external(name, str(path)) for name in names}


def _build(members: list[ca.Function], library: Path, compiler: Compiler,
           link: Sequence[Path] = ()) -> None:
    global _builds
    log.info("compiling %s", library.name)
    _remove_abandoned_builds(library.parent)
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=".build-") as tmp:
        source = f"{members[0].name()}.c"
        generator = ca.CodeGenerator(source, {"with_header": False})
        for member in members:
            generator.add(member)
        generator.generate(tmp + os.sep)
        target = Path(tmp) / library.name
        # A linked library is found by name beside this one, wherever the folder moves.
        linking = [word for lib in link for word in ("-L", str(lib.parent), f"-l:{lib.name}")]
        if linking:
            linking.append("-Wl,-rpath,$ORIGIN")
        result = subprocess.run([*compiler.command, *compile_flags(), source, "-o", str(target),
                                 *linking], cwd=tmp, capture_output=True, text=True,
                                timeout=COMPILE_TIMEOUT)
        if result.returncode != 0:
            raise RuntimeError(f"{compiler.command[0]} exited with {result.returncode}: "
                               f"{result.stderr.strip()[-2000:]}")
        os.replace(target, library)
    _builds += 1


def _remove_abandoned_builds(folder: Path, age: float = 86400.0) -> None:
    """Delete build folders a killed process left behind (older than ``age`` [s])."""
    now = time.time()
    for stale in folder.glob(".build-*"):
        with contextlib.suppress(OSError):
            if now - stale.stat().st_mtime > age:
                shutil.rmtree(stale, ignore_errors=True)


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    try:
        import fcntl
    except ImportError:  # Windows: the atomic replace alone keeps readers safe
        yield
        return
    # The lock file stays: deleting it would let a third process lock a new
    # inode while the second still holds the old one.
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _warn_once(tag: str, message: str, *args: object) -> None:
    if tag not in _warned:
        _warned.add(tag)
        log.warning(message, *args)
