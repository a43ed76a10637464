"""``liftsim init``: write a commented scenario template to start a new lift from."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from liftsim.cli._exit import EXIT_OK
from liftsim.errors import InputError

#: The template: the paper's lift with every commonly changed field explained.
#: It must load as it is (tests/cli/test_init.py solves it).
TEMPLATE = '''\
# A liftsim scenario. Solve it with:  liftsim solve {file} --out result
# Every value below is the paper's example lift; change what differs in your task.
# Units are SI: metres, kilograms, seconds; angles in degrees where the key says _deg.
name = "{name}"
description = "describe the task here"

[subject]                      # who lifts (all optional)
height = 1.8                   # body height [m], 1.0-2.3
mass = 96.8                    # body mass [kg], 20-250
# strength_multiplier = {{ knee = 0.5 }}        # weaker joints, per joint, (0, 10]
# flexion_strength = {{ hip = 600 }}            # or give strengths [N m], both sides together
# strength_model = "anderson2007"             # posture/velocity-dependent hip, knee, ankle
# sex = "female"                              # population strengths: "female" or "male",
# age = 40                                    #   age [years] 18-100,
# strength_percentile = 25                    #   percentile [%] 1-99 (default 50)
# strength_source = "paper"                   # the paper's strengths (default without sex/age)

[task]                         # what is lifted
load = 8.86                    # box mass [kg], 0-60
box_width = 0.30               # box size along x, forward [m]
box_height = 0.30              # box size along z, up [m]
duration = 2.6                 # lift time [s], (0, 20]
tolerance = 0.02               # clearance kept between box and table/body [m]
# edge_clearance = 0.09        # room before the table's edge until the box is above the top
                               #   [m], 0-0.5 (default: the tolerance, the paper's)
# platform_height = 0.0        # the feet this far above the floor the box may rest on [m], 0-0.5

[task.start]                   # where the box starts: centre (x forward of the ankle, z up) [m]
box_center = [0.45, 0.15]      # (or segment_angles_deg = [5 angles] for a given posture)

[task.end]                     # where the box ends [m]
box_center = [0.55, 1.52]

[task.table]                   # delete this table for a lift without a table
front_edge_x = 0.35            # table front edge, forward of the ankle [m]
top_height = 1.37              # table top above the floor [m]
open_below = true              # only the top slab is an obstacle
thickness = 0.04               # top slab thickness [m]

[options]                      # how the lift is computed
intervals = 50                 # time steps; 25 is ~3x faster and coarser
# criterion = "effort"         # effort (the paper's), torque, jerk, power, minimax
# box_path_weight = 25.0       # cost on the box's acceleration: truer arms, slower solves
# [options.constraints]        # switch rules off, e.g. box_table = false
'''


def write_template(path: str | Path, force: bool = False) -> Path:
    """Write the commented scenario template; refuses to overwrite unless ``force``.

    Raises:
        InputError: the file exists (and ``force`` is False) or is not a ``.toml`` file.
    """
    path = Path(path)
    if path.suffix != ".toml":
        raise InputError("scenario", str(path), "a file name ending in .toml")
    if path.exists() and not force:
        raise InputError("scenario", str(path), "a file that does not exist yet (or --force)")
    path.write_text(TEMPLATE.format(file=path.name, name=path.stem))
    return path


def _cmd_init(args: argparse.Namespace) -> int:
    path = write_template(args.scenario, force=args.force)
    print(f"wrote {path}; edit it, then: liftsim solve {path} --out result")
    return EXIT_OK


def register(sub: Any) -> None:
    """Add ``init`` to the ``liftsim`` subcommands."""
    p = sub.add_parser("init", help="write a commented scenario template",
                       description="Write a commented scenario TOML (the paper's lift) to edit.")
    p.add_argument("scenario", help="file to write, e.g. my_lift.toml")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.set_defaults(func=_cmd_init)
