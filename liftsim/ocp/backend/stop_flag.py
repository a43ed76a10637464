"""A flag that stops a fatrop solve running in this process, or moves it into a child.

fatrop takes no iteration callback, and neither an exception raised from the
stream its table is printed to nor a signal ends it (both measured, session
17). It does end, at once, with an exception out of the solver call, when the
gap-closing block of the constraint Jacobian is not an identity: CasADi's
fatrop interface checks that block on every Jacobian evaluation. So the NLP
oracle's Jacobian is scaled by ``1 + gate``, where ``gate`` is this module's
tiny compiled function: 0.0 normally (the Jacobian is unchanged, bit for bit),
1.0 once asked. The next Jacobian evaluation, at most one iteration later,
then makes the solver call raise; the caller that asked knows why.

Two requests, each read at that next evaluation:

* :meth:`StopFlag.request`: the solve ends (a start heading into a poorer optimum).
* :meth:`StopFlag.move`: the process forks *there*, inside the Jacobian
  evaluation, where no lock of CasADi's is held (a fork from the stream fatrop
  prints to leaves the child hung on its logger). The child's gate reads 0.0
  and the solve goes on in the child, iterate for iterate as it would have
  here; the parent's reads 1.0, so its call raises and this process is free
  to run something else beside it (:mod:`liftsim.ocp.strategy.parallel_starts`).
  :meth:`StopFlag.moved` gives the child's pid; None if the fork failed, in
  which case the solve simply went on here.

The flag is the process's, one for every cache folder: use it only while
exactly one fatrop solve runs, in a process with one thread, and
:meth:`StopFlag.clear` it before the next.

The library is a few lines of C built once into the kernel cache folder (it
links the oracles that call it). Without a compiler, :func:`stop_flag` is
None and nothing can be stopped in process.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import logging
import os
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from liftsim.ocp.backend import kernels, toolchain

log = logging.getLogger(__name__)

#: The gate's CasADi name (and C symbol).
GATE = "liftsim_stop_gate"

# The external's API as CasADi loads it. Its input is ignored; it is there because
# CasADi evaluates a call without symbolic inputs once, when the graph is built.
_SOURCE = f"""
#include <unistd.h>
typedef long long int casadi_int;
/* 0: run on; 1: stop; 2: fork, the child runs on and the parent stops */
static volatile int requested = 0;
static volatile long moved = 0;
static const casadi_int scalar[5] = {{1, 1, 0, 1, 0}};

void liftsim_stop_set(int what) {{ requested = what; moved = 0; }}
int liftsim_stop_get(void) {{ return requested; }}
long liftsim_stop_moved(void) {{ return moved; }}

casadi_int {GATE}_n_in(void) {{ return 1; }}
casadi_int {GATE}_n_out(void) {{ return 1; }}
const casadi_int* {GATE}_sparsity_in(casadi_int i) {{ return scalar; }}
const casadi_int* {GATE}_sparsity_out(casadi_int i) {{ return scalar; }}
int {GATE}(const double** arg, double** res, casadi_int* iw, double* w, int mem) {{
  double stop = requested == 1 ? 1.0 : 0.0;
  if (requested == 2) {{
    pid_t pid;
    requested = 0;
    pid = fork();
    if (pid > 0) {{ moved = (long) pid; stop = 1.0; }}
  }}
  if (res[0]) res[0][0] = stop;
  return 0;
}}
"""


@dataclass(frozen=True)
class StopFlag:
    """The loaded stop library.

    Args:
        library: it, as a kernel library the oracles link against
        gate: the ``casadi.external`` read by the oracles' Jacobians
    """

    library: kernels.Library
    gate: ca.Function

    @property
    def _handle(self) -> ctypes.CDLL:
        return _process_handle(str(self.library.path))

    def request(self) -> None:
        """Stop the fatrop solve running now at its next Jacobian evaluation."""
        self._handle.liftsim_stop_set(1)

    def move(self) -> None:
        """Fork at the next Jacobian evaluation: the solve goes on in the child only."""
        self._handle.liftsim_stop_set(2)

    def clear(self) -> None:
        """Let solves run again."""
        self._handle.liftsim_stop_set(0)

    @property
    def requested(self) -> bool:
        """Whether a stop or a move is requested and not yet carried out."""
        return bool(self._handle.liftsim_stop_get())

    def moved(self) -> int | None:
        """The pid of the child a :meth:`move` forked, or None (none yet, or it failed)."""
        return int(self._handle.liftsim_stop_moved()) or None

    def scale(self, anchor: ca.MX) -> ca.MX:
        """``1 + gate``: 1.0 unless a stop is requested [-].

        Args:
            anchor: any scalar of the graph's symbols (its value is not used)
        """
        return 1 + self.gate(anchor)


_handles: list[ctypes.CDLL] = []


def _process_handle(path: str) -> ctypes.CDLL:
    """The process's one flag: the first stop library loaded.

    Every build has the same soname, and the dynamic loader resolves an oracle's
    need for it to the object of that name loaded first, whichever folder the
    oracle is in; this handle is that object (the same file, the first time).
    """
    if not _handles:
        handle = ctypes.CDLL(path)
        handle.liftsim_stop_moved.restype = ctypes.c_long
        _handles.append(handle)
    return _handles[0]


@functools.lru_cache(maxsize=8)
def _load(folder: Path) -> StopFlag | None:
    compiler = kernels.find_compiler()
    if kernels.compilation_disabled() or compiler is None:
        return None
    key = hashlib.sha256((_SOURCE + compiler.identity).encode()).hexdigest()[:16]
    name = f"{GATE}_{key}.so"
    path = folder / name
    try:
        if not path.exists():
            folder.mkdir(parents=True, exist_ok=True)
            with toolchain.locked(folder / f".{name}.lock"):
                if not path.exists():
                    _build(compiler.command, folder, name)
        gate = ca.external(GATE, str(path))
        _process_handle(str(path))
    except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
        log.warning("the stop flag's library did not build (%s): stages cannot be stopped "
                    "in this process", exc)
        return None
    return StopFlag(kernels.Library(path, {GATE: gate}), gate)


def _build(command: tuple[str, ...], folder: Path, name: str) -> None:
    with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as tmp:
        source = Path(tmp) / "stop.c"
        source.write_text(_SOURCE)
        target = Path(tmp) / name
        # The soname lets an oracle's DT_NEEDED entry find the object already loaded.
        toolchain.compile_library(command, ("-O1", *toolchain.LINK_FLAGS), [source.name],
                                  Path(tmp), target, [f"-Wl,-soname,{name}"], jobs=1,
                                  timeout=60.0)
        os.replace(target, folder / name)


def stop_flag(cache_dir: Path | None = None) -> StopFlag | None:
    """The stop flag for oracles in ``cache_dir`` (default: the kernel cache), or None.

    None when compiling is off or impossible: oracles are then not compiled
    either, and no stage can be stopped in this process.
    """
    folder = (Path(cache_dir) if cache_dir is not None else kernels.cache_directory()).resolve()
    flag = _load(folder)
    if flag is not None and not flag.library.path.exists():  # the cache was cleared
        _load.cache_clear()
        flag = _load(folder)
    return flag
