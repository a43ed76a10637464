"""One solver call in a forked process of its own, its printed lines sent back as they come.

fatrop takes no iteration callback, and neither an exception raised from the
stream its table is printed to nor a signal interrupts it. In this process a
stage is stopped through :mod:`liftsim.ocp.backend.stop_flag`; a stage run
beside another must run in a child. Forked from this process, with its
solver already built, a call runs in a child that shares every loaded
kernel; the child's Python ``sys.stdout`` (through which CasADi prints
fatrop's table) becomes a pipe, so the parent reads the table row by row
while the child works and can kill it between two rows. A fork of a 180 MB
liftsim process costs 4-5 ms, but the child's first writes to the pages it
shares with the parent are copies: a solve there costs more than here (36 ms
at the benchmark's median). A solve the stop flag moved into a child that it
forked itself is taken over with :meth:`Child.adopted` and
:class:`PipeWriter`.

:func:`usable` says whether forking is safe here: on Linux (macOS's system
libraries do not survive a fork once initialised, which is why Python spawns
its processes there) and with no other thread running (a thread holding a
lock at the fork, such as the background kernel build's, would leave it held
in the child for ever).
"""

from __future__ import annotations

import os
import pickle
import select
import signal
import struct
import sys
import threading
import time as _time
from collections.abc import Callable, Iterable
from typing import Any, NoReturn

#: Message kinds on a child's pipe: a piece of printed text, the call's result.
_TEXT, _RESULT, _ERROR = b"T", b"R", b"E"
#: A message's header: its kind and the length of its body.
_HEADER = struct.Struct(">cQ")


def _send(fd: int, kind: bytes, body: bytes) -> None:
    data = memoryview(_HEADER.pack(kind, len(body)) + body)
    while data:
        data = data[os.write(fd, data):]


def _read_exactly(fd: int, size: int) -> bytes:
    chunks, left = [], size
    while left:
        chunk = os.read(fd, left)
        if not chunk:
            raise EOFError
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def usable() -> bool:
    """Whether a call may run in a forked child here (Linux, no other thread)."""
    return sys.platform.startswith("linux") and threading.active_count() == 1


class _PipeStream:
    """The child's ``sys.stdout``: text goes to the parent a whole line at a time.

    CasADi writes fatrop's table in pieces of a few characters (1600 writes
    for 24 iterations); one message per line keeps the parent's wake-ups to
    one per row.
    """

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self._pieces: list[str] = []

    def write(self, text: str) -> int:
        self._pieces.append(text)
        if "\n" in text:
            self.flush()
        return len(text)

    def flush(self) -> None:
        """Send what was written since the last line went."""
        if self._pieces:
            text, self._pieces = "".join(self._pieces), []
            _send(self.fd, _TEXT, text.encode("utf-8", "replace"))

    def isatty(self) -> bool:
        return False


class Child:
    """A call running in a forked child; the parent reads its text and result.

    Args:
        call: what the child runs; its return value must pickle
    """

    def __init__(self, call: Callable[[], Any]) -> None:
        read, write = os.pipe()
        for stream in (sys.stdout, sys.stderr):
            stream.flush()  # or the child would print the parent's buffered text again
        self.started = _time.perf_counter()
        pid = os.fork()
        if pid == 0:  # the child: never returns
            os.close(read)
            _serve(write, call)
        os.close(write)
        self.pid = pid
        self.fd = read
        self.ended: float | None = None

    @classmethod
    def adopted(cls, pid: int, fd: int, started: float) -> Child:
        """A child forked by other code (a solve the stop flag moved) that writes to ``fd``.

        Args:
            pid: the child's process id
            fd: the read end of the pipe it writes its messages to
            started: when its work started [s, ``time.perf_counter``]
        """
        child = cls.__new__(cls)
        child.pid, child.fd, child.started, child.ended = pid, fd, started, None
        return child

    def read(self) -> tuple[str, Any] | None:
        """The next message, once :func:`ready` has named this child.

        Returns:
            ``("text", str)``, ``("result", value)``, or None when the child
            ended without a result (it was killed, or died).

        Raises:
            RuntimeError: the call raised in the child (its message)
        """
        try:
            kind, size = _HEADER.unpack(_read_exactly(self.fd, _HEADER.size))
            body = _read_exactly(self.fd, size)
        except (EOFError, OSError):
            self._reap()
            return None
        if kind == _TEXT:
            return "text", body.decode("utf-8", "replace")
        self._reap()
        if kind == _ERROR:
            raise RuntimeError(f"the forked solver call failed: {body.decode()}")
        return "result", pickle.loads(body)

    def kill(self) -> None:
        """End the child now (its result, if any, is dropped)."""
        if self.ended is None:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self._reap()

    def _reap(self) -> None:
        if self.ended is None:
            self.ended = _time.perf_counter()
            os.close(self.fd)
            # Reaped later: a child's exit (unmapping a copy of 180 MB) takes
            # milliseconds the parent need not wait for.
            _unreaped.append(self.pid)
            collect()


#: Children that ended and are not yet waited for.
_unreaped: list[int] = []


def collect(block: bool = False) -> None:
    """Wait for the children that ended (without blocking unless ``block``)."""
    for pid in list(_unreaped):
        try:
            done, _ = os.waitpid(pid, 0 if block else os.WNOHANG)
        except ChildProcessError:
            done = pid
        if done:
            _unreaped.remove(pid)


class WallShare:
    """The wall time each child added to the parent's, children taken in the order they answer.

    Children run side by side; the parent waits for them in order. A child
    counts from its start, or from the end of the one taken before it if that
    is later, to its own end: the counted times add up to the parent's wall
    time, never to more.
    """

    def __init__(self) -> None:
        self._until = _time.perf_counter()

    def of(self, child: Child) -> float:
        """The wall time [s] ``child`` added, once it ended."""
        ended = child.ended if child.ended is not None else _time.perf_counter()
        counted = max(0.0, ended - max(child.started, self._until))
        self._until = max(self._until, ended)
        return counted


def ready(children: Iterable[Child], timeout: float | None = None) -> list[Child]:
    """The children with a message waiting (or ended), within ``timeout`` [s]."""
    by_fd = {child.fd: child for child in children if child.ended is None}
    readable, _, _ = select.select(list(by_fd), [], [], timeout)
    return [by_fd[fd] for fd in readable]


class PipeWriter(_PipeStream):
    """The writing end of a child forked by other code: its text, then its result.

    Args:
        fd: the write end of the pipe (the parent reads the other with :meth:`Child.adopted`)
    """

    def finish(self, call: Callable[[], Any]) -> NoReturn:
        """Send what ``call`` returns (or the error it raises) and end this process."""
        _finish(self, call)


def _serve(fd: int, call: Callable[[], Any]) -> None:
    """The child's whole life: run ``call`` with stdout to the pipe, send the result, exit."""
    stream = _PipeStream(fd)
    sys.stdout = stream  # type: ignore[assignment]
    _finish(stream, call)


def _finish(stream: _PipeStream, call: Callable[[], Any]) -> NoReturn:
    code = 0
    try:
        result = call()
        stream.flush()
        _send(stream.fd, _RESULT, pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL))
    except BaseException as error:  # noqa: BLE001 - everything must reach the parent
        code = 1
        try:
            _send(stream.fd, _ERROR, f"{type(error).__name__}: {error}".encode())
        except OSError:
            pass
    finally:
        # No atexit handlers, no flushing of the parent's copied buffers.
        os._exit(code)
