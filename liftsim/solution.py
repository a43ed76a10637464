"""The record of a predicted lift, with its JSON and CSV files."""

from __future__ import annotations

import contextlib
import csv
import functools
import json
import math
import os
import secrets
import shutil
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, field, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from liftsim._optional import require
from liftsim._process import pid_alive
from liftsim._validation import is_number, read_text_file
from liftsim.analysis.capability import percent_capable
from liftsim.analysis.derived import derived
from liftsim.analysis.ergonomics import niosh_for_solution, niosh_record
from liftsim.analysis.hints import layout_hints
from liftsim.analysis.peaks import PER_INTERVAL as PEAKS_PER_INTERVAL
from liftsim.analysis.peaks import ExactPeaks, exact_peaks, moments_and_strength
from liftsim.analysis.sensitivity import active_groups
from liftsim.analysis.verdict import Verdict, verdict
from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import JOINT_NAMES, model_for
from liftsim.errors import InputError, LiftsimError
from liftsim.ocp.formulation.motion import sample
from liftsim.options import Options
from liftsim.scenario import options_from_dict, subject_from_dict, task_from_dict
from liftsim.subject import Subject
from liftsim.task import Task

SCHEMA_VERSION = 1

#: The unit of every quantity in ``solution.json`` (key -> unit; "-" is dimensionless).
UNITS: dict[str, str] = {
    "time": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "jerk": "rad/s^3",
    "segment_angles_deg": "deg", "moments": "N m", "strength": "N m", "ratio": "-",
    "effort": "s", "box_center": "m", "cg": "m", "knee": "m", "l5s1_moment": "N m",
    "l5s1_compression": "N", "l5s1_shear": "N", "cop_x": "m", "joint_forces": "N",
    "peak_l5s1_compression_N": "N", "peak_ratios": "-", "solve_time_s": "s",
    "build_time_s": "s", "violations": "unit of each constraint group",
    "niosh.rwl_kg": "kg", "niosh.lifting_index": "-", "niosh.*_m": "m",
    "percent_capable.percent": "%", "percent_capable.whole_lift_percent": "%",
    "percent_capable.need_c1": "- (peak torque per side / (m g h))",
    "subject.height": "m", "subject.mass": "kg", "task.load": "kg", "task.duration": "s",
    "task.box_width": "m", "task.box_height": "m", "task.tolerance": "m",
    "task.edge_clearance": "m", "task.platform_height": "m", "created_at": "ISO 8601, UTC",
}


def now_iso() -> str:
    """The current UTC time as an ISO 8601 string to the second, e.g. ``2026-12-14T05:30:00Z``."""
    return datetime.now(timezone.utc).replace(microsecond=0).isoformat().replace("+00:00", "Z")


@dataclass(frozen=True)
class StageStats:
    """What one continuation stage cost.

    Attributes:
        name: ``"smooth"`` (layout and CG constraints off) or ``"full"``
        return_status: the solver's own message, e.g. ``"Solve_Succeeded"``
        status: ``"success"``, ``"infeasible"``, ``"iteration_limit"`` or ``"solver_error"``
        iterations: solver iterations
        solve_time_s: wall time of the solve [s]
        build_time_s: wall time spent building this stage's NLP and solver, 0 when cached [s]
        objective: objective value at the end of the stage
        variables: number of decision variables
        constraints: number of constraints
    """

    name: str
    return_status: str
    status: str
    iterations: int
    solve_time_s: float
    build_time_s: float
    objective: float
    variables: int
    constraints: int


