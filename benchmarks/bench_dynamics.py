"""Benchmark: model build, CasADi function build, and rnea evaluation against Pinocchio.

Run with ``PYTHONPATH=. python benchmarks/bench_dynamics.py [--reps N]``. Prints one table;
every figure is the median over repetitions (wall clock, ``time.perf_counter``).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import casadi as ca
import numpy as np
import pinocchio as pin

from liftsim.body import model as lm
from liftsim.body.dynamics import Dynamics

SUBJECT = (1.8, 96.8)
NODES = 100


def median_time(fn, reps: int) -> float:
    """Median wall time of ``fn()`` over ``reps`` calls [s]."""
    times = []
    for _ in range(reps):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def fmt(seconds: float) -> str:
    if seconds >= 1e-1:
        return f"{seconds:9.3f} s "
    if seconds >= 1e-4:
        return f"{seconds * 1e3:9.3f} ms"
    return f"{seconds * 1e6:9.3f} us"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--reps", type=int, default=5000, help="repetitions per single call")
    args = parser.parse_args()
    rows: list[tuple[str, float]] = []

    def row(label: str, seconds: float) -> None:
        rows.append((label, seconds))
        print(f"  {label:<52s}{fmt(seconds)}", flush=True)

    print(f"liftsim dynamics benchmark: pinocchio {pin.__version__}, casadi {ca.__version__}, "
          f"numpy {np.__version__}, python {platform.python_version()}, "
          f"{os.cpu_count()} CPUs")
    print(f"subject H = {SUBJECT[0]} m, M = {SUBJECT[1]} kg; medians")

    # -- model build, uncached ---------------------------------------------------------------
    start = time.perf_counter()
    urdf = lm.render_urdf.__wrapped__(*SUBJECT, "mesh")
    cold = time.perf_counter() - start
    render = median_time(lambda: lm.render_urdf.__wrapped__(*SUBJECT, "mesh"), 15)
    parse = median_time(lambda: pin.buildModelFromXML(urdf), 20)

    def load_uncached():
        lm._load_model.cache_clear()
        lm.render_urdf.cache_clear()
        return lm.load_model(*SUBJECT)

    load = median_time(load_uncached, 15)
    row("model: first render in the process (imports xacrodoc)", cold)
    row("model: render xacro -> URDF (uncached)", render)
    row("model: pin.buildModelFromXML", parse)
    row("model: load_model total (caches cleared)", load)
    human = lm.load_model(*SUBJECT)
    model = human.model

    # -- CasADi function build ---------------------------------------------------------------
    names = ("rnea", "joint_wrenches", "points", "com", "joint_placements")
    builds = {name: [] for name in names}
    totals = []
    for _ in range(5):
        start_all = time.perf_counter()
        dyn = Dynamics(model, "grip", lm.POINT_NAMES)
        for name in names:
            start = time.perf_counter()
            getattr(dyn, name)
            builds[name].append(time.perf_counter() - start)
        totals.append(time.perf_counter() - start_all)
    for name in names:
        row(f"build: Dynamics.{name}", statistics.median(builds[name]))
    row("build: Dynamics + all five functions", statistics.median(totals))

    # -- evaluation ----------------------------------------------------------------------------
    rng = np.random.default_rng(0)
    lo, hi = human.lower_limits, human.upper_limits
    q = rng.uniform(lo, hi)
    v = rng.normal(0, 1, 5)
    a = rng.normal(0, 10, 5)
    m_load, f_grip = 10.0, np.array([5.0, 0.0, 20.0])
    rnea = dyn.rnea

    casadi_np = median_time(lambda: rnea(q, v, a, m_load, f_grip), args.reps)
    dm_args = [ca.DM(x) for x in (q, v, a, m_load, f_grip)]
    casadi_dm = median_time(lambda: rnea(*dm_args), args.reps)
    # Function.call with a list skips the keyword/positional dispatch layer.
    casadi_call = median_time(lambda: rnea.call(dm_args), args.reps)

    qs = rng.uniform(lo, hi, size=(NODES, 5)).T
    vs = rng.normal(0, 1, (5, NODES))
    as_ = rng.normal(0, 10, (5, NODES))
    ms = np.full((1, NODES), m_load)
    fs = np.tile(f_grip[:, None], (1, NODES))
    mapped_args = [ca.DM(x) for x in (qs, vs, as_, ms, fs)]
    map_reps = max(50, args.reps // 20)
    mapped = {}
    for label, fn in (
        ("serial", rnea.map(NODES)),
        ("thread x2", rnea.map(NODES, "thread", 2)),
        ("thread x4", rnea.map(NODES, "thread", 4)),
    ):
        mapped[label] = median_time(lambda fn=fn: fn(*mapped_args), map_reps) / NODES
    # Check the mapped and the single evaluations agree before reporting.
    single = np.column_stack([np.array(rnea(*[x[:, k] for x in mapped_args])).ravel()
                              for k in range(NODES)])
    np.testing.assert_allclose(np.array(rnea.map(NODES, "thread", 2)(*mapped_args)), single,
                               atol=1e-12)

    data = model.createData()
    pin_rnea = median_time(lambda: pin.rnea(model, data, q, v, a), args.reps)
    # Pinocchio with the payload as an extra inertia and the grip force as fext, as liftsim.
    loaded = pin.Model(model)
    grip = model.frames[human.frame_id("grip")]
    loaded.inertias[grip.parentJoint] += pin.Inertia(m_load, grip.placement.translation,
                                                     np.zeros((3, 3)))
    ldata = loaded.createData()
    pin.forwardKinematics(loaded, ldata, q)
    fext = [pin.Force.Zero() for _ in range(loaded.njoints)]
    local = ldata.oMi[grip.parentJoint].rotation.T @ f_grip
    fext[grip.parentJoint] = pin.Force(local, np.cross(grip.placement.translation, local))
    pin_fext = median_time(lambda: pin.rnea(loaded, ldata, q, v, a, fext), args.reps)
    np.testing.assert_allclose(np.array(rnea(q, v, a, m_load, f_grip)).ravel(),
                               pin.rnea(loaded, ldata, q, v, a, fext), atol=1e-10)

    row("eval: casadi rnea, numpy inputs, per call", casadi_np)
    row("eval: casadi rnea, DM inputs, per call", casadi_dm)
    row("eval: casadi rnea.call([DM...]), per call", casadi_call)
    for label, seconds in mapped.items():
        row(f"eval: casadi rnea.map({NODES}, {label}), per node", seconds)
    row("eval: pin.rnea(model, data, q, v, a), per call", pin_rnea)
    row("eval: pin.rnea with payload inertia + fext, per call", pin_fext)

    print("ratios casadi / pinocchio (pin.rnea without fext; with fext in brackets):")
    for label, seconds in [("single call, numpy inputs", casadi_np),
                           ("single call, DM inputs", casadi_dm),
                           ("single call, Function.call", casadi_call)] + [
                              (f"map({NODES}, {k}) per node", s) for k, s in mapped.items()]:
        print(f"  {label:<52s}{seconds / pin_rnea:9.1f} x  [{seconds / pin_fext:6.1f} x]")


if __name__ == "__main__":
    main()
