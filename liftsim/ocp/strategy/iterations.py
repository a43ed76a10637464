"""Per-iteration progress from the solvers: IPOPT's callback and fatrop's own log.

IPOPT calls CasADi's ``iteration_callback`` every iteration (:class:`IpoptReport`),
which can also stop it at the solve's deadline. fatrop does not call it, and
takes no wall-time limit: its only report is the iteration table it prints.
CasADi sends that text through Python's ``sys.stdout``, so :class:`FatropReport`
stands in for ``sys.stdout`` during a fatrop solve and turns each row of the
table into the same progress line. Everything that is not fatrop's (banner,
table, timers) passes through untouched.
"""

from __future__ import annotations

import re
import sys
import time as _time
from collections.abc import Callable
from types import TracebackType
from typing import Any, TextIO

import casadi as ca

Progress = Callable[[str], None]

#: one row of fatrop's iteration table: iteration (``r``: restoration), objective
_ROW = re.compile(r"^\s*(\d+)(r?)\s+([-+]?\d\.\d+e[-+]\d+)\s")


def progress_line(stage: str, iteration: int, objective: float, restoration: bool = False) -> str:
    """The progress line of one iteration (the CLI's live line keys on its form)."""
    phase = " (restoration)" if restoration else ""
    return f"{stage}: iteration {iteration}{phase}, objective {objective:.6f}"


_ITERATION = re.compile(r"^(coarse )?[^:\s]+: iteration \d+")


def is_iteration(line: str) -> bool:
    """Whether a progress line reports one iteration (not a stage's end).

    Keyed on the line's start: a failed stage's end line also holds ": iteration "
    (``stage cold: iteration_limit (fatrop: iteration limit ...)``) and must be kept.
    """
    return bool(_ITERATION.match(line))


class IpoptReport(ca.Callback):
    """IPOPT's per-iteration callback: one progress line, and a stop at the deadline.

    Args:
        stage: the stage's name in the progress lines
        nx: number of decision variables
        ng: number of constraint rows
        progress: called with one line per iteration, or None
        deadline: ``time.perf_counter()`` value to stop at, or None
    """

    def __init__(self, stage: str, nx: int, ng: int, progress: Progress | None,
                 deadline: float | None) -> None:
        ca.Callback.__init__(self)
        self.stage, self.nx, self.ng = stage, nx, ng
        self.progress, self.deadline = progress, deadline
        self.iteration = 0
        self.construct("report_" + "".join(c if c.isalnum() else "_" for c in stage), {})

    def get_n_in(self) -> int:
        """The callback takes the nlpsol outputs."""
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        """One output: stop (1) or go on (0)."""
        return 1

    def get_name_in(self, i: int) -> str:
        """Input ``i`` is nlpsol output ``i``."""
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        """The output's name."""
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        """Dense vectors for what the report reads, empty otherwise."""
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg: list) -> list:
        """One iteration: report it, and stop past the deadline."""
        # IPOPT's callback count starts at 0 for the starting point, as its table does
        if self.progress is not None:
            self.progress(progress_line(self.stage, self.iteration, float(arg[1])))
        self.iteration += 1
        late = self.deadline is not None and _time.perf_counter() > self.deadline
        return [1 if late else 0]


#: What CasADi prints when a stop requested through
#: :mod:`liftsim.ocp.backend.stop_flag` ends a fatrop solve.
_STOPPED = "Structure mismatch: gap-closing constraints"