@dataclass(frozen=True, eq=False)
class Solution:
    """A predicted lift. Arrays have one row per node unless said otherwise.

    Attributes:
        status: ``"success"``, ``"infeasible"``, ``"iteration_limit"`` or ``"solver_error"``
        message: the solver's own return status of the last stage
        blocking: for a failed solve, the constraint group violated the most
        time: node times [s]
        q: URDF joint angles [rad]
        qd: joint velocities [rad/s]
        qdd: joint accelerations [rad/s^2]
        jerk: joint jerk per interval, one row fewer [rad/s^3]
        segment_angles_deg: the paper's segment angles [deg]
        moments: joint moments, positive = flexion [N m]
        strength: the strength that applies to each moment's direction [N m]
        ratio: moments / strength [-]
        effort: the objective, integral of sum (M/S)^2 [s]
        box_center: box centre (x, z) [m]
        cg: system (body and load) centre of gravity (x, z) [m]
        knee: knee position (x, z) [m]
        violations: largest violation per constraint group (0 when satisfied)
        stages: solver statistics per continuation stage
        build_time_s: time to build the model and NLPs, 0 for cached ones [s]
        subject, task, options: the inputs, to rerun the case
        l5s1_moment: net L5/S1 moment, positive = flexion [N m]
        l5s1_compression: L5/S1 disc compression, single equivalent extensor [N]
        l5s1_shear: L5/S1 anterior shear [N]
        cop_x: centre of pressure under the feet, x [m]
        joint_forces: reaction force (x, z) at each joint centre, world frame,
            shape (N+1, 5, 2) [N]
        sensitivity: per constraint group, active count and multiplier sums
            (see :func:`liftsim.solve.sensitivity`)
        extra: results added by analyses (low-back load, NIOSH, ...)
    """

    status: str
    message: str
    blocking: str
    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray
    segment_angles_deg: np.ndarray
    moments: np.ndarray
    strength: np.ndarray
    ratio: np.ndarray
    effort: float
    box_center: np.ndarray
    cg: np.ndarray
    knee: np.ndarray
    violations: dict[str, float]
    stages: tuple[StageStats, ...]
    build_time_s: float
    subject: Subject
    task: Task
    options: Options
    l5s1_moment: np.ndarray = field(default_factory=lambda: np.zeros(0))
    l5s1_compression: np.ndarray = field(default_factory=lambda: np.zeros(0))
    l5s1_shear: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cop_x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    joint_forces: np.ndarray = field(default_factory=lambda: np.zeros((0, 5, 2)))
    sensitivity: dict[str, dict[str, float]] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Whether the last stage converged."""
        return self.status == "success"

    @property
    def iterations(self) -> int:
        """Solver iterations over all stages."""
        return sum(s.iterations for s in self.stages)

    @property
    def solve_time_s(self) -> float:
        """Solver wall time over all stages [s]."""
        return sum(s.solve_time_s for s in self.stages)

    @property
    def peak_l5s1_compression(self) -> float:
        """Largest L5/S1 compression over the nodes [N] (NaN if not computed)."""
        return float(np.max(self.l5s1_compression)) if self.l5s1_compression.size else math.nan

    @property
    def peak_ratios(self) -> np.ndarray:
        """Largest |moment / strength| of each joint over the nodes, in JOINT_NAMES order."""
        return np.abs(self.ratio).max(axis=0)

    @property
    def name(self) -> str:
        """The scenario's name, or empty when it was not given."""
        return str(self.extra.get("name", ""))

    @property
    def max_violation(self) -> float:
        """Largest violation over every constraint group."""
        return max(self.violations.values(), default=0.0)

    @functools.cached_property
    def _exact_motion(self) -> dict[str, np.ndarray]:
        """The motion sampled between the nodes as the verdict's measures read it (once)."""
        return self.dense(PEAKS_PER_INTERVAL)

    @functools.cached_property
    def exact_peaks(self) -> ExactPeaks:
        """Peaks of L5/S1 load, |moment|/strength and CoP on the exact motion between nodes.

        Computed once (a few tenths of a second), see :mod:`liftsim.analysis.peaks`.
        """
        return exact_peaks(self, dense=self._exact_motion)

    @functools.cached_property
    def verdict(self) -> Verdict:
        """Acceptable, investigate or redesign, with the reason and the limiting measure.

        ``not_valid`` when the solve did not converge; see :mod:`liftsim.analysis.verdict`.
        """
        return verdict(self)

    def summary(self) -> str:
        """One line: status, effort, iterations, time."""
        text = (f"{self.status}: effort {self.effort:.4f}, {self.iterations} iterations, "
                f"solve {self.solve_time_s:.2f} s, build {self.build_time_s:.2f} s")
        if not self.success:
            text += f" ({self.message}; most violated: {self.blocking})"
        return text

    def report(self) -> str:
        """A few lines for people: the verdict, peaks, low-back load and what constrains it."""
        lines = [self.summary(), f"verdict: {self.verdict.text()}"]
        lines += [f"note: {hint}" for hint in layout_hints(self)]
        lines.append("peak |moment/strength|: " + ", ".join(
            f"{j} {p:.2f}" for j, p in zip(JOINT_NAMES, self.peak_ratios, strict=True)))
        if self.l5s1_compression.size:
            lines.append(f"peak L5/S1 compression {self.peak_l5s1_compression:.0f} N "
                         "(NIOSH action limit 3400 N, maximum permissible 6400 N)")
        capable = self.percent_capable()
        lines.append("percent capable (five joints; sources in the JSON): " + ", ".join(
            f"{sex} {pct:.0f} %" for sex, pct in capable.whole_lift.items()))
        lines.append("strength modelled: " + self.subject.strength_label())
        niosh = self._niosh_record()
        if "lifting_index" in niosh:
            lines.append(f"NIOSH RWL {niosh['rwl_kg']:.1f} kg, LI {niosh['lifting_index']:.2f} "
                         f"({self.task.niosh.describe()})")
        groups = active_groups(self.sensitivity)
        if groups:
            lines.append("active constraint groups (effort decrease per unit relaxation):")
            lines += [f"  {g.name}: {g.active} active, {g.multiplier_sum:.3g} s per {g.unit}"
                      for g in groups]
        return "\n".join(lines)

    # -- dense sampling from the exact polynomials ------------------------------------
    def sample(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """Motion and derived quantities at arbitrary instants.

        Args:
            t: instants within [0, T] [s]

        Returns:
            Arrays keyed like the attributes: ``q``, ``qd``, ``qdd``,
            ``segment_angles_deg``, ``moments``, ``box_center``, ``cg``, ``knee``.
        """
        t = np.asarray(t, dtype=float)
        q, qd, qdd = sample(self.time, self.q, self.qd, self.qdd, self.jerk, t)
        dyn = dynamics_for(model_for(self.subject, self.task))
        return derived(dyn, self.task, q, qd, qdd) | {"time": t}

    def replaced(self, **changes: Any) -> Solution:
        """``dataclasses.replace``, keeping what a warm start from this solution reuses."""
        out = replace(self, **changes)
        if hasattr(self, "_warm_start"):
            object.__setattr__(out, "_warm_start", self._warm_start)
        return out

    def dense(self, per_interval: int = 10) -> dict[str, np.ndarray]:
        """:meth:`sample` on a grid ``per_interval`` times finer than the nodes."""
        n = len(self.time) - 1
        return self.sample(np.linspace(self.time[0], self.time[-1], n * per_interval + 1))

    def niosh(self, **settings: Any) -> Any:
        """The revised NIOSH equation for this lift's start and end box positions.

        Args:
            **settings: :func:`liftsim.analysis.niosh.niosh_from_positions` keywords
                (frequency, duration, coupling, ...) that override the task's
                own work conditions, ``task.niosh``

        Returns:
            A :class:`~liftsim.analysis.niosh.NioshResult` (RWL [kg], LI [-]).
        """
        return niosh_for_solution(self.box_center, self.task.load,
                                  **(self.task.niosh.settings() | settings))

    def percent_capable(self, ages: Sequence[str] | None = None) -> Any:
        """The share of women and men strong enough for this lift (all five joints).

        Args:
            ages: Anderson et al.'s age groups to mix (default the working ages
                18-25 and 55-65); see :mod:`liftsim.analysis.capability`

        Returns:
            A :class:`~liftsim.analysis.capability.Capability` (percentages [%]),
            read on the exact motion between the nodes, as every measure of the
            verdict is (:mod:`liftsim.analysis.peaks`): at the nodes alone the
            share would change with N.
        """
        peak_f, peak_e = self.subject.strengths()
        moments, strength = moments_and_strength(self, dense=self._exact_motion)
        return percent_capable(moments, strength, peak_f, peak_e, self.subject.mass,
                               self.subject.height, **({} if ages is None else {"ages": ages}))

    def _niosh_record(self) -> dict[str, Any]:
        try:
            return niosh_record(self.niosh())
        except LiftsimError as exc:  # e.g. a failed solve with the box below the floor
            return {"error": str(exc)}

    # -- files ----------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary; see README for the schema."""
        arrays = {k: getattr(self, k).tolist() for k in (
            "time", "q", "qd", "qdd", "jerk", "segment_angles_deg", "moments", "strength",
            "ratio", "box_center", "cg", "knee", "l5s1_moment", "l5s1_compression",
            "l5s1_shear", "cop_x", "joint_forces")}
        # Imported here: the package imports solution at start-up.
        from liftsim._version import __version__

        return {
            "schema_version": SCHEMA_VERSION, "name": self.name,
            "created_at": str(self.extra.get("created_at") or now_iso()),
            "liftsim_version": __version__, "units": UNITS,
            "status": self.status, "success": self.success, "message": self.message,
            "blocking": self.blocking, "effort": self.effort, "joint_names": list(JOINT_NAMES),
            "peak_l5s1_compression_N": self.peak_l5s1_compression,
            "peak_ratios": self.peak_ratios.tolist(), "verdict": self.verdict.to_dict(),
            "exact_peaks": self.exact_peaks.to_dict(), "niosh": self._niosh_record(),
            "percent_capable": self.percent_capable().to_dict(),
            "strength_basis": self.subject.strength_basis(),
            **arrays,
            "iterations": self.iterations, "solve_time_s": self.solve_time_s,
            "build_time_s": self.build_time_s, "violations": self.violations,
            "stages": [asdict(s) for s in self.stages],
            "subject": asdict(self.subject), "task": asdict(self.task),
            "options": asdict(self.options), "sensitivity": self.sensitivity,
            # name and created_at are written once, at the top (from_dict puts them back)
            "extra": {k: v for k, v in self.extra.items() if k not in _TOP_LEVEL_EXTRA},
        }

    def to_json(self, path: str | Path) -> Path:
        """Write ``solution.json``-style output atomically and durably; returns the path."""
        path = Path(path)
        _atomic_write(path, lambda fh: fh.write(self._json_text()))
        return path

    def _json_text(self) -> str:
        return json.dumps(self.to_dict(), indent=1, allow_nan=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Solution:
        """Rebuild a Solution from :meth:`to_dict` output.

        Raises:
            InputError: a key is missing, or an array has the wrong shape or is not finite.
        """
        arr = _checked_arrays(data)
        try:
            stages = tuple(StageStats(**s) for s in data["stages"])
            return cls(
                status=_text(data, "status"), message=_text(data, "message"),
                blocking=_text(data, "blocking"),
                effort=float(data["effort"]), violations=_violations(data["violations"]),
                stages=stages, build_time_s=float(data["build_time_s"]),
                subject=subject_from_dict(data["subject"]), task=task_from_dict(data["task"]),
                options=options_from_dict(data["options"]), extra=_extra(data),
                sensitivity=_sensitivity(data.get("sensitivity", {})), **arr,
            )
        except KeyError as exc:
            raise InputError(f"solution.{exc.args[0]}", None, "a value (required)") from None
        except (TypeError, ValueError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError("solution", type(exc).__name__,
                             f"a solution file written by liftsim ({exc})") from None

    @classmethod
    def from_json(cls, path: str | Path) -> Solution:
        """Load a Solution written by :meth:`to_json`.

        Raises:
            InputError: not a readable liftsim solution file (missing, a folder,
                binary, not JSON, nested too deeply, wrong shapes).
        """
        text = read_text_file("solution", path, "solution.json file")
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError("solution", str(path), f"a JSON solution file ({exc})") from None
        except RecursionError:
            raise InputError("solution", str(path),
                             "a JSON solution file (this one is nested too deeply)") from None
        if not isinstance(data, dict):
            raise InputError("solution", str(path), "a JSON object written by liftsim")
        return cls.from_dict(data)

    def columns(self) -> dict[str, np.ndarray]:
        """Node-wise columns for CSV and DataFrame output."""
        cols: dict[str, np.ndarray] = {"time_s": self.time}
        for j, joint in enumerate(JOINT_NAMES):
            cols[f"q_{joint}_rad"] = self.q[:, j]
            cols[f"qd_{joint}_rad_s"] = self.qd[:, j]
            cols[f"qdd_{joint}_rad_s2"] = self.qdd[:, j]
            cols[f"segment_{joint}_deg"] = self.segment_angles_deg[:, j]
            cols[f"moment_{joint}_Nm"] = self.moments[:, j]
            cols[f"strength_{joint}_Nm"] = self.strength[:, j]
            cols[f"ratio_{joint}"] = self.ratio[:, j]
        for name in ("box_center", "cg", "knee"):
            cols[f"{name}_x_m"] = getattr(self, name)[:, 0]
            cols[f"{name}_z_m"] = getattr(self, name)[:, 1]
        if self.l5s1_compression.size:
            cols["l5s1_moment_Nm"] = self.l5s1_moment
            cols["l5s1_compression_N"] = self.l5s1_compression
            cols["l5s1_shear_N"] = self.l5s1_shear
            cols["cop_x_m"] = self.cop_x
        return cols

    def to_csv(self, path: str | Path) -> Path:
        """Write one row per node, atomically and durably; returns the path."""
        path = Path(path)
        _atomic_write(path, self._write_csv)
        return path

    def _write_csv(self, fh: Any) -> None:
        cols = self.columns()
        writer = csv.writer(fh)
        writer.writerow(cols)
        writer.writerows(np.column_stack(list(cols.values())).tolist())

    def write_files(self, out: str | Path) -> tuple[Path, Path]:
        """Write ``solution.json`` and ``solution.csv`` into ``out``, replaced together.

        Both files are written and fsynced in ``out/.tmp-<pid>-<random>/`` first, then
        renamed into place one right after the other, so a kill or a full disk
        leaves the old pair or the new pair (the only window is between the two
        renames, microseconds). Temporary folders of dead processes are removed
        at the next write.

        Returns:
            The paths of the JSON and the CSV file.
        """
        out = Path(out)
        created = not out.exists()
        out.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(out)
        tmp = out / f"{TMP_PREFIX}{os.getpid()}-{secrets.token_hex(4)}"
        targets = (out / "solution.json", out / "solution.csv")
        try:
            tmp.mkdir(exist_ok=True)
            _durable_write(tmp / targets[0].name, lambda fh: fh.write(self._json_text()))
            _durable_write(tmp / targets[1].name, self._write_csv)
            with _folder_lock(out):  # two writers into one folder must not interleave pairs
                for target in targets:
                    os.replace(tmp / target.name, target)
                _fsync_folder(out)
        except OSError as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            if created:  # leave no empty folder behind a failed write
                shutil.rmtree(out, ignore_errors=True)
            # Name the folder: a full disk's write error carries no file name.
            raise OSError(exc.errno, exc.strerror or str(exc),
                          str(exc.filename or out)) from exc
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return targets

    def to_dataframe(self) -> Any:
        """The node-wise columns as a pandas DataFrame (needs pandas)."""
        return require("pandas", "data").DataFrame(self.columns())


#: Entries of ``Solution.extra`` that solution.json holds as top-level keys.
_TOP_LEVEL_EXTRA = ("name", "created_at")


def _extra(data: dict[str, Any]) -> dict[str, Any]:
    """``extra`` of a stored solution, with its name and time stamp kept."""
    extra = dict(data.get("extra", {}))
    for key in _TOP_LEVEL_EXTRA:
        if data.get(key) and not extra.get(key):
            extra[key] = data[key]
    return extra


#: Name prefix of the temporary folder :meth:`Solution.write_files` writes into.
TMP_PREFIX = ".tmp-"


def remove_stale_temporaries(out: Path) -> None:
    """Remove temporaries left in ``out`` by writers that died (their pid is gone).

    These are ``.tmp-<pid>-<random>/`` folders, ``.<name>.<pid>.tmp`` files, and the
    ``solution.json.tmp`` / ``solution.csv.tmp`` that earlier liftsim versions left.
    """
    for entry in out.iterdir():
        name = entry.name
        if name.startswith(TMP_PREFIX):
            pid = name[len(TMP_PREFIX):].split("-")[0]
        elif name.startswith(".") and name.endswith(".tmp"):
            pid = name.rsplit(".", 2)[-2]
        elif name in ("solution.json.tmp", "solution.csv.tmp"):
            pid = ""
        else:
            continue
        if pid.isdigit() and pid_alive(int(pid)):
            continue  # a live writer's (this process's other threads included)
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)


@contextlib.contextmanager
def _folder_lock(folder: Path) -> Iterator[None]:
    """Hold an exclusive flock on the folder itself for a moment (POSIX; none elsewhere)."""
    try:
        import fcntl  # POSIX only
    except ImportError:
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _durable_write(path: Path, write: Any) -> None:
    """Write text through ``write(file)`` and fsync it."""
    with path.open("w", newline="", encoding="utf-8") as fh:
        write(fh)
        fh.flush()
        os.fsync(fh.fileno())


def _fsync_folder(folder: Path) -> None:
    """Flush a folder so that renames in it survive a crash (POSIX; a no-op elsewhere)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _atomic_write(path: Path, write: Any) -> None:
    """Write ``path`` through a fsynced temporary in its folder, then rename it over."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        _durable_write(tmp, write)
        os.replace(tmp, path)
        _fsync_folder(path.parent)
    finally:
        tmp.unlink(missing_ok=True)


def _violations(value: Any) -> dict[str, float]:
    """The violations table: constraint group -> a number."""
    if not isinstance(value, dict) or not all(
            isinstance(k, str) and is_number(v) for k, v in value.items()):
        raise InputError("solution.violations", value, "a table of group name -> number")
    return {k: float(v) for k, v in value.items()}


def _sensitivity(value: Any) -> dict[str, dict[str, float]]:
    """The sensitivity table: group -> {"active": count, "multiplier_sum": number, ...}."""
    ok = isinstance(value, dict) and all(
        isinstance(v, dict) and all(is_number(v.get(k)) for k in ("active", "multiplier_sum"))
        for v in value.values())
    if not ok:
        raise InputError("solution.sensitivity", value,
                         "a table of group name -> {active, multiplier_sum}")
    return {k: dict(v) for k, v in value.items()}


def _text(data: dict[str, Any], key: str) -> str:
    value = data[key]
    if not isinstance(value, str):
        raise InputError(f"solution.{key}", value, "a string")
    return value


#: The arrays of a solution file and their shapes; N is the number of nodes.
_ARRAY_SHAPES: dict[str, tuple[str, ...]] = {
    "time": ("N",), "q": ("N", "5"), "qd": ("N", "5"), "qdd": ("N", "5"), "jerk": ("N-1", "5"),
    "segment_angles_deg": ("N", "5"), "moments": ("N", "5"), "strength": ("N", "5"),
    "ratio": ("N", "5"), "box_center": ("N", "2"), "cg": ("N", "2"), "knee": ("N", "2"),
    "l5s1_moment": ("N?",), "l5s1_compression": ("N?",), "l5s1_shear": ("N?",),
    "cop_x": ("N?",), "joint_forces": ("N?", "5", "2"),
}
#: Arrays that must hold finite numbers (the motion); others may hold NaN.
_FINITE = ("time", "q", "qd", "qdd", "box_center")


def _checked_arrays(data: dict[str, Any]) -> dict[str, np.ndarray]:
    """The solution's arrays, each checked for its shape (and the motion for finiteness)."""
    arrays: dict[str, np.ndarray] = {}
    for key in _ARRAY_SHAPES:
        if key not in data:
            raise InputError(f"solution.{key}", None, "an array (required)")
        try:
            arrays[key] = np.asarray(data[key], dtype=float)
        except (TypeError, ValueError, RecursionError):
            raise InputError(f"solution.{key}", "(not an array of numbers)",
                             "an array of numbers") from None
    nodes = arrays["time"].shape[0] if arrays["time"].ndim == 1 else -1
    if nodes < 2:
        raise InputError("solution.time", arrays["time"].shape, "a list of at least 2 times")
    for key, dims in _ARRAY_SHAPES.items():
        shape = arrays[key].shape
        sizes = {"N": nodes, "N-1": nodes - 1, "5": 5, "2": 2}
        optional = dims[0] == "N?"
        if optional and shape[:1] == (0,):
            continue
        want = tuple(nodes if d == "N?" else sizes[d] for d in dims)
        if shape != want:
            text = "x".join("N" if d == "N?" else d for d in dims)
            raise InputError(f"solution.{key}", f"shape {list(shape)}",
                             f"shape {text} with N = {nodes} nodes" + (" (or empty)"
                                                                        if optional else ""))
        if key in _FINITE and not np.all(np.isfinite(arrays[key])):
            raise InputError(f"solution.{key}", "(NaN or infinite entries)", "finite numbers")
    if np.any(np.diff(arrays["time"]) <= 0):
        raise InputError("solution.time", "(not increasing)", "increasing times")
    return arrays


def solutions_and_labels(solutions: Solution | Sequence[Solution],
                         labels: Sequence[str] | None = None) -> tuple[list[Solution], list[str]]:
    """One solution or several, as a list, with one label each.

    Labels default to each lift's scenario name, else ``lift 1``, ``lift 2`` ...

    Raises:
        InputError: no solutions, something that is not a Solution, or a label count
            that does not match.
    """
    sols = [solutions] if isinstance(solutions, Solution) else list(solutions)
    if not sols or not all(isinstance(s, Solution) for s in sols):
        raise InputError("solutions", solutions, "a Solution or a non-empty list of Solutions")
    if labels is None:
        labels = [s.name or f"lift {k + 1}" for k, s in enumerate(sols)]
    labels = [str(label) for label in labels]
    if len(labels) != len(sols):
        raise InputError("labels", labels, f"one label per solution ({len(sols)})")
    return sols, labels
