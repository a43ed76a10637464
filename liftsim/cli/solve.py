"""``liftsim solve``: predict the lift of a scenario; write solution.json and solution.csv."""

from __future__ import annotations

import argparse
import contextlib
import sys
from dataclasses import replace
from typing import Any

from liftsim.analysis.hints import layout_hints
from liftsim.cli._common import check_output_folder, int_in
from liftsim.cli._exit import EXIT_OK, EXIT_SOLVER
from liftsim.errors import InputError
from liftsim.ocp.backend import kernels
from liftsim.ocp.strategy.iterations import is_iteration
from liftsim.ocp.strategy.solve import solve
from liftsim.scenario import load_scenario
from liftsim.solution import now_iso


def _cmd_solve(args: argparse.Namespace) -> int:
    # Every input is checked before the solve, and nothing is created until it is done.
    scenario = load_scenario(args.scenario)
    out = check_output_folder("--out", args.out)
    for name in ("solution.json", "solution.csv"):
        if (out / name).exists() and not (out / name).is_file():
            raise InputError("--out", str(out), f"a folder where {name} can be written "
                             "(it is a folder or a special file there)")
    options = scenario.options
    changes = {name: getattr(args, name) for name in ("intervals", "max_iterations",
                                                       "time_limit", "solver")
               if getattr(args, name) is not None}
    if args.warm_start == "cold":
        changes["atlas_starts"] = 0
    if changes:
        options = replace(options, **changes)
    progress = None if args.quiet else _live_progress(sys.stderr)
    with (contextlib.nullcontext() if progress is None else kernels.reporting(progress)):
        # A build on an empty cache says what it compiles and for how long.
        solution = solve(scenario.subject, scenario.task, options, progress=progress)
    if progress is not None:
        progress.finish()
    # Plots, reports and playback label the lift by its scenario, not by its folder.
    solution.extra["name"] = scenario.name
    if scenario.description:
        solution.extra["description"] = scenario.description
    solution.extra["created_at"] = now_iso()
    json_path, _ = solution.write_files(out)
    print(f"{scenario.name}: {solution.summary()} -> {json_path}")
    if args.report:
        print(solution.report())  # its notes include the layout hints
    elif not args.quiet:
        for hint in layout_hints(solution):  # a warning, not an error: the lift stands
            print(f"liftsim: note: {hint}", file=sys.stderr)
    if not solution.success:
        print(f"liftsim: solver failed ({solution.blocking or solution.status}): "
              f"{solution.status}, {solution.message}; most violated constraint group: "
              f"{solution.blocking or 'none'} (the unconverged result is in {json_path})",
              file=sys.stderr)
        return EXIT_SOLVER
    return EXIT_OK


class _live_progress:  # noqa: N801 - used like a function
    """Progress lines on a stream: iterations overwrite one live line on a terminal."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream
        self.live = stream.isatty()
        self.open = False

    def __call__(self, line: str) -> None:
        iteration = is_iteration(line)
        if iteration and not self.live:
            return  # a log file gets the per-stage lines only
        if iteration:
            self.stream.write("\r  " + line.ljust(70))
            self.open = True
        else:
            self.finish()
            self.stream.write("  " + line + "\n")
        self.stream.flush()

    def finish(self) -> None:
        if self.open:
            self.stream.write("\n")
            self.open = False


def register(sub: Any) -> None:
    """Add ``solve`` to the ``liftsim`` subcommands."""
    p = sub.add_parser("solve", help="predict the lift of a scenario file",
                       description="Solve a TOML scenario; write solution.json and solution.csv.")
    p.add_argument("scenario", help="scenario TOML file (see scenarios/)")
    p.add_argument("--out", default="liftsim-out", help="output folder (default liftsim-out)")
    p.add_argument("--intervals", type=int_in(4, 1000, "options.intervals"), default=None,
                   help="override options.intervals, in [4, 1000]")
    p.add_argument("--solver", choices=("fatrop", "ipopt"), default=None,
                   help="override options.solver (with --warm-start cold, IPOPT also "
                        "retries a coarse stage fatrop fails)")
    p.add_argument("--max-iterations", type=int_in(1, 100000, "options.max_iterations"),
                   default=None, help="override options.max_iterations (per stage)")
    p.add_argument("--time-limit", type=float, default=None,
                   help="wall-time limit of the solve [s]: IPOPT stops within an iteration, "
                   "fatrop after its stage")
    p.add_argument("--warm-start", choices=("atlas", "cold", "library", "none"), default="atlas",
                   help="atlas (default; 'none' and the old name 'library' mean the same): "
                        "start from the nearest solved lifts shipped with liftsim (the atlas), "
                        "then the cold stages if "
                        "they fail; cold: the coarse and cold stages only")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress lines and no layout notes (errors still print)")
    p.add_argument("--report", action="store_true",
                   help="also print peak ratios, L5/S1 load and the active constraint groups")
    p.set_defaults(func=_cmd_solve)
