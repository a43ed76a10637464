"""The C toolchain, the environment that chooses it, and the background build.

Environment (the cache folder, ``LIFTSIM_CACHE_DIR``, is :mod:`liftsim.cache_folder`'s):
    ``LIFTSIM_NO_COMPILE=1``: never compile; every function is returned as is.
    ``LIFTSIM_CFLAGS``: the optimisation flags of every library, built in the
    foreground, one level only (the test suite's ``-O0``, where many problem
    shapes are each solved a few times).
    ``LIFTSIM_BACKGROUND_BUILD=0``: no background builds; without
    ``LIFTSIM_CFLAGS`` every library is then built at :data:`OPTIMISATION` in
    the foreground, as before the staged build.
    ``CC``: the C compiler (default: the first of cc, gcc, clang on the PATH).

The staged build (the default, :func:`build_levels`): a library missing from the
cache is compiled at :data:`FIRST_BUILD` (-O0: the paper lift's kernels, 2 MB of
C, build about 8x faster than at -O1 and evaluate about 2x slower), one
translation unit per SX function, compiled in parallel on the machine's cores
(:func:`compile_library`); its C is kept in a queue folder of the cache
(``.upgrade-<n>-<library>``), and a detached process (this module run as a
script, the standard library only: :func:`run_upgrades`) compiles it at
:data:`OPTIMISATION` at the lowest priority (``nice 19``), oldest first,
and moves each library into place atomically. Later problems, in the same
process or later ones, load the optimised library when it is there. The
process ends when the queue is empty; a job that fails is dropped (logged to
``.upgrade.log`` in the cache folder) and the -O0 library stays in use.

Everything here reads the environment when called, so a test or a child
process that changes it is followed (the compiler search is memoised per
``CC`` and ``PATH``).
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

ENV_NO_COMPILE = "LIFTSIM_NO_COMPILE"
ENV_CFLAGS = "LIFTSIM_CFLAGS"
ENV_BACKGROUND = "LIFTSIM_BACKGROUND_BUILD"
#: -O1: as fast as -O2 and -O3 on the RNEA kernels (within noise) and 30 % quicker to build.
OPTIMISATION: tuple[str, ...] = ("-O1",)
#: The staged build's first, foreground level.
FIRST_BUILD: tuple[str, ...] = ("-O0",)
#: What every shared library needs.
LINK_FLAGS = ("-fPIC", "-shared")
#: A compile (one library, all its units) that takes longer is abandoned [s].
COMPILE_TIMEOUT = 900.0
#: Queue folders of the background build: ``.upgrade-<time ns>-<library file>``.
QUEUE_PREFIX = ".upgrade-"
#: The lock a background process holds while it works through the queue.
WORKER_LOCK = ".upgrade.lock"
#: What the background processes report (kept below about 100 kB).
WORKER_LOG = ".upgrade.log"
#: A queued job older than this is dropped unbuilt [s].
QUEUE_MAX_AGE = 7 * 86400.0


@dataclass(frozen=True)
class Compiler:
    """A C compiler found on this machine.

    Args:
        command: the command's words, e.g. ``("/usr/bin/cc",)``
        identity: what the cache key records of it (path, arguments, version line)
    """

    command: tuple[str, ...]
    identity: str


def _off(value: str) -> bool:
    return value.strip().lower() in ("0", "false", "no", "off")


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
    """The final flags: ``LIFTSIM_CFLAGS`` (else :data:`OPTIMISATION`), then -fPIC -shared."""
    chosen = tuple(shlex.split(os.environ.get(ENV_CFLAGS, "")))
    return (chosen or OPTIMISATION) + LINK_FLAGS


def background_builds_enabled() -> bool:
    """Whether optimised libraries may be built by a background process.

    Off with ``LIFTSIM_BACKGROUND_BUILD=0``, with ``LIFTSIM_CFLAGS`` (one level,
    the one asked for) and where ``fcntl`` locks do not exist (Windows).
    """
    if _off(os.environ.get(ENV_BACKGROUND, "")) or os.environ.get(ENV_CFLAGS, "").strip():
        return False
    try:
        import fcntl  # noqa: F401
    except ImportError:
        return False
    return True


def build_levels() -> tuple[tuple[str, ...], ...]:
    """The flags of each library level, best first.

    A library is loaded at the first level whose file exists; a missing one is
    built at the last level in the foreground and, when there are two, at the
    first by the background process. One level (:func:`compile_flags`) when
    ``LIFTSIM_CFLAGS`` is set or background builds are off; else
    (:data:`OPTIMISATION`, :data:`FIRST_BUILD`).
    """
    if not background_builds_enabled():
        return (compile_flags(),)
    return (OPTIMISATION + LINK_FLAGS, FIRST_BUILD + LINK_FLAGS)


def parallel_jobs() -> int:
    """How many compiler processes a build runs at once: the cores this process may use."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return max(1, min(cores, 8))


