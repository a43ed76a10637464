"""The kernel cache folder: what it holds, and clearing it.

Four kinds of file live in :func:`liftsim.ocp.backend.kernels.cache_directory`:

* ``kernels_<key>.so``: one problem shape's compiled stage kernels (any N, either
  solver), the costly build;
* ``lift_<key>.so`` (and other ``<name>_<key>.so``): an NLP oracle of one N and
  solver, linked against its shape's kernels, or another compiled function;
* ``problem_<key>.casadi.gz``: a shape's stage functions as serialized SX
  (:mod:`liftsim.ocp.backend.stage_library`), read only when its kernels must be built again;
* ``urdf_<key>.urdf``: a subject's rendered URDF (:mod:`liftsim.body.rendered`).

Beside them, ``.upgrade-*`` folders hold the C of libraries queued for the
background -O1 build (:mod:`liftsim.ocp.backend.toolchain`), each removed once built.

Nothing prunes the folder by itself; every file is rebuilt on demand, so
clearing it costs only the next builds. A process that has a library loaded
keeps using it after the file is deleted (the system keeps the mapping).
"""

from __future__ import annotations

import contextlib
import shutil
from dataclasses import dataclass
from pathlib import Path

from liftsim.ocp.backend import kernels, toolchain

#: File kinds by how their names start and end, in report order.
KINDS = (("kernel libraries", "kernels_", ".so"), ("stored problems", "problem_", ".casadi.gz"),
         ("rendered models", "urdf_", ".urdf"), ("other libraries", "", ".so"))


@dataclass(frozen=True)
class CacheContents:
    """What the cache folder holds.

    Args:
        folder: the cache folder (it may not exist yet)
        counts: number of files per kind (:data:`KINDS`)
        sizes: bytes per kind
        queued: libraries queued for the background -O1 build
        building: whether a background process is building them now
    """

    folder: Path
    counts: dict[str, int]
    sizes: dict[str, int]
    queued: int = 0
    building: bool = False

    @property
    def total_bytes(self) -> int:
        """Bytes of every cached file."""
        return sum(self.sizes.values())

    def summary(self) -> str:
        """One line per kind, then the total."""
        lines = [f"kernel cache: {self.folder}"]
        for kind, _, _ in KINDS:
            lines.append(f"  {kind:<17s}{self.counts[kind]:>5d}  {self.sizes[kind] / 1e6:8.1f} MB")
        lines.append(f"  {'total':<17s}{sum(self.counts.values()):>5d}  "
                     f"{self.total_bytes / 1e6:8.1f} MB")
        if self.queued or self.building:
            lines.append(f"  {'queued for -O1':<17s}{self.queued:>5d}  "
                         + ("(a background process is compiling them)" if self.building
                            else "(built by the next solve's background process)"))
        return "\n".join(lines)


def _kind(name: str) -> str | None:
    for kind, start, end in KINDS:
        if name.startswith(start) and name.endswith(end):
            return kind
    return None


def contents(folder: Path | None = None) -> CacheContents:
    """Count and size the cached files (default folder: :func:`kernels.cache_directory`)."""
    folder = kernels.cache_directory() if folder is None else Path(folder)
    counts = {kind: 0 for kind, _, _ in KINDS}
    sizes = dict(counts)
    if folder.is_dir():
        for path in folder.iterdir():
            kind = _kind(path.name)
            if kind is not None and path.is_file():
                with contextlib.suppress(OSError):  # removed meanwhile by another process
                    sizes[kind] += path.stat().st_size
                    counts[kind] += 1
    return CacheContents(folder, counts, sizes, len(toolchain.queued(folder)),
                         toolchain.worker_running(folder))


def clear(folder: Path | None = None) -> CacheContents:
    """Delete every cached file, lock, abandoned build and queued -O1 build.

    Returns what was there. Only liftsim's own files are touched: anything else
    in the folder stays. A background process building meanwhile drops the jobs
    it finds gone.
    """
    folder = kernels.cache_directory() if folder is None else Path(folder)
    before = contents(folder)
    if folder.is_dir():
        for path in folder.iterdir():
            with contextlib.suppress(OSError):
                if path.name.startswith((".build-", toolchain.QUEUE_PREFIX)) and path.is_dir():
                    shutil.rmtree(path, ignore_errors=True)
                elif path.name.startswith(".urdf-") and path.suffix == ".tmp":
                    path.unlink()  # a render written aside by a process that died
                elif (_kind(path.name) is not None
                      or path.suffix in (".lock", kernels.REQUEUED_SUFFIX)
                      or path.name == toolchain.WORKER_LOG):
                    path.unlink()
    return before
