# %% [markdown]
# # The unicycle toolchain from Python: a cart-pole and a URDF arm
#
# Notebook-style (each `# %%` is a cell; Jupyter and VS Code open it as a notebook). Run it
# from anywhere after `pip install ./python`: `python examples/python/cart_pole.py`.
# `python/tests/test_models.py` runs it.

# %%
from pathlib import Path

import numpy as np

import unicycle

here = Path(__file__).resolve().parent
root = here.parents[1]

# %% [markdown]
# ## Load and derive
# A model file is derived by both Lagrange and Newton–Euler and checked equal, then evaluated
# by the generator's tapes: no C compiler is needed.

# %%
m = unicycle.load(str(root / "cli/tests/data/cart_pole.toml"))
print(m)
print("q:", m.coordinates, " u:", m.speeds, " inputs:", m.inputs)
print("parameters:", m.parameters)

# %% [markdown]
# ## Evaluate: one state, or a batch along the first axis

# %%
q, u = np.array([0.0, 0.1]), np.zeros(2)
print("udot at a 0.1 rad tilt:", m.forward_dynamics(q, u, [0.0]))
print("M(q):\n", m.mass_matrix(q))
rng = np.random.default_rng(0)
Q = rng.uniform(-1, 1, (1000, 2))
U = rng.uniform(-1, 1, (1000, 2))
A_batch = m.forward_dynamics(Q, U, np.zeros((1000, 1)))
print("a batch of", len(Q), "states ->", A_batch.shape)

# %% [markdown]
# ## Linearize upright and place the closed loop's poles (Ackermann's formula)

# %%
lin = m.linearization()
A, B = lin["A"], lin["B"]
print("states:", lin["states"])
print("open-loop eigenvalues:", np.round(lin["eigenvalues"], 4))
ctrb = np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(4)])
coeffs = np.poly([-2.0, -2.5, -3.0, -3.5])
phi = sum(c * np.linalg.matrix_power(A, 4 - k) for k, c in enumerate(coeffs))
K = np.array([[0.0, 0.0, 0.0, 1.0]]) @ np.linalg.solve(ctrb, phi)
print("gain K:", np.round(K, 3))

# %% [markdown]
# ## Simulate with the controller in the loop
# `controller(t, q, u)` is called at every stage of the integrator and returns the inputs.

# %%
t, qs, us = m.simulate(t_end=8.0, dt=0.01, init={"th": 0.2},
                       controller=lambda t, q, u: -K @ np.concatenate([q, u]))
print(f"after {t[-1]:.0f} s: cart at {qs[-1, 0]:+.2e} m, pole at {qs[-1, 1]:+.2e} rad")
if abs(qs[-1, 1]) < 1e-3 and abs(qs[-1, 0]) < 1e-2:
    print("balanced")

# %% [markdown]
# ## A URDF robot, compiled
# `compile()` builds the generated C once (cached by its hash) for fast batches.

# %%
arm = unicycle.load(str(root / "examples/wheel-pendulum/models/spatial_chain.urdf"))
fast = arm.compile()
Q = rng.uniform(-np.pi, np.pi, (10_000, arm.nq))
V = rng.uniform(-1, 1, (10_000, arm.nv))
T = np.zeros((10_000, len(arm.inputs)))
a_interpreted = arm.forward_dynamics(Q[:100], V[:100], T[:100])
a_compiled = fast.forward_dynamics(Q, V, T)
print(arm, "compiled and interpreted agree to",
      f"{np.max(np.abs(a_compiled[:100] - a_interpreted)):.1e}")
kin = arm.kinematics(Q[0])
for name, f in kin["frames"].items():
    print(f"frame {name}: origin {np.round(f['p'], 4)}")

# %% [markdown]
# ## The equations
# In Jupyter, a model displays its equations (`_repr_latex_`); `latex()` gives the document.

# %%
print(m.latex().splitlines()[2])
