"""liftsim's CasADi dynamics against numeric Pinocchio, finite differences and statics."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from helpers import N_STATES, G, random_q, random_state

from liftsim.body.dynamics import Dynamics, dynamics_for, joint_axis
from liftsim.body.model import JOINT_NAMES, POINT_NAMES, example_robot_data_share
from liftsim.errors import ModelError

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
ATOL = 1e-10
ATOL_JAC = 1e-9


# -- Pinocchio references ----------------------------------------------------------------
def with_payload(model, frame: str, m_load: float):
    """A copy of ``model`` with a point mass ``m_load`` at ``frame`` added to its body."""
    loaded = pin.Model(model)
    f = model.frames[model.getFrameId(frame)]
    point = pin.Inertia(m_load, np.array(f.placement.translation), np.zeros((3, 3)))
    loaded.inertias[f.parentJoint] = loaded.inertias[f.parentJoint] + point
    return loaded


def grip_fext(model, data, frame: str, q, f_world):
    """A world-frame force at ``frame`` as Pinocchio's fext (local joint frames)."""
    pin.forwardKinematics(model, data, q)
    f = model.frames[model.getFrameId(frame)]
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    local = data.oMi[f.parentJoint].rotation.T @ f_world
    fext[f.parentJoint] = pin.Force(local, np.cross(f.placement.translation, local))
    return fext


def pin_reference(model, frame, q, v, a, m_load, f_world):
    """(tau, joint wrenches 6 x n) from pin.rnea on the loaded model with fext."""
    loaded = with_payload(model, frame, m_load)
    data = loaded.createData()
    fext = grip_fext(loaded, data, frame, q, f_world)
    tau = pin.rnea(loaded, data, q, v, a, fext).copy()
    wrenches = np.column_stack([data.f[i].vector for i in range(1, loaded.njoints)])
    return tau, wrenches


def pin_points(model, names, q, v, a):
    data = model.createData()
    pin.forwardKinematics(model, data, q, v, a)
    pin.updateFramePlacements(model, data)
    p, pd, pdd = [], [], []
    for name in names:
        fid = model.getFrameId(name)
        p.append(data.oMf[fid].translation.copy())
        pd.append(pin.getFrameVelocity(model, data, fid, LWA).linear)
        pdd.append(pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear)
    return np.column_stack(p), np.column_stack(pd), np.column_stack(pdd)


def pin_com(model, frame, q, m_load):
    """(body COM incl. the base inertia, COM with the load) from pin.centerOfMass."""
    data = model.createData()
    c_moving = pin.centerOfMass(model, data, q)
    m_moving = data.mass[0]
    base = model.inertias[0]
    m_body = m_moving + base.mass
    c_body = (m_moving * c_moving + base.mass * base.lever) / m_body
    pin.framesForwardKinematics(model, data, q)
    grip = data.oMf[model.getFrameId(frame)].translation
    return c_body, (m_body * c_body + m_load * grip) / (m_body + m_load)


def ev(function, *args):
    """Evaluate a CasADi function numerically; every output as a numpy array."""
    out = function(*args)
    if isinstance(out, tuple | list):
        return [np.array(o) for o in out]
    return np.array(out)


def random_load(rng):
    return float(rng.uniform(0.0, 30.0)), rng.normal(0.0, 60.0, size=3)


# -- the human model ---------------------------------------------------------------------
def test_axes_and_grip(human, dyn):
    assert dyn.grip_frame == "grip"
    assert dyn.point_frames == POINT_NAMES
    assert dyn.grip_joint == human.model.getJointId("elbow")
    expected = {"ankle": [0, 1, 0], "knee": [0, -1, 0], "hip": [0, 1, 0],
                "shoulder": [0, -1, 0], "elbow": [0, -1, 0]}
    for k, name in enumerate(JOINT_NAMES):
        np.testing.assert_allclose(dyn.axes[k + 1], expected[name], atol=0)
    assert dynamics_for(human) is dyn


