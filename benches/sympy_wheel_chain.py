#!/usr/bin/env python3
"""SymPy's derivation of the scaling benchmark's models (`unicycle family --links N`).

The same model as the generated file: the thesis' rolling wheel (contact x, y; heading phi,
lean theta, spin psi; rolling x' = R cos(phi) psi', y' = R sin(phi) psi') carrying an N-link
planar chain hinged about the axle direction. The same route as the tool's Lagrange method:
4x4 transforms, angular velocities from R^T R', T and V, Lagrange's equations for every
coordinate, the rolling multipliers eliminated, the contact speeds substituted, and M, C, G, Q
split off. No expand or simplify (as SymPy users run it for large models). Only for
benchmarks: prints one JSON line with the time of the derivation.

Usage: sympy_wheel_chain.py N
"""
import json
import sys
import time

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols


def trans(x, y, z):
    return sp.Matrix([[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]])


def rot(axis, a):
    c, s = sp.cos(a), sp.sin(a)
    m = sp.eye(4)
    i, j = {0: (1, 2), 1: (2, 0), 2: (0, 1)}[axis]
    m[i, i] = c
    m[j, j] = c
    m[i, j] = -s
    m[j, i] = s
    return m


def derive(links):
    t = sp.Symbol("t")
    g, R, m, Iw1, Iw2, Iw3 = sp.symbols("g R m Iw1 Iw2 Iw3", positive=True)
    psi, theta, phi, x, y = dynamicsymbols("psi theta phi x y")
    betas = list(dynamicsymbols(" ".join(f"beta{k}" for k in range(1, links + 1)), seq=True))
    taus = sp.symbols(" ".join(f"tau{k + 2}" for k in range(links)), seq=True)
    gen = [psi, theta, phi] + betas
    coords = gen + [x, y]

    wcf = trans(x, y, 0) * rot(2, phi) * rot(0, theta) * trans(0, 0, R)
    frames = [wcf]
    bodies = []  # (frame, mass, inertia diag, spin rate about Y, torque about Y)

    def omega(frame, spin=0):
        r = frame[:3, :3]
        w = r.T * r.diff(t)
        return sp.Matrix([w[2, 1], w[0, 2] + spin, w[1, 0]])

    bodies.append((wcf, m, (Iw1, Iw2, Iw3), psi.diff(t), taus[0]))
    prev = wcf
    for k in range(1, links + 1):
        mk, lk, ik1, ik2, ik3 = sp.symbols(f"m{k} l{k} I{k}_1 I{k}_2 I{k}_3", positive=True)
        if k == 1:
            f = prev * rot(1, betas[0]) * trans(0, 0, lk)
        else:
            a = sp.Symbol(f"a{k - 1}", positive=True)
            f = prev * trans(0, 0, a) * rot(1, betas[k - 1]) * trans(0, 0, lk)
        tau = -taus[k - 1] + (taus[k] if k < links else 0)
        bodies.append((f, mk, (ik1, ik2, ik3), 0, tau))
        prev = f

    T = 0
    V = 0
    power = 0
    for f, mass, inertia, spin, tau in bodies:
        p = f[:3, 3]
        v = p.diff(t)
        w = omega(f, spin)
        T += (mass * v.dot(v) + sum(i * wi**2 for i, wi in zip(inertia, w))) / 2
        V += mass * g * p[2]
        power += w[1] * tau

    qd = [q.diff(t) for q in coords]
    rates = {x.diff(t): R * sp.cos(phi) * psi.diff(t), y.diff(t): R * sp.sin(phi) * psi.diff(t)}
    accels = {x.diff(t, 2): rates[x.diff(t)].diff(t), y.diff(t, 2): rates[y.diff(t)].diff(t)}
    E = [
        (T.diff(qdi)).diff(t) - T.diff(q) + V.diff(q)
        for q, qdi in zip(coords, qd)
    ]
    ex, ey = E[-2], E[-1]
    rows = []
    for j, q in enumerate(gen):
        qdj = q.diff(t)
        row = E[j] + rates[x.diff(t)].diff(qdj) * ex + rates[y.diff(t)].diff(qdj) * ey
        row = row - power.diff(qdj)
        row = row.xreplace(accels).xreplace(rates)
        rows.append(row)
    udot = [q.diff(t, 2) for q in gen]
    Mm = sp.Matrix(rows).jacobian(udot)
    rest = sp.Matrix(rows).xreplace({a: 0 for a in udot})
    return Mm, rest


def main():
    links = int(sys.argv[1])
    t0 = time.perf_counter()
    Mm, rest = derive(links)
    dt = time.perf_counter() - t0
    print(json.dumps({"links": links, "seconds": dt, "mass_entries": len(Mm), "rows": len(rest)}))


if __name__ == "__main__":
    main()