def compile_library(command: Sequence[str], flags: Sequence[str], sources: Sequence[str],
                    folder: Path, target: Path, link: Sequence[str] = (),
                    jobs: int | None = None, timeout: float = COMPILE_TIMEOUT) -> None:
    """Compile C files (one object each, up to ``jobs`` at once) and link them into ``target``.

    Args:
        command: the compiler's words
        flags: compiler flags, passed to every compile and to the link
        sources: file names in ``folder``, largest first is best (they start in order)
        folder: where the sources are and the objects go
        target: the shared library to write
        link: more words for the link (libraries it depends on)
        jobs: compiles at once (default :func:`parallel_jobs`)
        timeout: for the whole build [s]

    Raises:
        RuntimeError: a compile or the link failed (with the compiler's message)
        subprocess.TimeoutExpired: the build took longer than ``timeout``
    """
    jobs = parallel_jobs() if jobs is None else max(1, jobs)
    deadline = time.monotonic() + timeout
    folder = Path(folder)
    waiting = list(sources)
    running: dict[str, subprocess.Popen] = {}
    try:
        while waiting or running:
            while waiting and len(running) < jobs:
                source = waiting.pop(0)
                with open(folder / (source + ".err"), "w") as err:
                    running[source] = subprocess.Popen(
                        [*command, *flags, "-c", source, "-o", source + ".o"], cwd=folder,
                        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err)
            finished = [source for source, proc in running.items() if proc.poll() is not None]
            for source in finished:
                code = running.pop(source).returncode
                if code != 0:
                    message = (folder / (source + ".err")).read_text(errors="replace")
                    raise RuntimeError(f"{command[0]} exited with {code} on {source}: "
                                       f"{message.strip()[-2000:]}")
            if time.monotonic() > deadline:
                raise subprocess.TimeoutExpired(command[0], timeout)
            if not finished:
                time.sleep(0.02)
        objects = [source + ".o" for source in sources]
        result = subprocess.run([*command, *flags, *objects, "-o", str(target), *link],
                                cwd=folder, capture_output=True, text=True,
                                timeout=max(deadline - time.monotonic(), 1.0))
        if result.returncode != 0:
            raise RuntimeError(f"{command[0]} exited with {result.returncode} linking "
                               f"{target.name}: {result.stderr.strip()[-2000:]}")
    finally:
        for proc in running.values():
            proc.kill()
            proc.wait()


def link_words(folder: Path, names: Sequence[str]) -> list[str]:
    """Link words for libraries ``names`` in ``folder``, found beside the new one at load time."""
    words = [word for name in names for word in ("-L", str(folder), f"-l:{name}")]
    if words:
        words.append("-Wl,-rpath,$ORIGIN")
    return words