@pytest.mark.parametrize("loaded", [False, True], ids=["no_load", "load_and_force"])
def test_rnea_and_wrenches_match_pinocchio(human, dyn, loaded):
    rng = np.random.default_rng(100 + loaded)
    worst = 0.0
    for _ in range(N_STATES):
        q, v, a = random_state(human, rng)
        m_load, f_grip = random_load(rng) if loaded else (0.0, np.zeros(3))
        tau_ref, w_ref = pin_reference(human.model, "grip", q, v, a, m_load, f_grip)
        tau = ev(dyn.rnea, q, v, a, m_load, f_grip).ravel()
        wrenches = ev(dyn.joint_wrenches, q, v, a, m_load, f_grip)
        np.testing.assert_allclose(tau, tau_ref, rtol=0, atol=ATOL)
        np.testing.assert_allclose(wrenches, w_ref, rtol=0, atol=ATOL)
        # The joint torque is the wrench's moment about the joint axis.
        axes = np.column_stack(dyn.axes[1:])
        np.testing.assert_allclose(np.sum(axes * wrenches[3:], axis=0), tau, atol=ATOL)
        worst = max(worst, np.abs(tau - tau_ref).max())
    assert worst < ATOL


def test_payload_and_force_enter_as_in_physics(human, dyn):
    """Independently of fext: tau(m, f) = tau(0, 0) + J^T m (a_grip - g) - J^T f."""
    model = human.model
    data = model.createData()
    rng = np.random.default_rng(7)
    fid = human.frame_id("grip")
    for _ in range(20):
        q, v, a = random_state(human, rng)
        m_load, f_grip = random_load(rng)
        pin.forwardKinematics(model, data, q, v, a)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jac = pin.getFrameJacobian(model, data, fid, LWA)[:3]
        acc = pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear
        expected = (pin.rnea(model, model.createData(), q, v, a)
                    + jac.T @ (m_load * (acc + [0, 0, G])) - jac.T @ f_grip)
        tau = ev(dyn.rnea, q, v, a, m_load, f_grip).ravel()
        np.testing.assert_allclose(tau, expected, rtol=0, atol=ATOL)


def test_points_match_pinocchio(human, dyn):
    rng = np.random.default_rng(3)
    for _ in range(N_STATES):
        q, v, a = random_state(human, rng)
        p, pd, pdd = ev(dyn.points, q, v, a)
        p_ref, pd_ref, pdd_ref = pin_points(human.model, POINT_NAMES, q, v, a)
        np.testing.assert_allclose(p, p_ref, rtol=0, atol=ATOL)
        np.testing.assert_allclose(pd, pd_ref, rtol=0, atol=ATOL)
        np.testing.assert_allclose(pdd, pdd_ref, rtol=0, atol=ATOL)


def test_grip_acceleration_matches_pinocchio(human, dyn):
    """The payload's acceleration (the box-path term's) is Pinocchio's classical one."""
    rng = np.random.default_rng(11)
    for _ in range(N_STATES):
        q, v, a = random_state(human, rng)
        _, _, pdd_ref = pin_points(human.model, ("grip",), q, v, a)
        np.testing.assert_allclose(ev(dyn.grip_acceleration, q, v, a), pdd_ref,
                                   rtol=0, atol=ATOL)


def test_joint_placements_match_pinocchio(human, dyn):
    model = human.model
    data = model.createData()
    rng = np.random.default_rng(4)
    for q in random_q(human, rng, 30):
        rot, pos = ev(dyn.joint_placements, q)
        pin.forwardKinematics(model, data, q)
        for k in range(model.nq):
            np.testing.assert_allclose(rot[:, 3 * k:3 * k + 3], data.oMi[k + 1].rotation,
                                       atol=ATOL)
            np.testing.assert_allclose(pos[:, k], data.oMi[k + 1].translation, atol=ATOL)


def test_com_matches_pinocchio(human, dyn):
    rng = np.random.default_rng(5)
    for _ in range(N_STATES):
        q = random_q(human, rng)
        m_load = float(rng.uniform(0, 30))
        c_body, c_total = ev(dyn.com, q, m_load)
        ref_body, ref_total = pin_com(human.model, "grip", q, m_load)
        np.testing.assert_allclose(c_body.ravel(), ref_body, rtol=0, atol=ATOL)
        np.testing.assert_allclose(c_total.ravel(), ref_total, rtol=0, atol=ATOL)
        assert c_body[1] == pytest.approx(0.0, abs=1e-14)


