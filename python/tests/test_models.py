"""The Python package on models with closed forms and physical laws: the cart-pole's
Lagrange equations written out by hand, energy conservation, a pole-placement controller in
the loop, a free body's quaternion check, the bundled models' compiled code, and clear errors."""
import math
import subprocess
import sys

import numpy as np
import pytest

import unicycle
from conftest import DATA, ROOT


@pytest.fixture(scope="module")
def cart_pole():
    return unicycle.load(str(DATA / "cart_pole.toml"))


def cart_pole_closed_form(p, q, u, F):
    """Cart at s, pole at th from upright, its centre of mass l from the hinge:
    T = (mc + mp) s'^2 / 2 + mp l cos(th) s' th' + (Ip + mp l^2) th'^2 / 2, V = mp g l cos(th)."""
    s, th = q
    sd, thd = u
    M = np.array([[p["mc"] + p["mp"], p["mp"] * p["l"] * math.cos(th)],
                  [p["mp"] * p["l"] * math.cos(th), p["Ip"] + p["mp"] * p["l"] ** 2]])
    bias = np.array([-p["mp"] * p["l"] * math.sin(th) * thd ** 2,
                     -p["mp"] * p["g"] * p["l"] * math.sin(th)])
    return M, bias, np.linalg.solve(M, np.array([F, 0.0]) - bias)


def test_names_and_parameters(cart_pole):
    m = cart_pole
    assert m.coordinates == ["s", "th"]
    assert m.speeds == ["s_dot", "th_dot"]
    assert m.inputs == ["F"]
    assert m.parameters == {"g": 9.81, "mc": 1.0, "mp": 0.1, "l": 0.5, "Ip": 0.0083}
    assert (m.nq, m.nv) == (2, 2)


def test_cart_pole_against_its_closed_form(cart_pole):
    rng = np.random.default_rng(5)
    for p_set in ({}, {"mp": 0.7, "l": 0.9, "g": 3.7}):
        m = cart_pole.with_parameters(**p_set)
        p = m.parameters
        for _ in range(5):
            q, u, F = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-5, 5)
            M, bias, a = cart_pole_closed_form(p, q, u, F)
            assert np.allclose(m.mass_matrix(q), M, rtol=0, atol=1e-13)
            assert np.allclose(m.forward_dynamics(q, u, [F]), a, rtol=0, atol=1e-12)
            assert np.allclose(m.inverse_dynamics(q, u, a), [F, 0.0], rtol=0, atol=1e-12)
            T = 0.5 * u @ M @ u
            V = p["mp"] * p["g"] * p["l"] * math.cos(q[1])
            assert abs(m.energy(q, u) - (T + V)) < 1e-12


def test_batches_are_rows_and_compiled_equals_interpreted(cart_pole):
    rng = np.random.default_rng(8)
    Q, U, T = rng.uniform(-2, 2, (300, 2)), rng.uniform(-2, 2, (300, 2)), rng.uniform(-2, 2, (300, 1))
    batch = cart_pole.forward_dynamics(Q, U, T)
    assert batch.shape == (300, 2)
    for k in (0, 17, 299):
        assert np.array_equal(batch[k], cart_pole.forward_dynamics(Q[k], U[k], T[k]))
    # A single state broadcast against a batch of inputs.
    same_q = cart_pole.forward_dynamics(Q[0], U[0], T)
    assert np.allclose(same_q[5], cart_pole.forward_dynamics(Q[0], U[0], T[5]))
    c = cart_pole.compile()
    assert c.compiled and not cart_pole.compiled
    assert np.allclose(c.forward_dynamics(Q, U, T), batch, rtol=1e-13, atol=1e-13)
    assert np.allclose(c.mass_matrix(Q), cart_pole.mass_matrix(Q), rtol=1e-13, atol=1e-14)
    A = rng.uniform(-2, 2, (300, 2))
    assert np.allclose(c.inverse_dynamics(Q, U, A), cart_pole.inverse_dynamics(Q, U, A), atol=1e-12)
    # Other parameters reach the compiled struct too.
    heavy = c.with_parameters(mp=2.0)
    p = heavy.parameters
    M, _, a = cart_pole_closed_form(p, Q[3], U[3], T[3][0])
    assert np.allclose(heavy.forward_dynamics(Q[3], U[3], T[3]), a, atol=1e-12)


def test_energy_is_conserved_without_inputs(cart_pole):
    t, q, u = cart_pole.simulate(5.0, 0.01, init={"th": 2.5, "s_dot": 0.3}, method="dopri")
    e = cart_pole.energy(q, u)
    assert e.shape == t.shape
    assert np.max(np.abs(e - e[0])) / abs(e[0]) < 1e-8


