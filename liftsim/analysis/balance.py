"""Balance: the centre of pressure under the feet, numerically and as CasADi expressions.

The feet are the model's fixed base and stay at rest, so the floor's reaction on
them balances the ankle joint wrench (what the feet transmit through the ankle to
the rest of the body, the load included) plus the feet's own weight:

    F_ground = f_ankle + m_feet g z,    N_ground(O) = n_ankle(O) + c_feet x m_feet g z,

with moments about the world origin O (on the floor below the ankle). The centre
of pressure is where the ground reaction's moment about y vanishes at floor level,
x_cop = -N_y(O) / F_z. It is defined while the feet are loaded (F_z > 0); the
numeric version returns NaN otherwise.

The support is the foot's length between the heel and toe frames. For an OCP,
:func:`stability_constraint_expr` states heel + margin <= x_cop <= toe - margin
multiplied through by F_z, so it has no division.
"""

from __future__ import annotations

from typing import TypeVar

import casadi as ca
import numpy as np

from liftsim.analysis.lowback import world_wrenches
from liftsim.body.dynamics import Dynamics
from liftsim.body.model import GRAVITY

Sym = TypeVar("Sym", ca.SX, ca.MX)


def _feet(dynamics: Dynamics) -> tuple[float, np.ndarray]:
    """Mass [kg] and world centre of mass [m] of the fixed base (both feet)."""
    inertia = dynamics.model.inertias[0]
    return float(inertia.mass), np.array(inertia.lever, dtype=float)


def support(dynamics: Dynamics) -> tuple[float, float]:
    """Heel and toe x of the feet [m], from the model's ``heel`` and ``toe`` frames.

    The OCP's balance rule reads the same numbers (:attr:`Dynamics.feet`); a frame
    that is not on the fixed base raises :class:`~liftsim.errors.ModelError`.
    """
    feet = dynamics.feet()  # no inputs: CasADi returns the outputs by name
    return float(feet["heel_x"]), float(feet["toe_x"])


def ground_reaction(dynamics: Dynamics, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                    load: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ground reaction on the feet along a motion, world frame.

    Args:
        dynamics: the model's dynamics
        q: joint angles [rad], shape (n, nq) or (nq,)
        qd: joint velocities [rad/s], same shape
        qdd: joint accelerations [rad/s^2], same shape
        load: payload mass at the grip [kg], a number or one per instant

    Returns:
        Force (n, 3) [N] and moment about the world origin (n, 3) [N m].
    """
    force, moment, pos = world_wrenches(dynamics, q, qd, qdd, load)
    f_ankle, n_ankle, p_ankle = force[:, 0], moment[:, 0], pos[:, 0]
    mass, com = _feet(dynamics)
    weight = np.array([0.0, 0.0, mass * GRAVITY])
    f = f_ankle + weight
    n = n_ankle + np.cross(p_ankle, f_ankle) + np.cross(com, weight)
    return f, n


def centre_of_pressure(dynamics: Dynamics, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                       load: float | np.ndarray) -> np.ndarray:
    """Centre of pressure x under the feet along a motion [m], NaN where F_z <= 0.

    Args:
        dynamics: the model's dynamics
        q: joint angles [rad], shape (n, nq) or (nq,)
        qd: joint velocities [rad/s], same shape
        qdd: joint accelerations [rad/s^2], same shape
        load: payload mass at the grip [kg]

    Returns:
        x_cop, shape (n,) [m], in the world frame (origin below the ankle).
    """
    f, n = ground_reaction(dynamics, q, qd, qdd, load)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(f[:, 2] > 0.0, -n[:, 1] / f[:, 2], np.nan)


def stability_margin(cop_x: np.ndarray, support_x: tuple[float, float]) -> np.ndarray:
    """Distance of the centre of pressure to the nearer edge of the support [m].

    Args:
        cop_x: centre of pressure x [m]
        support_x: (heel x, toe x) [m], e.g. from :func:`support`

    Returns:
        The margin, positive inside the support and negative outside (NaN stays NaN).
    """
    heel, toe = support_x
    cop_x = np.asarray(cop_x, dtype=float)
    return np.minimum(cop_x - heel, toe - cop_x)


# -- CasADi expressions for the OCP ---------------------------------------------------
def ground_reaction_expr(dynamics: Dynamics, q: Sym, qd: Sym, qdd: Sym,
                         load: Sym | float) -> tuple[Sym, Sym, Sym]:
    """Ground reaction (F_x, F_z, N_y about the origin) as CasADi expressions.

    Args:
        dynamics: the model's dynamics
        q: joint angles, an nq-vector (SX or MX) [rad]
        qd: joint velocities [rad/s]
        qdd: joint accelerations [rad/s^2]
        load: payload mass [kg], symbolic or a number

    Returns:
        F_x [N], F_z [N] and the moment about y at the world origin N_y [N m].
    """
    wrench = dynamics.joint_wrenches(q, qd, qdd, load, ca.DM.zeros(3))
    rot, pos = dynamics.joint_placements(q)
    r_ankle, p_ankle = rot[:, 0:3], pos[:, 0]
    f = ca.mtimes(r_ankle, wrench[0:3, 0])
    n = ca.mtimes(r_ankle, wrench[3:6, 0])
    mass, com = _feet(dynamics)
    weight = mass * GRAVITY
    f_z = f[2] + weight
    # Sagittal moments: (p x f)_y = p_z f_x - p_x f_z; the feet's weight w = m g z adds
    # (c x w)_y = -c_x m g.
    n_y = n[1] + p_ankle[2] * f[0] - p_ankle[0] * f[2] - com[0] * weight
    return f[0], f_z, n_y


def centre_of_pressure_expr(dynamics: Dynamics, q: Sym, qd: Sym, qdd: Sym,
                            load: Sym | float) -> Sym:
    """Centre of pressure x [m] as a CasADi expression (valid while F_z > 0).

    Args:
        dynamics: the model's dynamics
        q: joint angles, an nq-vector (SX or MX) [rad]
        qd: joint velocities [rad/s]
        qdd: joint accelerations [rad/s^2]
        load: payload mass [kg]
    """
    _, f_z, n_y = ground_reaction_expr(dynamics, q, qd, qdd, load)
    return -n_y / f_z


def stability_constraint_expr(dynamics: Dynamics, q: Sym, qd: Sym, qdd: Sym,
                              load: Sym | float, margin: float = 0.0) -> Sym:
    """Balance constraint, >= 0 when heel + margin <= x_cop <= toe - margin.

    Multiplied through by F_z (so it holds only with the feet loaded, F_z > 0,
    which the caller may add as its own constraint) to avoid a division.

    Args:
        dynamics: the model's dynamics
        q: joint angles, an nq-vector (SX or MX) [rad]
        qd: joint velocities [rad/s]
        qdd: joint accelerations [rad/s^2]
        load: payload mass [kg]
        margin: distance kept from heel and toe [m]

    Returns:
        A 2-vector [(x_cop - heel - margin) F_z, (toe - margin - x_cop) F_z] [N m];
        constrain it to [0, inf).
    """
    heel, toe = support(dynamics)
    _, f_z, n_y = ground_reaction_expr(dynamics, q, qd, qdd, load)
    # x_cop F_z = -N_y
    return ca.vertcat(-n_y - (heel + margin) * f_z, (toe - margin) * f_z + n_y)