@contextlib.contextmanager
def locked(path: Path, wait: bool = True) -> Iterator[bool]:
    """Hold an exclusive ``fcntl`` lock on ``path``; yields whether it is held.

    With ``wait=False`` it yields False at once when another process holds it.
    Where ``fcntl`` does not exist (Windows) it yields True without locking: the
    atomic replace alone keeps readers safe.
    """
    try:
        import fcntl
    except ImportError:
        yield True
        return
    # The lock file stays: deleting it would let a third process lock a new
    # inode while the second still holds the old one.
    with open(path, "a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


# -- the background build ---------------------------------------------------------------
def queue_upgrade(folder: Path, sources_from: Path, sources: Sequence[str], target: str,
                  command: Sequence[str], flags: Sequence[str], link: Sequence[str] = (),
                  replace: bool = False) -> Path | None:
    """Queue the build of library ``target`` from C files, for :func:`run_upgrades`.

    Args:
        folder: the cache folder (the library and its queue folder go there)
        sources_from: the folder the C files are in; they are moved out of it
        sources: their names
        target: the library's file name
        command: the compiler's words
        flags: the optimised build's flags
        link: file names of the libraries in ``folder`` it links against (built
            before it, or the job is dropped)
        replace: build it even if ``target`` exists (it did not load)

    Returns:
        The job's folder, or None when one for ``target`` is queued already.
    """
    if is_queued(folder, target):
        return None
    staging = Path(tempfile.mkdtemp(dir=folder, prefix=".build-"))
    try:
        for name in sources:
            shutil.move(str(Path(sources_from) / name), str(staging / name))
        (staging / "job.json").write_text(json.dumps({
            "target": target, "command": list(command), "flags": list(flags),
            "sources": list(sources), "link": list(link), "replace": replace}))
        job = folder / f"{QUEUE_PREFIX}{time.time_ns():020d}-{target}"
        os.rename(staging, job)  # atomic: a worker sees a whole job or none
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return job


def queued(folder: Path) -> list[Path]:
    """The queued jobs in ``folder``, oldest first."""
    try:
        return sorted(p for p in Path(folder).glob(QUEUE_PREFIX + "*")
                      if (p / "job.json").is_file())
    except OSError:
        return []


def is_queued(folder: Path, target: str) -> bool:
    """Whether a job that builds library ``target`` (a file name) is queued in ``folder``."""
    return any(job.name.endswith("-" + target) for job in queued(folder))


def worker_running(folder: Path) -> bool:
    """Whether a background process holds ``folder``'s worker lock now."""
    lock = Path(folder) / WORKER_LOCK
    if not lock.exists():
        return False
    with locked(lock, wait=False) as free:
        return not free


_children: list[subprocess.Popen] = []


def start_worker(folder: Path) -> subprocess.Popen | None:
    """Start a detached background process for ``folder``'s queue, unless one runs.

    It is this file run as a script by the same Python, in a session of its own
    (a Ctrl-C in the terminal does not stop it), with no stdin or stdout; it
    ends when the queue is empty.
    """
    for child in list(_children):  # reap the ones that ended
        if child.poll() is not None:
            _children.remove(child)
    if worker_running(folder):
        return None
    child = subprocess.Popen([sys.executable, "-I", str(Path(__file__).resolve()), "upgrade",
                              str(folder)], cwd=folder, stdin=subprocess.DEVNULL,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True, close_fds=True)
    _children.append(child)
    return child


def wait_for_upgrades(folder: Path, timeout: float = 600.0) -> bool:
    """Wait until ``folder``'s queue is empty and no worker runs; True if so in time."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not queued(folder) and not worker_running(folder):
            return True
        time.sleep(0.1)
    return False


def run_upgrades(folder: Path, idle: bool = False) -> int:
    """Build every queued library of ``folder``, oldest first; how many were built.

    Only one process works through a folder's queue at a time (it holds
    :data:`WORKER_LOCK`); a second one returns 0 at once. ``idle``: compile at
    the lowest priority (``nice 19``), as the background process does.
    """
    folder = Path(folder)
    if idle:
        _be_idle()
    built = 0
    while True:
        with locked(folder / WORKER_LOCK, wait=False) as mine:
            if not mine:
                return built
            while jobs := queued(folder):
                built += _run_job(folder, jobs[0])
        # A job queued after the last look, by a process that saw the lock held and
        # so started no worker, is this one's to build.
        if not queued(folder):
            return built


def _be_idle() -> None:
    # The lowest priority, not SCHED_IDLE: a machine that is never idle (a long
    # sweep on every core) still gets its -O1 libraries, slowly.
    with contextlib.suppress(AttributeError, OSError):
        os.nice(19)


def _run_job(folder: Path, job: Path) -> int:
    """Build one queued library; the job is removed whatever happens. 1 if built."""
    start = time.monotonic()
    try:
        spec = json.loads((job / "job.json").read_text())
        target = folder / spec["target"]
        missing = [name for name in spec["link"] if not (folder / name).exists()]
        if time.time() - job.stat().st_mtime > QUEUE_MAX_AGE:
            _note(folder, f"dropped {target.name}: queued more than a week ago")
            return 0
        if missing:
            _note(folder, f"dropped {target.name}: {', '.join(missing)} is not built")
            return 0
        with locked(target.with_suffix(".lock")):
            if target.exists() and not spec["replace"]:
                return 0  # built meanwhile, by a foreground process say
            out = job / target.name
            compile_library(spec["command"], spec["flags"], spec["sources"], job, out,
                            link_words(folder, spec["link"]))
            os.replace(out, target)
        _note(folder, f"built {target.name} ({' '.join(spec['flags'])}) in "
                      f"{time.monotonic() - start:.1f} s")
        return 1
    except (OSError, ValueError, KeyError, RuntimeError, subprocess.SubprocessError) as exc:
        _note(folder, f"failed {job.name}: {exc}")
        return 0
    finally:
        shutil.rmtree(job, ignore_errors=True)


def _note(folder: Path, line: str) -> None:
    with contextlib.suppress(OSError):
        log = folder / WORKER_LOG
        if log.exists() and log.stat().st_size > 100_000:
            log.unlink()
        with open(log, "a") as out:
            out.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} [{os.getpid()}] {line}\n")


def main(argv: Sequence[str]) -> int:
    """``python toolchain.py upgrade FOLDER``: the background process."""
    if len(argv) != 2 or argv[0] != "upgrade":
        print("usage: toolchain.py upgrade FOLDER", file=sys.stderr)
        return 2
    run_upgrades(Path(argv[1]), idle=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
