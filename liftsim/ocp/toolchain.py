"""The C toolchain the kernels are compiled with, and the environment that chooses it.

Environment (the cache folder, ``LIFTSIM_CACHE_DIR``, is :mod:`liftsim.cache_folder`'s):
    ``LIFTSIM_NO_COMPILE=1``: never compile; every function is returned as is.
    ``LIFTSIM_CFLAGS``: the optimisation flags (default ``-O1``). ``-O0`` builds
    about 5x faster and evaluates about 2x slower: the test suite's choice, where
    many problem shapes are each solved a few times.
    ``CC``: the C compiler (default: the first of cc, gcc, clang on the PATH).

Everything here reads the environment when called, so a test or a child
process that changes it is followed (the compiler search is memoised per
``CC`` and ``PATH``).
"""

from __future__ import annotations

import functools
import os
import shlex
import shutil
import subprocess
from dataclasses import dataclass

ENV_NO_COMPILE = "LIFTSIM_NO_COMPILE"
ENV_CFLAGS = "LIFTSIM_CFLAGS"
#: -O1: as fast as -O2 and -O3 on the RNEA kernels (within noise) and 30 % quicker to build.
OPTIMISATION: tuple[str, ...] = ("-O1",)
#: What every shared library needs.
LINK_FLAGS = ("-fPIC", "-shared")


@dataclass(frozen=True)
class Compiler:
    """A C compiler found on this machine.

    Args:
        command: the command's words, e.g. ``("/usr/bin/cc",)``
        identity: what the cache key records of it (path, arguments, version line)
    """

    command: tuple[str, ...]
    identity: str


def compilation_disabled() -> bool:
    """True when ``LIFTSIM_NO_COMPILE`` asks for CasADi's virtual machine only."""
    return os.environ.get(ENV_NO_COMPILE, "").strip().lower() not in ("", "0", "false", "no")


def find_compiler() -> Compiler | None:
    """The compiler ``CC`` names, else the first of cc, gcc, clang that runs; None if none."""
    return _find_compiler(os.environ.get("CC", ""), os.environ.get("PATH", os.defpath))


@functools.lru_cache(maxsize=8)
def _find_compiler(cc: str, path: str) -> Compiler | None:
    # An explicit CC that does not run is not replaced by another compiler:
    # the user asked for that one.
    candidates = [shlex.split(cc)] if cc.strip() else [["cc"], ["gcc"], ["clang"]]
    for words in candidates:
        exe = shutil.which(words[0], path=path)
        if exe is None:
            continue
        try:
            out = subprocess.run([exe, *words[1:], "--version"], capture_output=True,
                                 text=True, timeout=60, check=True).stdout
        except (OSError, subprocess.SubprocessError):
            continue
        version = out.splitlines()[0] if out else "unknown version"
        return Compiler((exe, *words[1:]), " ".join([exe, *words[1:], version]))
    return None


def compile_flags() -> tuple[str, ...]:
    """The compiler flags: ``LIFTSIM_CFLAGS`` (else :data:`OPTIMISATION`), then -fPIC -shared."""
    chosen = tuple(shlex.split(os.environ.get(ENV_CFLAGS, "")))
    return (chosen or OPTIMISATION) + LINK_FLAGS