def test_rnea_jacobians_match_pinocchio_derivatives(human, dyn):
    n = dyn.nq
    q, v, a = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
    m, f = ca.SX.sym("m"), ca.SX.sym("f", 3)
    tau = dyn.rnea(q, v, a, m, f)
    jac = ca.Function("rnea_jac", [q, v, a, m, f],
                      [ca.jacobian(tau, q), ca.jacobian(tau, v), ca.jacobian(tau, a)])
    # Function.jacobian() gives the same blocks (and d/dm, d/df) as the symbolic route.
    fjac = dyn.rnea.jacobian()
    rng = np.random.default_rng(6)
    for _ in range(N_STATES):
        qn, vn, an = random_state(human, rng)
        m_load = float(rng.uniform(0, 30))
        loaded = with_payload(human.model, "grip", m_load)
        data = loaded.createData()  # the derivatives are views into data: keep it alive
        dq, dv, da = (np.array(d) for d in pin.computeRNEADerivatives(loaded, data, qn, vn, an))
        mass = np.triu(da) + np.triu(da, 1).T
        jq, jv, ja = ev(jac, qn, vn, an, m_load, np.zeros(3))
        np.testing.assert_allclose(jq, dq, rtol=0, atol=ATOL_JAC)
        np.testing.assert_allclose(jv, dv, rtol=0, atol=ATOL_JAC)
        np.testing.assert_allclose(ja, mass, rtol=0, atol=ATOL_JAC)
        out = fjac(q=qn, v=vn, a=an, m_load=m_load, f_grip=np.zeros(3),
                   out_tau=np.zeros(n))
        np.testing.assert_allclose(np.array(out["jac_tau_q"]), dq, rtol=0, atol=ATOL_JAC)
        np.testing.assert_allclose(np.array(out["jac_tau_a"]), mass, rtol=0, atol=ATOL_JAC)


def test_rnea_jacobians_with_world_force_by_central_differences(human, dyn):
    """With f_grip fixed in the world frame, d tau / d q includes the force's lever change."""
    n = dyn.nq
    q, v, a = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
    m, f = ca.SX.sym("m"), ca.SX.sym("f", 3)
    tau = dyn.rnea(q, v, a, m, f)
    jac = ca.Function("rnea_jac", [q, v, a, m, f],
                      [ca.jacobian(tau, q), ca.jacobian(tau, v), ca.jacobian(tau, f)])
    rng = np.random.default_rng(8)
    h = 1e-6
    for _ in range(10):
        qn, vn, an = random_state(human, rng)
        m_load, f_grip = random_load(rng)
        jq, jv, jf = ev(jac, qn, vn, an, m_load, f_grip)

        def rnea(qq, vv, ff, m_load=m_load, vn=vn, an=an, qn=qn, f_grip=f_grip):
            return ev(dyn.rnea, qq, vv, an, m_load, ff).ravel()

        eye = np.eye(n)
        fd_q = np.column_stack([(rnea(qn + h * e, vn, f_grip) - rnea(qn - h * e, vn, f_grip))
                                / (2 * h) for e in eye])
        fd_v = np.column_stack([(rnea(qn, vn + h * e, f_grip) - rnea(qn, vn - h * e, f_grip))
                                / (2 * h) for e in eye])
        scale = 1.0 + np.abs(jq).max()
        np.testing.assert_allclose(fd_q, jq, rtol=0, atol=1e-6 * scale)
        np.testing.assert_allclose(fd_v, jv, rtol=0, atol=1e-6 * scale)
        # d tau / d f_grip = -J_grip^T (linear part, world-aligned).
        model = human.model
        data = model.createData()
        pin.computeJointJacobians(model, data, qn)
        pin.updateFramePlacements(model, data)
        jgrip = pin.getFrameJacobian(model, data, human.frame_id("grip"), LWA)[:3]
        np.testing.assert_allclose(jf, -jgrip.T, rtol=0, atol=ATOL_JAC)


