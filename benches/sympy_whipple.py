#!/usr/bin/env python3
"""SymPy's derivation of the Whipple bicycle with KanesMethod, for the speed comparison.

The formulation of SymPy's `sympy/physics/mechanics/tests/test_kane3.py` (itself a port of
an Autolev model of Meijaard et al. 2007): yaw, roll, pitch, steer as successive rotations,
the front contact as the wheel centre plus r_F times unit(Fork.y (Fork.y . Y.z) - Y.z) (a
square root), the front contact's velocity as the velocity constraints, its height as the
holonomic constraint; independent speeds roll, rear wheel, steer rates. Written for this
benchmark (not copied): it times the derivation (`kanes_equations`) and, separately, the
common-subexpression elimination of the resulting mass matrix and forcing vector, whose
operation count it reports (`count_ops` after `cse`). Only for benchmarks; prints one JSON
line.
"""
import json
import time

import sympy as sp
from sympy.physics.mechanics import (KanesMethod, Point, ReferenceFrame, RigidBody, dot,
                                     dynamicsymbols, inertia)


def derive():
    q1, q2, q4, q5 = dynamicsymbols("q1 q2 q4 q5")
    q1d, q2d, q4d, q5d = dynamicsymbols("q1 q2 q4 q5", 1)
    u1, u2, u3, u4, u5, u6 = dynamicsymbols("u1 u2 u3 u4 u5 u6")
    (WFrad, WRrad, htangle, forkoffset, forklength, framelength, forkcg1, forkcg3, framecg1,
     framecg3, Iwr11, Iwr22, Iwf11, Iwf22, Iframe11, Iframe22, Iframe33, Iframe31, Ifork11,
     Ifork22, Ifork33, Ifork31, g, mframe, mfork, mwf, mwr) = sp.symbols(
        "WFrad WRrad htangle forkoffset forklength framelength forkcg1 forkcg3 framecg1 "
        "framecg3 Iwr11 Iwr22 Iwf11 Iwf22 Iframe11 Iframe22 Iframe33 Iframe31 Ifork11 "
        "Ifork22 Ifork33 Ifork31 g mframe mfork mwf mwr")

    N = ReferenceFrame("N")
    Y = N.orientnew("Y", "Axis", [q1, N.z])
    R = Y.orientnew("R", "Axis", [q2, Y.x])
    Frame = R.orientnew("Frame", "Axis", [q4 + htangle, R.y])
    WR = ReferenceFrame("WR")
    TempFrame = Frame.orientnew("TempFrame", "Axis", [-htangle, Frame.y])
    Fork = Frame.orientnew("Fork", "Axis", [q5, Frame.x])
    TempFork = Fork.orientnew("TempFork", "Axis", [-htangle, Fork.y])
    WF = ReferenceFrame("WF")

    WR_cont = Point("WR_cont")
    WR_mc = WR_cont.locatenew("WR_mc", WRrad * R.z)
    Steer = WR_mc.locatenew("Steer", framelength * Frame.z)
    Frame_mc = WR_mc.locatenew("Frame_mc", -framecg1 * Frame.x + framecg3 * Frame.z)
    Fork_mc = Steer.locatenew("Fork_mc", -forkcg1 * Fork.x + forkcg3 * Fork.z)
    WF_mc = Steer.locatenew("WF_mc", forklength * Fork.x + forkoffset * Fork.z)
    WF_cont = WF_mc.locatenew(
        "WF_cont", WFrad * (dot(Fork.y, Y.z) * Fork.y - Y.z).normalize())

    Y.set_ang_vel(N, u1 * Y.z)
    R.set_ang_vel(Y, u2 * R.x)
    WR.set_ang_vel(Frame, u3 * Frame.y)
    Frame.set_ang_vel(R, u4 * Frame.y)
    Fork.set_ang_vel(Frame, u5 * Fork.x)
    WF.set_ang_vel(Fork, u6 * Fork.y)

    WR_cont.set_vel(N, 0)
    WR_mc.v2pt_theory(WR_cont, N, WR)
    Steer.v2pt_theory(WR_mc, N, Frame)
    Frame_mc.v2pt_theory(WR_mc, N, Frame)
    Fork_mc.v2pt_theory(Steer, N, Fork)
    WF_mc.v2pt_theory(Steer, N, Fork)
    WF_cont.v2pt_theory(WF_mc, N, WF)

    Frame_I = (inertia(TempFrame, Iframe11, Iframe22, Iframe33, 0, 0, Iframe31), Frame_mc)
    Fork_I = (inertia(TempFork, Ifork11, Ifork22, Ifork33, 0, 0, Ifork31), Fork_mc)
    WR_I = (inertia(Frame, Iwr11, Iwr22, Iwr11), WR_mc)
    WF_I = (inertia(Fork, Iwf11, Iwf22, Iwf11), WF_mc)
    bodies = [
        RigidBody("BodyFrame", Frame_mc, Frame, mframe, Frame_I),
        RigidBody("BodyFork", Fork_mc, Fork, mfork, Fork_I),
        RigidBody("BodyWR", WR_mc, WR, mwr, WR_I),
        RigidBody("BodyWF", WF_mc, WF, mwf, WF_I),
    ]
    kd = [q1d - u1, q2d - u2, q4d - u4, q5d - u5]
    conlist_speed = [WF_cont.vel(N) & Y.x, WF_cont.vel(N) & Y.y, WF_cont.vel(N) & Y.z]
    conlist_coord = [WF_cont.pos_from(WR_cont) & Y.z]
    loads = [(Frame_mc, -mframe * g * Y.z), (Fork_mc, -mfork * g * Y.z),
             (WF_mc, -mwf * g * Y.z), (WR_mc, -mwr * g * Y.z)]
    km = KanesMethod(N, q_ind=[q1, q2, q5], q_dependent=[q4],
                     configuration_constraints=conlist_coord, u_ind=[u2, u3, u5],
                     u_dependent=[u1, u4, u6], velocity_constraints=conlist_speed,
                     kd_eqs=kd)
    km.kanes_equations(bodies, loads)
    return km


def main():
    t0 = time.perf_counter()
    km = derive()
    derive_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    exprs = list(km.mass_matrix) + list(km.forcing)
    repl, red = sp.cse(exprs)
    cse_s = time.perf_counter() - t1
    ops = sum(sp.count_ops(e) for _, e in repl) + sum(sp.count_ops(e) for e in red)
    print(json.dumps({"derive_s": derive_s, "cse_s": cse_s, "cse_ops": int(ops),
                      "mass_matrix": list(km.mass_matrix.shape),
                      "sympy": sp.__version__}))


if __name__ == "__main__":
    main()
