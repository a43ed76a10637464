"""Kinetics of a measured lift: the model driven by the measured angles, and its comparison.

Inverse dynamics: the measured segment angles become liftsim joint angles, are
smoothed by a zero-phase Gaussian low-pass filter (``cutoff_hz``, where its
gain is 1/sqrt(2); marker angles at 100 Hz are too noisy to differentiate
twice unfiltered) and differentiated by central differences; the subject's
Winter-scaled model with the load at the grip then gives the joint moments,
the L5/S1 moment and compression and the centre of pressure at every sample
(:func:`liftsim.analysis.derived.derived`, the same as for a prediction).

The result is the model's kinetics of the measured motion, not the person's:
the segment lengths and masses are Winter's, the grip is the model's, and the
box is assumed held from the first sample to the last.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from liftsim._validation import check_range
from liftsim.analysis.derived import derived
from liftsim.analysis.measured import MeasuredLift
from liftsim.body.dynamics import dynamics_for
from liftsim.body.model import JOINT_NAMES, model_for
from liftsim.errors import InputError
from liftsim.subject import Subject
from liftsim.task import Task

#: Default low-pass cut-off [Hz], a common choice for the kinematics of lifting.
CUTOFF_HZ = 6.0


def smooth(values: np.ndarray, dt: float, cutoff_hz: float) -> np.ndarray:
    """Zero-phase Gaussian low-pass of each column, odd-mirrored at both ends.

    Args:
        values: (n, k) samples at a constant step
        dt: the sample step [s]
        cutoff_hz: frequency of gain 1/sqrt(2) [Hz]
    """
    # Gain exp(-(2 pi f sigma)^2 / 2) equals 1/sqrt(2) at f = sqrt(ln 2) / (2 pi sigma).
    sigma = math.sqrt(math.log(2.0)) / (2 * math.pi * cutoff_hz) / dt  # [samples]
    half = max(1, int(math.ceil(4 * sigma)))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    kernel /= kernel.sum()
    n = values.shape[0]
    if n <= half:
        raise InputError("measured.time", n, f"more than {half} samples for this cut-off")
    # An odd mirror about each end keeps the end value and slope (no pull towards zero).
    head = 2 * values[0] - values[half:0:-1]
    tail = 2 * values[-1] - values[-2:-half - 2:-1]
    padded = np.vstack([head, values, tail])
    return np.column_stack([np.convolve(col, kernel, mode="valid") for col in padded.T])


def inverse_dynamics(measured: MeasuredLift, subject: Subject, task: Task,
                     cutoff_hz: float = CUTOFF_HZ) -> dict[str, np.ndarray]:
    """The model's kinetics of a measured motion.

    Args:
        measured: the lift, sampled at a constant step
        subject: who lifts (the model's size and mass)
        task: the load [kg] is taken from it
        cutoff_hz: low-pass cut-off of the joint angles [Hz], in (0, 50]

    Returns:
        :func:`~liftsim.analysis.derived.derived`'s arrays at the measured
        instants (``moments`` [N m], ``l5s1_compression`` [N], ``cop_x`` [m], ...)
        plus ``time`` [s].

    Raises:
        InputError: uneven sample steps, too few samples, or a bad cut-off.
    """
    check_range("cutoff_hz", cutoff_hz, 0.0, 50.0, "Hz", low_open=True)
    time = measured.time
    steps = np.diff(time)
    dt = float(np.mean(steps))
    if np.max(np.abs(steps - dt)) > 1e-6 + 1e-3 * dt:
        raise InputError("measured.time", float(np.max(steps)), f"a constant step (mean {dt:g} s)")
    if cutoff_hz >= 0.5 / dt:
        raise InputError("cutoff_hz", cutoff_hz, f"below the Nyquist frequency {0.5 / dt:g} Hz")
    q = smooth(np.unwrap(measured.joint_angles_rad, axis=0), dt, cutoff_hz)
    qd = np.gradient(q, dt, axis=0)
    qdd = np.gradient(qd, dt, axis=0)
    dynamics = dynamics_for(model_for(subject, task))
    out = derived(dynamics, task, q, qd, qdd)
    out["time"] = np.asarray(time - time[0])
    return out


def _pearson(a: np.ndarray, b: np.ndarray) -> float:
    if a.std() == 0 or b.std() == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


@dataclass(frozen=True)
class KineticComparison:
    """Predicted against inverse-dynamics kinetics, over normalised time.

    Attributes:
        rmse_nm: RMSE of each joint moment [N m]
        rmse_pct: that RMSE as a percentage of the inverse-dynamics peak |moment| [%]
        correlation: Pearson r of each joint moment [-]
        peak_predicted_nm, peak_measured_nm: peak |moment| per joint [N m]
        l5s1_compression_peak_n: (predicted, inverse dynamics) peak compression [N]
        l5s1_moment_peak_nm: (predicted, inverse dynamics) peak |L5/S1 moment| [N m]
    """

    rmse_nm: dict[str, float]
    rmse_pct: dict[str, float]
    correlation: dict[str, float]
    peak_predicted_nm: dict[str, float]
    peak_measured_nm: dict[str, float]
    l5s1_compression_peak_n: tuple[float, float]
    l5s1_moment_peak_nm: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {"rmse_nm": self.rmse_nm, "rmse_pct_of_peak": self.rmse_pct,
                "r": self.correlation, "peak_predicted_nm": self.peak_predicted_nm,
                "peak_inverse_dynamics_nm": self.peak_measured_nm,
                "l5s1_compression_peak_n": list(self.l5s1_compression_peak_n),
                "l5s1_moment_peak_nm": list(self.l5s1_moment_peak_nm)}


def compare_kinetics(solution: Any, measured_kinetics: dict[str, np.ndarray],
                     samples: int = 101) -> KineticComparison:
    """Compare a prediction's moments and L5/S1 load with inverse dynamics.

    Both are sampled at ``samples`` instants of normalised time: the prediction
    exactly from its polynomials, the inverse dynamics by linear interpolation.

    Args:
        solution: a :class:`~liftsim.solution.Solution`
        measured_kinetics: :func:`inverse_dynamics` output
        samples: number of instants, >= 3
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 3:
        raise InputError("samples", samples, "an integer >= 3")
    phase = np.linspace(0.0, 1.0, samples)
    pred = solution.sample(solution.time[0] + phase * (solution.time[-1] - solution.time[0]))
    t = measured_kinetics["time"]
    meas_phase = (t - t[0]) / (t[-1] - t[0])

    def at(values: np.ndarray) -> np.ndarray:
        values = np.asarray(values)
        if values.ndim == 1:
            return np.interp(phase, meas_phase, values)
        return np.column_stack([np.interp(phase, meas_phase, c) for c in values.T])

    m_pred, m_meas = np.asarray(pred["moments"]), at(measured_kinetics["moments"])
    rmse, pct, r, peak_p, peak_m = {}, {}, {}, {}, {}
    for j, joint in enumerate(JOINT_NAMES):
        err = float(np.sqrt(np.mean((m_pred[:, j] - m_meas[:, j]) ** 2)))
        peak = float(np.max(np.abs(m_meas[:, j])))
        rmse[joint], pct[joint] = err, 100.0 * err / peak if peak > 0 else float("nan")
        r[joint] = _pearson(m_pred[:, j], m_meas[:, j])
        peak_p[joint], peak_m[joint] = float(np.max(np.abs(m_pred[:, j]))), peak
    comp = (float(np.max(pred["l5s1_compression"])),
            float(np.max(measured_kinetics["l5s1_compression"])))
    moment = (float(np.max(np.abs(pred["l5s1_moment"]))),
              float(np.max(np.abs(measured_kinetics["l5s1_moment"]))))
    return KineticComparison(rmse, pct, r, peak_p, peak_m, comp, moment)