def test_point_kinematics_by_central_differences(human, dyn):
    rng = np.random.default_rng(9)
    h1, h2 = 1e-6, 1e-4
    for _ in range(20):
        q, v, a = random_state(human, rng)
        _, pd, pdd = ev(dyn.points, q, v, a)

        def p(qq):
            return ev(dyn.points, qq, np.zeros(5), np.zeros(5))[0]

        # Velocity: p along q(t) = q + v t; acceleration along q(t) = q + v t + a t^2 / 2.
        fd_pd = (p(q + h1 * v) - p(q - h1 * v)) / (2 * h1)
        plus, minus = q + h2 * v + 0.5 * h2**2 * a, q - h2 * v + 0.5 * h2**2 * a
        fd_pdd = (p(plus) - 2 * p(q) + p(minus)) / h2**2
        np.testing.assert_allclose(fd_pd, pd, rtol=0, atol=1e-7 * (1 + np.abs(pd).max()))
        np.testing.assert_allclose(fd_pdd, pdd, rtol=0, atol=1e-4 * (1 + np.abs(pdd).max()))
        # Column by column: d p / d q_k is the k-th column of the point Jacobian.
        for k in range(5):
            e = np.eye(5)[k]
            column = (p(q + h1 * e) - p(q - h1 * e)) / (2 * h1)
            unit = ev(dyn.points, q, e, np.zeros(5))[1]
            np.testing.assert_allclose(column, unit, rtol=0, atol=1e-8)
        # Points on the feet do not move.
        assert np.all(pd[:, :2] == 0) and np.all(pdd[:, :2] == 0)


# -- statics -----------------------------------------------------------------------------
#: Joint axis sign along +y: ankle and hip turn about +y, knee, shoulder, elbow about -y.
AXIS_Y = {"ankle": +1, "knee": -1, "hip": +1, "shoulder": -1, "elbow": -1}


def _static_expectation(human, q, m_load):
    """Gravity moment each joint must hold: -(axis . sum (c - p_j) x (-m g z))."""
    model = human.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    grip = data.oMf[human.frame_id("grip")].translation
    expected = np.zeros(5)
    for k, name in enumerate(JOINT_NAMES):
        j = k + 1
        joint_x = data.oMi[j].translation[0]
        masses = [model.inertias[i].mass for i in range(j, model.njoints)] + [m_load]
        xs = [data.oMi[i].act(model.inertias[i].lever)[0] for i in range(j, model.njoints)]
        xs.append(grip[0])
        m_above = sum(masses)
        x_com = np.dot(masses, xs) / m_above
        # About +y, the weight m g at a lever d in front of the joint turns the body forward
        # (positive about +y) by m g d; the joint holds it with -m g d about +y.
        expected[k] = -AXIS_Y[name] * m_above * G * (x_com - joint_x)
    return expected


@pytest.mark.parametrize("m_load", [0.0, 15.0])
def test_standing_still_moments_are_weight_times_lever(human, dyn, m_load):
    rng = np.random.default_rng(10)
    postures = [np.zeros(5), np.array([0.2, 0, 0, 0, 0]), np.array([0, 0, 0, np.pi / 2, 0]),
                np.array([-0.1, 1.2, 1.4, 1.0, 0.8])] + list(random_q(human, rng, 10))
    zero = np.zeros(5)
    for q in postures:
        tau = ev(dyn.rnea, q, zero, zero, m_load, np.zeros(3)).ravel()
        np.testing.assert_allclose(tau, _static_expectation(human, q, m_load), rtol=0,
                                   atol=1e-9)
        # The ankle carries everything above the feet.
        m_above = human.mass - human.model.inertias[0].mass + m_load
        c_body, c_total = ev(dyn.com, q, m_load)
        model = human.model
        base = model.inertias[0]
        c_above_x = ((human.mass + m_load) * c_total[0, 0] - base.mass * base.lever[0]) / m_above
        assert tau[0] == pytest.approx(-m_above * G * c_above_x, abs=1e-9)