def test_controller_in_the_loop_balances_the_pole(cart_pole):
    """Poles placed at -2, -2.5, -3, -3.5 by Ackermann's formula on the model's own
    linearization; the Python controller then brings a 0.2 rad tilt back, cart included."""
    lin = cart_pole.linearization()
    assert lin["states"] == ["s", "th", "s_dot", "th_dot"]
    A, B = lin["A"], lin["B"]
    assert np.max(lin["eigenvalues"].real) > 1.0  # upright is unstable
    ctrb = np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(4)])
    poly = np.poly([-2.0, -2.5, -3.0, -3.5])
    phi = sum(c * np.linalg.matrix_power(A, 4 - k) for k, c in enumerate(poly))
    K = np.array([[0, 0, 0, 1.0]]) @ np.linalg.solve(ctrb, phi)
    calls = []

    def controller(t, q, u):
        calls.append(t)
        return -K @ np.concatenate([q, u])

    t, q, u = cart_pole.simulate(10.0, 0.01, init={"th": 0.2}, controller=controller)
    assert len(calls) >= 4 * 1000
    assert abs(q[-1, 1]) < 1e-4 and abs(q[-1, 0]) < 1e-3
    assert np.max(np.abs(q[:, 1])) < 0.25


def test_controller_errors_propagate(cart_pole):
    def bad(t, q, u):
        raise KeyError("from the controller")

    with pytest.raises(KeyError, match="from the controller"):
        cart_pole.simulate(1.0, 0.01, controller=bad)
    with pytest.raises(unicycle.ModelError, match="expected"):
        cart_pole.simulate(1.0, 0.01, controller=lambda t, q, u: [1.0, 2.0])
    # One input may come back as a plain number.
    t, q, u = cart_pole.simulate(1.0, 0.01, controller=lambda t, q, u: 0.5)
    assert np.allclose(cart_pole.forward_dynamics(q[0], u[0], 0.5), cart_pole.forward_dynamics(q[0], u[0], [0.5]))


def test_free_body_refuses_a_quaternion_off_unit():
    m = unicycle.load(str(DATA / "free_body.toml"))
    assert m.nq == m.nv + 1 and m.coordinates[3:7] == ["base_qx", "base_qy", "base_qz", "base_qw"]
    q = m.neutral()
    assert q[6] == 1.0
    u = np.zeros(m.nv)
    a = m.forward_dynamics(q, u, np.zeros(len(m.inputs)))
    # At rest it falls with g: in its own axes, which are the world's at the identity.
    assert np.allclose(a[:3], [0, 0, -9.81], atol=1e-12)
    q[6] = 1.1
    with pytest.raises(unicycle.DynamicsError, match="has norm 1.1"):
        m.forward_dynamics(q, u, np.zeros(len(m.inputs)))
    Q = np.tile(m.neutral(), (4, 1))
    Q[2, 6] = 0.5
    with pytest.raises(unicycle.DynamicsError, match="state 2 of the batch"):
        m.forward_dynamics(Q, np.zeros((4, m.nv)), np.zeros((4, len(m.inputs))))


def test_bundled_model_runs_the_runtimes_compiled_code():
    compiled = unicycle.load("unicycle")
    assert compiled.compiled
    derived = unicycle.load(str(ROOT / "models" / "unicycle.toml"))
    assert compiled.coordinates == derived.coordinates
    assert compiled.parameters == derived.parameters
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, u, tau = rng.uniform(-1, 1, 5), rng.uniform(-2, 2, 5), rng.uniform(-1, 1, 2)
        assert np.allclose(compiled.forward_dynamics(q, u, tau), derived.forward_dynamics(q, u, tau),
                           rtol=1e-12, atol=1e-12)
        assert np.allclose(compiled.mass_matrix(q), derived.mass_matrix(q), rtol=1e-12, atol=1e-14)
    assert "M(q)" in compiled.latex()


def test_bicycle_linearization_gives_the_published_weave_and_capsize_speeds():
    """The Whipple bicycle benchmark of Meijaard et al. (2007): self-stable between the weave
    speed 4.29238253634111 m/s and the capsize speed 6.02426201538837 m/s (their Table 2),
    found here by bisection on the largest real part of the eigenvalues of the lean and steer
    states' block of A (the paper's four-state system; the ignorable coordinates decouple)."""
    m = unicycle.load("whipple")
    rR = m.parameters["rR"]

    def growth(v):
        lin = m.linearization(at={"rear_wheel_dot": v / rR})
        k = [lin["states"].index(s) for s in ("lean", "steer", "lean_dot", "steer_dot")]
        return max(np.linalg.eigvals(lin["A"][np.ix_(k, k)]).real)

    def crossing(lo, hi):
        up = growth(lo) > 0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if (growth(mid) > 0) == up:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    assert abs(crossing(3.0, 5.0) - 4.29238253634111) < 1e-9
    assert abs(crossing(5.0, 7.0) - 6.02426201538837) < 1e-9


def test_errors_name_the_file_and_line(tmp_path):
    with pytest.raises(unicycle.ModelError, match="no such model file"):
        unicycle.load(str(tmp_path / "missing.toml"))
    bad = tmp_path / "bad.toml"
    bad.write_text((DATA / "cart_pole.toml").read_text().replace('mass = "mp"', 'mass = "mp +"'))
    with pytest.raises(unicycle.ModelError) as e:
        unicycle.load(str(bad))
    assert "bad.toml:" in str(e.value)
    with pytest.raises(unicycle.ModelError, match="neither a model file nor a bundled model"):
        unicycle.load("no_such_model")


