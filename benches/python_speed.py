#!/usr/bin/env python3
"""The Python package's speed, in one run beside Pinocchio's Python bindings:

- the cost of one call on a small model (the cart-pole, whose evaluation takes tens of ns):
  `forward_dynamics(q, u, tau)` from Python, interpreted and compiled;
- a batch of Panda states through `forward_dynamics`, interpreted and `compile()`d, in
  states per second, against `pinocchio.aba` called in a Python loop over the same batch.

Each timer runs --runs times, alternating, and the best is kept. Needs `pip install ./python`
and, for Pinocchio's column, `pip install pin example-robot-data`.

    python benches/python_speed.py [--batch 100000] [--runs 3]
"""
import argparse
import sysconfig
import time
from pathlib import Path

import numpy as np

import unicycle

ROOT = Path(__file__).resolve().parents[1]


def best(f, runs):
    t = []
    for _ in range(runs):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--batch", type=int, default=100_000)
    ap.add_argument("--calls", type=int, default=200_000)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()

    cp = unicycle.load(str(ROOT / "cli/tests/data/cart_pole.toml"))
    cpc = cp.compile()
    q, u, tau = np.array([0.1, 0.2]), np.array([0.3, -0.1]), np.array([1.0])

    def calls(m):
        def f():
            fd = m.forward_dynamics
            for _ in range(args.calls):
                fd(q, u, tau)
        return f

    print(f"one call, cart-pole forward_dynamics ({args.calls} calls, best of {args.runs}):")
    for label, m in (("interpreted", cp), ("compiled", cpc)):
        s = best(calls(m), args.runs)
        print(f"  {label:12s} {s / args.calls * 1e6:6.2f} us per call")

    robots = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"
    urdf = robots / "panda_description/urdf/panda.urdf"
    if not urdf.is_file():
        print(f"{urdf}: missing (pip install example-robot-data); Panda skipped")
        return
    panda = unicycle.load(str(urdf))
    pc = panda.compile()
    rng = np.random.default_rng(1)
    n = args.batch
    Q = rng.uniform(-np.pi, np.pi, (n, panda.nq))
    V = rng.uniform(-2, 2, (n, panda.nv))
    T = rng.uniform(-5, 5, (n, len(panda.inputs)))
    print(f"\nPanda forward_dynamics, a batch of {n} states (best of {args.runs}):")
    rates = {}
    for label, m in (("compiled", pc), ("interpreted", panda)):
        s = best(lambda: m.forward_dynamics(Q, V, T), args.runs)
        rates[label] = n / s
        print(f"  {label:12s} {n / s / 1e6:8.3f} M states/s")
    try:
        import pinocchio as pin
    except ImportError:
        print("  pinocchio not installed: its column skipped")
        return
    # Pinocchio's aba takes no mimic joint: its model has the second finger as its own joint
    # (one speed more than ours), which costs it a little more.
    pm = pin.buildModelFromUrdf(str(urdf))
    pd = pm.createData()
    m_ = min(n, 20_000)
    PQ = rng.uniform(-np.pi, np.pi, (m_, pm.nq))
    PV = rng.uniform(-2, 2, (m_, pm.nv))
    PT = rng.uniform(-5, 5, (m_, pm.nv))

    def loop():
        for k in range(m_):
            pin.aba(pm, pd, PQ[k], PV[k], PT[k])

    s = best(loop, args.runs)
    print(f"  {'pinocchio.aba in a Python loop':12s} {m_ / s / 1e6:8.3f} M states/s "
          f"({s / m_ * 1e6:.2f} us per call; {m_} states)")
    print(f"  compiled / Pinocchio's loop: {rates['compiled'] / (m_ / s):.0f}x the states per second")


if __name__ == "__main__":
    main()