def test_static_signs_are_physical(reference_human):
    dyn = dynamics_for(reference_human)
    zero = np.zeros(5)
    # Upright, arms hanging: every segment COM is on the vertical, no moment is needed.
    np.testing.assert_allclose(ev(dyn.rnea, zero, zero, zero, 10.0, np.zeros(3)).ravel(),
                               np.zeros(5), atol=1e-12)
    # Leaning forward at the ankle: the calf (plantarflexors) must pull, a negative moment.
    lean = np.array([0.15, 0, 0, 0, 0])
    tau = ev(dyn.rnea, lean, zero, zero, 0.0, np.zeros(3)).ravel()
    assert tau[0] < -50.0
    m_above = reference_human.mass - reference_human.model.inertias[0].mass
    # By hand from Winter's table: the COM above the feet is (0.58285 - 0.029 * 0.0195) / 0.971
    # - 0.039 = 0.56067 H = 1.00921 m above the ankle; it swings forward by that times sin(0.15).
    assert tau[0] == pytest.approx(-m_above * G * 1.00921 * np.sin(0.15), rel=1e-4)
    # Arms held forward with a load: a shoulder-flexion moment holds them up.
    reach = np.array([0, 0, 0, np.pi / 2, 0])
    tau = ev(dyn.rnea, reach, zero, zero, 10.0, np.zeros(3)).ravel()
    assert tau[3] > 0
    # A hand lift of exactly the load's weight relieves the body entirely of the load.
    tau_lift = ev(dyn.rnea, reach, zero, zero, 10.0, np.array([0, 0, 10.0 * G])).ravel()
    tau_none = ev(dyn.rnea, reach, zero, zero, 0.0, np.zeros(3)).ravel()
    np.testing.assert_allclose(tau_lift, tau_none, atol=1e-10)


# -- a generic robot with non-planar axes ------------------------------------------------
@pytest.fixture(scope="module")
def ur5():
    path = example_robot_data_share() / "robots/ur_description/urdf/ur5_robot.urdf"
    model = pin.buildModelFromUrdf(str(path))
    assert model.nq == model.nv == model.njoints - 1 == 6
    for joint in model.joints[1:]:
        assert joint.nq == 1 and joint.nv == 1
        assert np.linalg.norm(joint_axis(joint)) == pytest.approx(1.0)
    return model


def _check_generic(model, grip, points, seed, lower, upper):
    dyn = Dynamics(model, grip, points)
    rng = np.random.default_rng(seed)
    n = model.nq
    for _ in range(N_STATES):
        q = rng.uniform(lower, upper)
        v, a = rng.normal(0, 2, n), rng.normal(0, 10, n)
        m_load, f_grip = float(rng.uniform(0, 5)), rng.normal(0, 20, 3)
        tau_ref, w_ref = pin_reference(model, grip, q, v, a, m_load, f_grip)
        np.testing.assert_allclose(ev(dyn.rnea, q, v, a, m_load, f_grip).ravel(), tau_ref,
                                   rtol=0, atol=ATOL)
        np.testing.assert_allclose(ev(dyn.joint_wrenches, q, v, a, m_load, f_grip), w_ref,
                                   rtol=0, atol=ATOL)
        for got, ref in zip(ev(dyn.points, q, v, a), pin_points(model, points, q, v, a),
                            strict=True):
            np.testing.assert_allclose(got, ref, rtol=0, atol=ATOL)
        c_body, c_total = ev(dyn.com, q, m_load)
        ref_body, ref_total = pin_com(model, grip, q, m_load)
        np.testing.assert_allclose(c_body.ravel(), ref_body, rtol=0, atol=ATOL)
        np.testing.assert_allclose(c_total.ravel(), ref_total, rtol=0, atol=ATOL)
    return dyn


def test_generic_dynamics_on_ur5(ur5):
    axes = {tuple(np.round(joint_axis(j), 12)) for j in ur5.joints[1:]}
    assert len(axes) >= 2  # the arm turns about more than one axis direction
    dyn = _check_generic(ur5, "tool0", ("tool0", "ee_link", "forearm_link", "base_link"), 20,
                         ur5.lowerPositionLimit, ur5.upperPositionLimit)
    assert dyn.grip_joint == 6