class FatropReport:
    """Stands in for ``sys.stdout`` while fatrop runs, reporting its iteration rows.

    Use as a context manager around the solver call, with fatrop's print level
    at 5 (the only level that prints the table). Rows become progress lines;
    with ``echo`` (the user asked for the solver's output) all text is also
    written on, otherwise fatrop's banner, table and timers are dropped and
    any other text is written on. Output of other threads during the solve
    passes through the same filter.

    A stage run in a forked process (:mod:`liftsim.ocp.strategy.forked`) prints
    into a pipe; its text is handed to :meth:`feed` instead, outside any
    context.

    Args:
        stage: the stage's name in the progress lines
        progress: called with one line per iteration, or None
        echo: write fatrop's own output on as well
        on_row: called with (iteration, objective, restoration) for every row
            of the table, or None
    """

    def __init__(self, stage: str, progress: Progress | None, echo: bool = False,
                 on_row: Callable[[int, float, bool], None] | None = None) -> None:
        self.stage, self.progress, self.echo, self.on_row = stage, progress, echo, on_row
        self.iterations = 0
        #: takes the text instead, when it returns True (a solve moved into a
        #: forked child sends its table on: :mod:`liftsim.ocp.backend.stop_flag`)
        self.divert: Callable[[str], bool] | None = None
        self._pending = ""
        self._in_banner = self._in_timers = False
        self._stream: TextIO | None = None
        #: whether this report stands in for sys.stdout (inside its context)
        self._standing_in = False

    # -- context --------------------------------------------------------------------
    def __enter__(self) -> FatropReport:
        self._stream, sys.stdout = sys.stdout, self  # type: ignore[assignment]
        self._standing_in = True
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        if self._pending:
            self._line(self._pending)
            self._pending = ""
        sys.stdout = self._stream  # type: ignore[assignment]
        self._stream = None
        self._standing_in = False

    def feed(self, text: str) -> None:
        """Text printed elsewhere (a forked process): sorted as :meth:`write` sorts it."""
        self._stream = sys.stdout if self._stream is None else self._stream
        self.write(text)

    def close(self) -> None:
        """The end of fed text: a last line without its newline is sorted too."""
        if self._pending:
            self._line(self._pending)
            self._pending = ""

    # -- the file interface fatrop's output arrives through -----------------------------
    def write(self, text: str) -> int:
        """Take text in any pieces; whole lines are sorted as they complete."""
        if self.divert is not None and self.divert(text):
            return len(text)
        lines = (self._pending + text).split("\n")
        self._pending = lines.pop()
        for line in lines:
            self._line(line + "\n")
        return len(text)

    def flush(self) -> None:
        """Flush the real stream."""
        if self._stream is not None:
            self._stream.flush()

    def __getattr__(self, name: str) -> Any:
        # encoding, isatty, fileno, ...: whatever the real stream says
        stream = self.__dict__.get("_stream")
        if stream is None:
            raise AttributeError(name)
        return getattr(stream, name)

    def _line(self, line: str) -> None:
        if self._is_fatrop(line):
            if self.echo:
                self._stream.write(line)
        else:
            self._stream.write(line)

    def _is_fatrop(self, line: str) -> bool:
        text = line.strip()
        if text.startswith("*****"):
            self._in_banner = not self._in_banner
            return True
        if self._in_banner or text.startswith("iter    objective"):
            return True
        row = _ROW.match(line)
        if row is not None:
            self.iterations += 1
            iteration, objective = int(row.group(1)), float(row.group(3))
            restoration = bool(row.group(2))
            if self.progress is not None:
                line = progress_line(self.stage, iteration, objective, restoration)
                if self._standing_in:
                    # A progress that prints (progress=print) must reach the real stream,
                    # not come back into this one halfway through a write.
                    sys.stdout = self._stream  # type: ignore[assignment]
                    try:
                        self.progress(line)
                    finally:
                        sys.stdout = self  # type: ignore[assignment]
                else:
                    self.progress(line)
            if self.on_row is not None:
                self.on_row(iteration, objective, restoration)
            return True
        if text.startswith("Uncaught Exception:") and _STOPPED in text:
            return True  # a stop requested through liftsim's stop flag
        if text.startswith("operation") and "time (s)" in text:
            self._in_timers = True
            return True
        if self._in_timers:
            if text.startswith("total"):
                self._in_timers = False
            return True
        return not text  # fatrop's blank lines around its banner
