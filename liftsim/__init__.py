"""liftsim: predict how a person lifts a box.

A sagittal 5-link body scaled by Winter's segment table, Pinocchio dynamics in
CasADi form, and the paper's optimal-control problem: minimise the integral of
the squared moment-to-strength ratios under kinematic, kinetic, layout and
centre-of-gravity constraints.

Data flows one way: subject + task -> model (:mod:`liftsim.body`) -> problem
(:mod:`liftsim.ocp`) -> :class:`Solution` -> views (:mod:`liftsim.plots`,
:mod:`liftsim.viewer`), with :mod:`liftsim.analysis` and :mod:`liftsim.sweep`
beside them. The core imports fast; meshcat, matplotlib, pandas and dask load
only when used.
"""

from liftsim._version import __version__ as __version__
from liftsim.analysis.verdict import Measure, Verdict, verdict
from liftsim.body.model import (
    JOINT_NAMES,
    POINT_NAMES,
    HumanModel,
    load_model,
    model_for,
    render_urdf,
)
from liftsim.errors import InfeasibleError, InputError, LiftsimError, ModelError, SolverError
from liftsim.ocp.strategy.solve import solve
from liftsim.options import Constraints, Options
from liftsim.scenario import Scenario, load_scenario, packaged_scenarios
from liftsim.solution import Solution
from liftsim.subject import PerJoint, Subject
from liftsim.task import NioshConditions, Posture, Table, Task

__all__ = [
    "JOINT_NAMES",
    "POINT_NAMES",
    "Constraints",
    "HumanModel",
    "InfeasibleError",
    "InputError",
    "LiftsimError",
    "Measure",
    "ModelError",
    "NioshConditions",
    "Options",
    "PerJoint",
    "Posture",
    "Scenario",
    "Solution",
    "SolverError",
    "Subject",
    "Table",
    "Task",
    "Verdict",
    "load_model",
    "load_scenario",
    "model_for",
    "packaged_scenarios",
    "render_urdf",
    "solve",
    "verdict",
]
