"""The Python package against Pinocchio (an independent implementation of rigid-body
dynamics): Panda fixed to the ground and solo12 on a free flyer, at random states, through the
interpreted path and through compile()."""
import numpy as np
import pytest

import unicycle
from conftest import pinocchio_or_skip, robots_or_skip


def relative(a, b):
    return np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))


def pin_model(pin, urdf, free):
    mimic = "<mimic" in open(urdf).read()
    if free:
        return pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer(), mimic=mimic), mimic
    if mimic:
        return pin.buildModelFromUrdf(str(urdf), mimic=True), mimic
    return pin.buildModelFromUrdf(str(urdf)), mimic


def states(model, free, n, seed):
    rng = np.random.default_rng(seed)
    nv = model.nv
    q = rng.uniform(-np.pi, np.pi, (n, nv + (1 if free else 0)))
    if free:
        quat = rng.normal(size=(n, 4))
        q[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    return q, rng.uniform(-2, 2, (n, nv)), rng.uniform(-5, 5, (n, nv))


@pytest.mark.parametrize(
    "robot, free",
    [("panda_description/urdf/panda.urdf", False), ("solo_description/robots/solo12.urdf", True)],
)
def test_equals_pinocchio(robot, free):
    pin = pinocchio_or_skip()
    urdf = robots_or_skip() / robot
    m = unicycle.load(str(urdf), base="free" if free else "fixed")
    pm, mimic = pin_model(pin, urdf, free)
    data = pm.createData()
    assert pm.nq == m.nq and pm.nv == m.nv, "Pinocchio's layout"
    # The joints in Pinocchio's order, named as the tool spells them.
    first = 2 if free else 1
    names = [pm.names[j] for j in range(first, pm.njoints) if pm.joints[j].nv > 0]
    assert m.coordinates[(7 if free else 0):] == names
    q, v, a = states(pm, free, 8, seed=11)
    compiled = m.compile()
    assert compiled.compiled
    ninputs = len(m.inputs)
    tau_in = np.random.default_rng(3).uniform(-5, 5, (8, ninputs))
    for ours in (m, compiled):
        mm = ours.mass_matrix(q)
        rnea = ours.inverse_dynamics(q, v, a)
        fd = ours.forward_dynamics(q, v, tau_in)
        for k in range(len(q)):
            mp = pin.crba(pm, data, q[k])
            mp = np.triu(mp) + np.triu(mp, 1).T
            assert relative(mm[k], mp) < 1e-10
            damping = pm.damping * v[k]
            assert relative(rnea[k], pin.rnea(pm, data, q[k], v[k], a[k]) + damping) < 1e-10
            # The inputs are the joints' torques; a free joint has none.
            tau = np.concatenate([np.zeros(6), tau_in[k]]) if free else tau_in[k]
            b = pin.rnea(pm, data, q[k], v[k], np.zeros(pm.nv)) + damping
            want = np.linalg.solve(mp, tau - b)
            assert relative(fd[k], want) < 1e-10
    # One state at a time gives the batch's rows.
    assert np.array_equal(m.forward_dynamics(q[2], v[2], tau_in[2]), m.forward_dynamics(q, v, tau_in)[2])


@pytest.mark.parametrize(
    "robot, free",
    [("ur_description/urdf/ur5_robot.urdf", False), ("solo_description/robots/solo12.urdf", True)],
)
def test_derivatives_equal_pinocchios(robot, free):
    """forward_dynamics_derivatives and inverse_dynamics_derivatives against Pinocchio's
    computeABADerivatives and computeRNEADerivatives (a free flyer's in its tangent space)."""
    pin = pinocchio_or_skip()
    urdf = robots_or_skip() / robot
    m = unicycle.load(str(urdf), base="free" if free else "fixed")
    pm, _ = pin_model(pin, urdf, free)
    data = pm.createData()
    q, v, a = states(pm, free, 5, seed=12)
    ninputs = len(m.inputs)
    tau_in = np.random.default_rng(5).uniform(-5, 5, (5, ninputs))
    dq, du, dt = m.forward_dynamics_derivatives(q, v, tau_in)
    iq, iu = m.inverse_dynamics_derivatives(q, v, a)
    assert dq.shape == (5, m.nv, m.nv) and dt.shape == (5, m.nv, ninputs)
    for k in range(len(q)):
        damping = np.diag(pm.damping)
        pq, pv, _ = pin.computeRNEADerivatives(pm, data, q[k], v[k], a[k])
        assert relative(iq[k], pq) < 1e-10
        assert relative(iu[k], pv + damping) < 1e-10
        tau = np.concatenate([np.zeros(6), tau_in[k]]) if free else tau_in[k]
        aq, av, minv = pin.computeABADerivatives(pm, data, q[k], v[k], tau - pm.damping * v[k])
        minv = np.triu(minv) + np.triu(minv, 1).T
        assert relative(dq[k], aq) < 1e-9
        assert relative(du[k], av - minv @ damping) < 1e-9
        assert relative(dt[k], minv[:, 6:] if free else minv) < 1e-9
    # One state gives the batch's row.
    one = m.forward_dynamics_derivatives(q[1], v[1], tau_in[1])
    assert np.array_equal(one[0], dq[1])


def test_integrate_and_difference_equal_pinocchios():
    """A free flyer's configuration moved on SE(3): the same map as Pinocchio's integrate and
    difference (its speeds in the base's own axes)."""
    pin = pinocchio_or_skip()
    urdf = robots_or_skip() / "solo_description/robots/solo12.urdf"
    m = unicycle.load(str(urdf), base="free")
    pm, _ = pin_model(pin, urdf, True)
    q, v, _ = states(pm, True, 6, seed=4)
    moved = m.integrate(q, v, 0.3)
    for k in range(len(q)):
        want = pin.integrate(pm, q[k], 0.3 * v[k])
        assert np.allclose(moved[k], want, rtol=0, atol=1e-13)
        assert abs(np.linalg.norm(moved[k][3:7]) - 1.0) < 1e-14
        assert np.allclose(m.difference(q[k], moved[k]), pin.difference(pm, q[k], want), atol=1e-12)
        assert np.allclose(m.difference(q[k], moved[k]), 0.3 * v[k], atol=1e-12)