def _unaligned_tree():
    """A branched tree of revolute joints with random (unaligned) axes and placements."""
    rng = np.random.default_rng(30)
    model = pin.Model()
    joints = [
        (0, pin.JointModelRevoluteUnaligned(*(rng.normal(size=3)))),
        (1, pin.JointModelRX()),
        (2, pin.JointModelRevoluteUnaligned(*(rng.normal(size=3)))),
        (1, pin.JointModelRY()),  # a second branch off joint 1
        (4, pin.JointModelRevoluteUnaligned(*(rng.normal(size=3)))),
        (5, pin.JointModelRZ()),
    ]
    pin.seed(31)
    for k, (parent, joint) in enumerate(joints, start=1):
        jid = model.addJoint(parent, joint, pin.SE3.Random(), f"j{k}")
        model.appendBodyToJoint(jid, pin.Inertia.Random(), pin.SE3.Identity())
        model.addFrame(pin.Frame(f"tip{k}", jid, pin.SE3.Random(), pin.FrameType.OP_FRAME))
    model.inertias[0] = pin.Inertia.Random()
    model.addFrame(pin.Frame("ground", 0, pin.SE3.Random(), pin.FrameType.OP_FRAME))
    return model


def test_generic_dynamics_on_unaligned_branched_tree():
    model = _unaligned_tree()
    assert any(j.shortname() == "JointModelRevoluteUnaligned" for j in model.joints)
    points = ("tip6", "tip3", "tip2", "ground")
    _check_generic(model, "tip6", points, 21, -np.pi * np.ones(6), np.pi * np.ones(6))
    _check_generic(model, "tip3", points, 22, -np.pi * np.ones(6), np.pi * np.ones(6))


def test_non_revolute_models_are_refused():
    model = pin.Model()
    model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "slider")
    with pytest.raises(ModelError, match="not revolute"):
        joint_axis(model.joints[1])
    model = pin.Model()
    model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "wheel")
    model.addFrame(pin.Frame("rim", 1, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    with pytest.raises(ModelError):
        Dynamics(model, "rim", ("rim",))


def test_parametric_twin_equals_each_subjects_own_functions():
    """One parametric function serves every subject of the template, to the last bit."""
    from liftsim.body.model import load_model

    rng = np.random.default_rng(21)
    bodies = [dynamics_for(load_model(h, m)) for h, m in ((1.8, 96.8), (1.52, 47.0))]
    twin = bodies[0].parametric
    assert bodies[1].parametric.numbers.template == twin.numbers.template
    for dyn in bodies:
        body = dyn.numbers.values
        for _ in range(5):
            q, v, a = rng.uniform(-1.5, 1.5, (3, 5))
            load, force = rng.uniform(0, 20), rng.normal(size=3)
            np.testing.assert_allclose(twin.rnea(q, v, a, load, force, body),
                                       dyn.rnea(q, v, a, load, force), rtol=1e-13, atol=1e-12)
            for x, y in zip(twin.points(q, v, a, body), dyn.points(q, v, a), strict=True):
                np.testing.assert_allclose(x, y, rtol=1e-13, atol=1e-13)
            for x, y in zip(twin.com(q, load, body), dyn.com(q, load), strict=True):
                np.testing.assert_allclose(x, y, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose([float(x) for x in twin.feet.call([body])],
                                   [float(x) for x in dyn.feet.call([])])


def test_a_farther_grip_adds_the_load_times_its_lever_at_every_joint():
    from liftsim.body.model import POINT_INDEX, load_model

    near, far = (dynamics_for(load_model(1.75, 70.0, grip_along_hand=g)) for g in (0.5, 1.0))
    rng = np.random.default_rng(11)
    zero, m_load = np.zeros(5), 12.0
    for _ in range(5):
        q = rng.uniform([-0.3, 0.1, 0.2, -0.5, 0.1], [0.2, 1.5, 1.5, 1.5, 1.8])
        # at rest only gravity acts: the load's moment about every joint grows by
        # m g times the grip's horizontal shift, the bodies' moments are the same
        shift = (np.array(far.points(q, zero, zero)[0])[0, POINT_INDEX["grip"]]
                 - np.array(near.points(q, zero, zero)[0])[0, POINT_INDEX["grip"]])
        change = (np.array(far.rnea(q, zero, zero, m_load, np.zeros(3))).ravel()
                  - np.array(near.rnea(q, zero, zero, m_load, np.zeros(3))).ravel())
        np.testing.assert_allclose(np.abs(change), m_load * G * abs(shift), atol=1e-9)
        no_load = (np.array(far.rnea(q, zero, zero, 0.0, np.zeros(3)))
                   - np.array(near.rnea(q, zero, zero, 0.0, np.zeros(3))))
        np.testing.assert_allclose(no_load, 0.0, atol=1e-12)
