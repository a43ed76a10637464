"""What several test modules share: subjects, seeded random states, scenario paths.

A plain module (not ``conftest``), so that test modules in any folder import it by
one unambiguous name.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from liftsim.body.model import GRAVITY, JOINT_NAMES

#: (height [m], mass [kg]): a small adult, the reference subject, a large adult.
SUBJECTS = [(1.55, 50.0), (1.8, 96.8), (2.0, 120.0)]
SUBJECT_IDS = [f"H{h:g}-M{m:g}" for h, m in SUBJECTS]

#: Number of random states every numeric comparison draws.
N_STATES = 100

G = GRAVITY


def random_q(human, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    """Joint angles drawn uniformly within the URDF limits, shape (nq,) or (n, nq)."""
    lo, hi = human.lower_limits, human.upper_limits
    shape = (len(JOINT_NAMES),) if n is None else (n, len(JOINT_NAMES))
    return rng.uniform(lo, hi, size=shape)


def random_state(human, rng: np.random.Generator):
    """One random (q, v, a): q within limits, v up to half the velocity limits, a ~ 20 rad/s^2."""
    q = random_q(human, rng)
    v = rng.uniform(-0.5, 0.5, size=q.size) * human.velocity_limits
    a = rng.normal(0.0, 20.0, size=q.size)
    return q, v, a


SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
PAPER_TOML = SCENARIOS / "paper_lift.toml"
PAPER_NO_TABLE_TOML = SCENARIOS / "paper_lift_no_table.toml"


def paper_runner():
    """The paper lift's dynamics and a stage runner at its defaults."""
    from liftsim.body.dynamics import dynamics_for
    from liftsim.body.model import model_for
    from liftsim.body.posture import end_postures
    from liftsim.ocp.formulation.parameters import parameter_vector
    from liftsim.ocp.formulation.preflight import parameter_values
    from liftsim.ocp.strategy.stages import StageRunner
    from liftsim.scenario import load_scenario

    sc = load_scenario("paper_lift")
    dynamics = dynamics_for(model_for(sc.subject, sc.task))
    q0, q1 = end_postures(sc.subject, sc.task, dynamics, sc.options.contact_tolerance)
    params = parameter_vector(parameter_values(sc.subject, sc.task, sc.options, dynamics, q0,
                                               q1))
    return dynamics, StageRunner(sc.subject, sc.task, sc.options, q0, q1, params, None)