def test_argument_errors(cart_pole):
    with pytest.raises(unicycle.ModelError, match=r"shape \[3\]"):
        cart_pole.forward_dynamics([1, 2, 3], [0, 0], [0])
    with pytest.raises(unicycle.ModelError, match="batches of 2 and 3"):
        cart_pole.forward_dynamics(np.zeros((2, 2)), np.zeros((3, 2)), [0])
    with pytest.raises(unicycle.ModelError, match="'mass' is not a parameter"):
        cart_pole.with_parameters(mass=1.0)
    with pytest.raises(unicycle.ModelError, match="'theta' is not a coordinate"):
        cart_pole.linearize(at={"theta": 0.1})
    with pytest.raises(unicycle.ModelError, match="'G' is not an input"):
        cart_pole.linearize(inputs={"G": 0.1})


def test_kinematics_of_the_cart_pole(cart_pole):
    q = np.array([0.4, 0.3])
    k = cart_pole.kinematics(q, [0.0, 1.0])
    p = cart_pole.parameters
    pole = k["frames"]["pole"]
    assert np.allclose(pole["p"], [0.4 + p["l"] * math.sin(0.3), 0, p["l"] * math.cos(0.3)], atol=1e-14)
    mc, mp = p["mc"], p["mp"]
    assert np.allclose(k["com"], [(mc * 0.4 + mp * (0.4 + p["l"] * math.sin(0.3))) / (mc + mp), 0,
                                  mp * p["l"] * math.cos(0.3) / (mc + mp)], atol=1e-14)


def test_the_example_runs(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / "cart_pole.py")],
                       capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "balanced" in r.stdout


def test_latex(cart_pole):
    doc = cart_pole.latex()
    assert "## Mass matrix" in doc and "Verdict: the two agree exactly" in doc
    block = cart_pole._repr_latex_()
    assert block.startswith("$$\\begin{gathered}") and block.endswith("\\end{gathered}$$")
    assert "M_{ss} = m_{c} + m_{p}" in block and "G_{t_{h}} = -g m_{p} l \\sin t_{h}" in block
    assert "Joint" not in block


def spatial_chain(n):
    """The spatial chain of benches/chains_pinocchio.py: axes x, y, z in turn, each link's
    centre of mass off its axis, the next joint 0.3 m along."""
    s = '<?xml version="1.0"?>\n<robot name="chain">\n  <link name="base"/>\n'
    for k in range(1, n + 1):
        parent = "base" if k == 1 else f"link{k - 1}"
        origin = "0 0 0" if k == 1 else f"{0.02 * (k % 3):.2f} {0.01 * (k % 2):.2f} 0.3"
        axis = ["1 0 0", "0 1 0", "0 0 1"][(k - 1) % 3]
        s += (f'  <link name="link{k}"><inertial><origin xyz="{0.01 * (1 + k % 2):.2f} '
              f'{-0.015 * (1 + k % 3):.3f} 0.15"/><mass value="{1 + 0.13 * k:.2f}"/>'
              f'<inertia ixx="{0.01 + 0.001 * k:.4f}" ixy="0" ixz="0" iyy="{0.012 + 0.0013 * k:.4f}" '
              f'iyz="0" izz="{0.008 + 0.0007 * k:.4f}"/></inertial></link>\n'
              f'  <joint name="j{k:02d}" type="revolute"><parent link="{parent}"/>'
              f'<child link="link{k}"/><origin xyz="{origin}"/><axis xyz="{axis}"/>'
              f'<limit lower="-3" upper="3" effort="100" velocity="10"/></joint>\n')
    return s + "</robot>\n"


def test_inverse_derivatives_by_pair_loops_match_differences(tmp_path):
    """A 24-link spatial chain, whose inverse dynamics' derivatives take their pair terms by
    loops (the interpreted path runs the runtime's `pairs`): against central differences of
    its inverse dynamics (the link-frame recursion, which shares no code with them)."""
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(spatial_chain(24))
    m = unicycle.load(str(urdf))
    rng = np.random.default_rng(5)
    q, u, a = (rng.uniform(-1, 1, 24) for _ in range(3))
    dq, du = m.inverse_dynamics_derivatives(q, u, a)
    h = 1e-6
    for got, which in ((dq, 0), (du, 1)):
        want = np.empty((24, 24))
        for j in range(24):
            e = np.zeros(24)
            e[j] = h
            args_p = [q + e, u, a] if which == 0 else [q, u + e, a]
            args_m = [q - e, u, a] if which == 0 else [q, u - e, a]
            want[:, j] = (m.inverse_dynamics(*args_p) - m.inverse_dynamics(*args_m)) / (2 * h)
        assert relative(got, want) < 1e-7


def relative(a, b):
    return np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))
