"""Write a solved lift in the formats other tools read: mot, sto, trc, c3d and osim.

:func:`export_solution` is what ``liftsim export`` runs. Every motion file is
sampled once, at the chosen rate, on the exact motion; the files of one call
share their frames.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from liftsim.body.model import JOINT_NAMES
from liftsim.errors import InputError
from liftsim.exchange.axes import Frames, sample_frames
from liftsim.exchange.motion_files import write_kinematics_sto, write_moments_sto, write_mot
from liftsim.exchange.opensim_model import write_osim
from liftsim.exchange.trc import write_trc

#: Formats and what is added to the output stem. ``u`` and ``udot`` are the exact
#: speeds and accelerations (OpenSim Kinematics-analysis style), for inverse dynamics
#: without differentiating the .mot.
FORMATS: dict[str, str] = {"mot": ".mot", "sto": ".sto", "trc": ".trc", "c3d": ".c3d",
                           "u": "_u.sto", "udot": "_udot.sto", "osim": ".osim"}


def output_stem(solution_path: str | Path, out: str | Path | None) -> Path:
    """The path every output's suffix is added to.

    ``out`` may be given with or without a format suffix (``lift.mot`` and ``lift``
    both give the stem ``lift``); by default the outputs sit beside the solution
    file, under its name (``solution.json`` -> ``solution.mot``, ...).
    """
    if out is None:
        return Path(solution_path).with_suffix("")
    out = Path(out)
    known = {"." + suffix.rsplit(".", 1)[1] for suffix in FORMATS.values()}
    return out.with_suffix("") if out.suffix.lower() in known else out


def write_format(solution: Any, fmt: str, path: str | Path, frames: Frames | None = None,
                 rate: float = 100.0, units: str = "mm") -> Path:
    """Write one format.

    Args:
        solution: a :class:`~liftsim.solution.Solution`
        fmt: one of :data:`FORMATS`
        path: the file
        frames: frames already sampled, or None to sample at ``rate``
        rate: frames per second [Hz]
        units: marker length unit of .trc files (c3d is always mm)

    Returns:
        The path.
    """
    if fmt not in FORMATS:
        raise InputError("format", fmt, f"one of {tuple(FORMATS)}")
    if fmt == "osim":
        return write_osim(path, solution.subject.height, solution.subject.mass,
                          solution.task.load,
                          grip_along_hand=solution.task.grip_along_hand)
    frames = frames if frames is not None else sample_frames(solution, rate)
    if fmt == "mot":
        return write_mot(solution, path, frames)
    if fmt == "sto":
        return write_moments_sto(solution, path, frames)
    if fmt in ("u", "udot"):
        return write_kinematics_sto(solution, path, frames, fmt)
    if fmt == "trc":
        return write_trc(path, frames.time, frames.markers, units)
    # c3d needs ezc3d (an optional extra), imported only when asked for.
    from liftsim.exchange.c3d import write_c3d

    return write_c3d(path, frames.time, frames.markers,
                     {j: np.degrees(frames.q[:, k]) for k, j in enumerate(JOINT_NAMES)},
                     {j: frames.moments[:, k] for k, j in enumerate(JOINT_NAMES)})


def export_solution(solution: Any, formats: list[str] | tuple[str, ...], stem: str | Path,
                    rate: float = 100.0, units: str = "mm") -> list[Path]:
    """Write several formats as ``stem + suffix``; returns the paths written."""
    unknown = [f for f in formats if f not in FORMATS]
    if unknown:
        raise InputError("format", unknown[0], f"one of {tuple(FORMATS)}")
    motion = [f for f in formats if f != "osim"]
    frames = sample_frames(solution, rate) if motion else None
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    return [write_format(solution, fmt, stem.with_name(stem.name + FORMATS[fmt]), frames,
                         rate, units) for fmt in dict.fromkeys(formats)]
