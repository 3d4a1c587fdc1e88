#!/usr/bin/env python3
"""A URDF robot's generated C against Pinocchio: M (crba), the bias C + G (rnea at zero
acceleration, plus the URDF's joint damping, which Pinocchio's algorithms leave out), the
forward dynamics (aba) and the inverse dynamics (rnea at random accelerations), at random
states; without --only also the task-space functions (each output frame's placement,
Jacobian and classical acceleration, the centre of mass, its Jacobian, the centroidal map). Usage:

    urdf_pinocchio.py ROBOT.urdf... [--states 200] [--unicycle target/debug/unicycle]
                      [--tol 1e-10] [--tol-kinematics 1e-12] [--time] [--only]

Derives each robot with `unicycle derive ROBOT.urdf --emit c`, compiles the generated C with a
small driver (gcc -O2), and prints the worst relative errors; exits 1 above the tolerance (the
task-space functions' own, 1e-12, for those). A
robot with mimic joints is compared with Pinocchio's mimic model (`mimic=True`: no coordinate
of their own), its forward dynamics from Pinocchio's M and bias.
With --time it also times the generated C's forward and inverse dynamics against Pinocchio's
aba and rnea, compiled header-only from the pip package with the same compiler and flags
(g++/gcc -O3 -march=native; benches/pinocchio_timing.cpp), and prints a Markdown table row
per robot (the derive time is that of the `unicycle` binary given, codegen included).
Pinocchio is a benchmark and test dependency only: `pip install pin`.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np
import pinocchio as pin

DRIVER = r"""
#include <stdio.h>
#include "%(m)s.h"
int main(void) {
    double p[%(M)s_NPARAMS], q[%(NQ)s], u[%(M)s_DOF], tau[%(M)s_INPUTS + 1];
    double mm[%(M)s_DOF * %(M)s_DOF], c[%(M)s_DOF], g[%(M)s_DOF], a[%(M)s_DOF];
    double ad[%(M)s_DOF], f[%(M)s_DOF], mom[%(M)s_DOF] = {0};
    %(m)s_model m;
    int i, rc;
    %(m)s_default_params(p);
    if (%(m)s_init(&m, p)) return 2;
    for (;;) {
        for (i = 0; i < %(NQ)s; ++i) if (scanf("%%lf", &q[i]) != 1) return 0;
        for (i = 0; i < %(M)s_DOF; ++i) if (scanf("%%lf", &u[i]) != 1) return 3;
        for (i = 0; i < %(M)s_INPUTS; ++i) if (scanf("%%lf", &tau[i]) != 1) return 3;
        for (i = 0; i < %(M)s_DOF; ++i) if (scanf("%%lf", &ad[i]) != 1) return 3;
        %(m)s_inverse_dynamics(&m, q, u, ad, f);
#ifdef FROM_INVERSE_DYNAMICS
        /* Only forward and inverse dynamics generated: M and C + G from the latter. */
        {
            double z[%(M)s_DOF] = {0}, e[%(M)s_DOF] = {0}, col[%(M)s_DOF];
            int j;
            %(m)s_inverse_dynamics(&m, q, u, z, c);
            %(m)s_inverse_dynamics(&m, q, z, z, g);
            for (j = 0; j < %(M)s_DOF; ++j) {
                e[j] = 1.0;
                %(m)s_inverse_dynamics(&m, q, z, e, col);
                for (i = 0; i < %(M)s_DOF; ++i) mm[i * %(M)s_DOF + j] = col[i] - g[i];
                e[j] = 0.0;
            }
            for (i = 0; i < %(M)s_DOF; ++i) c[i] -= g[i];
        }
#else
        %(m)s_mass_matrix(&m, q, mm);
        %(m)s_coriolis(&m, q, u, c);
        %(m)s_gravity(&m, q, g);
        %(m)s_momentum(&m, q, u, mom);
#endif
        rc = %(m)s_forward_dynamics(&m, q, u, tau, a);
        for (i = 0; i < %(M)s_DOF * %(M)s_DOF; ++i) printf("%%.17g ", mm[i]);
        for (i = 0; i < %(M)s_DOF; ++i) printf("%%.17g ", c[i] + g[i]);
        printf("%%d", rc);
        for (i = 0; i < %(M)s_DOF; ++i) printf(" %%.17g", a[i]);
        for (i = 0; i < %(M)s_DOF; ++i) printf(" %%.17g", f[i]);
        for (i = 0; i < %(M)s_DOF; ++i) printf(" %%.17g", mom[i]);
        printf("\n");
    }
}
"""


KINEMATICS = r"""
#include <stdio.h>
#include "%(m)s.h"
int main(void) {
    double p[%(M)s_NPARAMS], q[%(NQ)s] = {0}, u[%(M)s_DOF];
    double R[9], o[3], J[6 * %(M)s_DOF], a[6], c[3], Jc[3 * %(M)s_DOF], A[6 * %(M)s_DOF];
    %(m)s_model m;
    int i, k;
    %(m)s_default_params(p);
    if (%(m)s_init(&m, p)) return 2;
    %(UNIT)s
    if (%(m)s_frame_placement(&m, q, %(M)s_NFRAMES, R, o) != %(M)s_ERR_FRAME) return 4;
    if (%(m)s_frame_jacobian(&m, q, -1, J) != %(M)s_ERR_FRAME) return 4;
    if (%(m)s_frame_kinematics(&m, q, %(M)s_NFRAMES, R, o, J) != %(M)s_ERR_FRAME) return 4;
    for (;;) {
        for (i = 0; i < %(NQ)s; ++i) if (scanf("%%lf", &q[i]) != 1) return 0;
        for (i = 0; i < %(M)s_DOF; ++i) if (scanf("%%lf", &u[i]) != 1) return 3;
        for (k = 0; k < %(M)s_NFRAMES; ++k) {
            if (%(m)s_frame_placement(&m, q, k, R, o) || %(m)s_frame_jacobian(&m, q, k, J)
                || %(m)s_frame_acceleration_bias(&m, q, u, k, a)) return 5;
            for (i = 0; i < 9; ++i) printf("%%.17g ", R[i]);
            for (i = 0; i < 3; ++i) printf("%%.17g ", o[i]);
            for (i = 0; i < 6 * %(M)s_DOF; ++i) printf("%%.17g ", J[i]);
            for (i = 0; i < 6; ++i) printf("%%.17g ", a[i]);
            /* The placement and Jacobian again, in one pass. */
            if (%(m)s_frame_kinematics(&m, q, k, R, o, J)) return 5;
            for (i = 0; i < 9; ++i) printf("%%.17g ", R[i]);
            for (i = 0; i < 3; ++i) printf("%%.17g ", o[i]);
            for (i = 0; i < 6 * %(M)s_DOF; ++i) printf("%%.17g ", J[i]);
        }
        %(m)s_center_of_mass(&m, q, c);
        %(m)s_com_jacobian(&m, q, Jc);
        %(m)s_centroidal_momentum_matrix(&m, q, A);
        for (i = 0; i < 3; ++i) printf("%%.17g ", c[i]);
        for (i = 0; i < 3 * %(M)s_DOF; ++i) printf("%%.17g ", Jc[i]);
        for (i = 0; i < 6 * %(M)s_DOF; ++i) printf("%%.17g ", A[i]);
        /* The centre of mass and its Jacobian again, in one pass. */
        %(m)s_com_kinematics(&m, q, c, Jc);
        for (i = 0; i < 3; ++i) printf("%%.17g ", c[i]);
        for (i = 0; i < 3 * %(M)s_DOF; ++i) printf("%%.17g ", Jc[i]);
        printf("\n");
    }
}
"""


DERIVATIVES = r"""
#include <stdio.h>
#include "%(m)s.h"
static double dq[%(M)s_DOF * %(M)s_DOF], du[%(M)s_DOF * %(M)s_DOF], dt[%(M)s_DOF * (%(M)s_INPUTS + 1)];
int main(void) {
    double p[%(M)s_NPARAMS], q[%(NQ)s], u[%(M)s_DOF], tau[%(M)s_INPUTS + 1], ad[%(M)s_DOF];
    %(m)s_model m;
    int i, rc;
    %(m)s_default_params(p);
    if (%(m)s_init(&m, p)) return 2;
    for (;;) {
        for (i = 0; i < %(NQ)s; ++i) if (scanf("%%lf", &q[i]) != 1) return 0;
        for (i = 0; i < %(M)s_DOF; ++i) if (scanf("%%lf", &u[i]) != 1) return 3;
        for (i = 0; i < %(M)s_INPUTS; ++i) if (scanf("%%lf", &tau[i]) != 1) return 3;
        for (i = 0; i < %(M)s_DOF; ++i) if (scanf("%%lf", &ad[i]) != 1) return 3;
        %(m)s_inverse_dynamics_derivatives(&m, q, u, ad, dq, du);
        for (i = 0; i < %(M)s_DOF * %(M)s_DOF; ++i) printf("%%.17g ", dq[i]);
        for (i = 0; i < %(M)s_DOF * %(M)s_DOF; ++i) printf("%%.17g ", du[i]);
        rc = %(m)s_forward_dynamics_derivatives(&m, q, u, tau, dq, du, dt);
        if (rc) return 4;
        for (i = 0; i < %(M)s_DOF * %(M)s_DOF; ++i) printf("%%.17g ", dq[i]);
        for (i = 0; i < %(M)s_DOF * %(M)s_DOF; ++i) printf("%%.17g ", du[i]);
        for (i = 0; i < %(M)s_DOF * %(M)s_INPUTS; ++i) printf("%%.17g ", dt[i]);
        printf("\n");
    }
}
"""


def check_derivatives(work, m, model, data, cases, joints, free):
    """`inverse_dynamics_derivatives` against Pinocchio's computeRNEADerivatives and
    `forward_dynamics_derivatives` against computeABADerivatives at the states `cases`, with
    the URDF's joint damping (`d v`, which Pinocchio's algorithms leave out) added to its
    inverse dynamics and taken from its torques; the worst relative errors of each."""
    drv = os.path.join(work, "derivatives.c")
    open(drv, "w").write(DERIVATIVES % sizes(m, free))
    exe = os.path.join(work, "derivatives")
    subprocess.run(["gcc", "-O1", "-std=c99", "-I", os.path.join(work, "c"), drv,
                    os.path.join(work, "c", m + ".c"), "-lm", "-o", exe], check=True)
    nv = model.nv
    lines = []
    for th, v, tau, acc in cases:
        inputs = tau[6:] if free else tau
        lines.append(" ".join(f"{x:.17g}" for x in np.concatenate([th, v, inputs, acc])))
    res = subprocess.run([exe], input="\n".join(lines) + "\n", capture_output=True, text=True,
                         check=True)
    worst = {"d inverse": 0.0, "d forward": 0.0}
    # Relative to the largest entry of the function's matrices (one may vanish: a pendulum
    # without damping has no ∂τ/∂v).
    def rel(pairs):
        scale = max(1e-300, max(np.abs(b).max(initial=0.0) for _, b in pairs))
        return max(np.abs(a - b).max(initial=0.0) for a, b in pairs) / scale
    d = np.diag(model.damping)
    for (th, v, tau, acc), line in zip(cases, res.stdout.strip().split("\n")):
        x = np.array([float(t) for t in line.split()])
        blocks = [x[k * nv * nv:(k + 1) * nv * nv].reshape(nv, nv) for k in range(4)]
        dt = x[4 * nv * nv:].reshape(nv, -1)
        q = pin_configuration(model, joints, th, free)
        dtau_dq, dtau_dv, _ = pin.computeRNEADerivatives(model, data, q, v, acc)
        worst["d inverse"] = max(worst["d inverse"],
                                 rel([(blocks[0], dtau_dq), (blocks[1], dtau_dv + d)]))
        da_dq, da_dv, minv = pin.computeABADerivatives(model, data, q, v, tau - model.damping * v)
        minv = np.triu(minv) + np.triu(minv, 1).T
        # Our inputs are the joints' torques (a free joint has none).
        b = minv[:, 6:] if free else minv
        worst["d forward"] = max(worst["d forward"],
                                 rel([(blocks[2], da_dq), (blocks[3], da_dv - minv @ d), (dt, b)]))
    return worst


def sizes(m, free):
    """The drivers' substitutions: the model's prefixes and the length of q."""
    M = m.upper()
    # A free joint's random quaternion, made unit (the timing driver's states).
    normalize = ("{ double n = 0; for (int i = 3; i < 7; ++i) n += q[s][i] * q[s][i]; "
                 "for (int i = 3; i < 7; ++i) q[s][i] /= sqrt(n); }")
    return {"m": m, "M": M, "NQ": f"{M}_NQ" if free else f"{M}_DOF",
            "UNIT": "q[6] = 1.0;" if free else "", "NORMALIZE": normalize if free else ""}


def check_kinematics(work, m, model, data, states, base, free=False):
    """The task-space functions against Pinocchio at the states `(q_ours, q_pin, v)`: each
    output frame's placement, LOCAL_WORLD_ALIGNED Jacobian and classical acceleration at
    zero u_dot, the centre of mass, its Jacobian and the centroidal map. Returns the worst
    relative errors by quantity."""
    src = open(os.path.join(work, "c", m + ".c")).read()
    body = re.search(r"_frame_names\(int i\)\n\{\n    switch \(i\) \{\n(.*?)    default", src, re.S)
    names = re.findall(r'return "([^"]*)";', body.group(1))
    frames = []
    for n in names:
        hits = [f for f in range(model.nframes)
                if re.sub(r"\W", "_", model.frames[f].name, flags=re.ASCII) == n
                and model.frames[f].type == pin.FrameType.BODY]
        if len(hits) != 1:
            raise SystemExit(f"{base}: output frame {n} is no one Pinocchio body frame")
        frames.append(hits[0])
    drv = os.path.join(work, "kinematics.c")
    open(drv, "w").write(KINEMATICS % sizes(m, free))
    exe = os.path.join(work, "kinematics")
    subprocess.run(["gcc", "-O2", "-std=c99", "-I", os.path.join(work, "c"), drv,
                    os.path.join(work, "c", m + ".c"), "-lm", "-o", exe], check=True)
    nv = model.nv
    lines = [" ".join(f"{x:.17g}" for x in np.concatenate([th, v])) for th, _, v in states]
    # (`th` is our q: with a free joint Pinocchio's own first seven entries.)
    res = subprocess.run([exe], input="\n".join(lines) + "\n", capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f"{base}: kinematics driver exited {res.returncode}")
    worst = {k: 0.0 for k in ["placement", "frame Jacobian", "frame_kinematics", "J-dot u", "com",
                              "com Jacobian", "com_kinematics", "centroidal map"]}

    def err(key, ours, ref):
        # Pinocchio returns a one-column matrix as a vector.
        ref = np.reshape(ref, ours.shape)
        worst[key] = max(worst[key], np.abs(ours - ref).max() / max(1.0, np.abs(ref).max()))

    for (th, q, v), line in zip(states, res.stdout.strip().split("\n")):
        vals = np.array([float(x) for x in line.split()])
        pin.forwardKinematics(model, data, q, v, np.zeros(nv))
        pin.updateFramePlacements(model, data)
        at = 0
        for f in frames:
            R, o = vals[at:at + 9].reshape(3, 3), vals[at + 9:at + 12]
            at += 12
            J = vals[at:at + 6 * nv].reshape(6, nv)
            at += 6 * nv
            a = vals[at:at + 6]
            at += 6
            # frame_kinematics: the same placement and Jacobian in one pass.
            R1, o1 = vals[at:at + 9].reshape(3, 3), vals[at + 9:at + 12]
            at += 12
            J1 = vals[at:at + 6 * nv].reshape(6, nv)
            at += 6 * nv
            placement = np.concatenate([data.oMf[f].rotation.ravel(), data.oMf[f].translation])
            err("placement", np.concatenate([R.ravel(), o]), placement)
            err("frame_kinematics", np.concatenate([R1.ravel(), o1]), placement)
            acc = pin.getFrameClassicalAcceleration(model, data, f, pin.LOCAL_WORLD_ALIGNED)
            err("J-dot u", a, np.concatenate([acc.linear, acc.angular]))
            Jref = pin.computeFrameJacobian(model, data, q, f, pin.LOCAL_WORLD_ALIGNED)
            err("frame Jacobian", J, Jref)
            err("frame_kinematics", J1, Jref)
        c = vals[at:at + 3]
        Jc = vals[at + 3:at + 3 + 3 * nv].reshape(3, nv)
        A = vals[at + 3 + 3 * nv:at + 3 + 9 * nv].reshape(6, nv)
        c1 = vals[at + 3 + 9 * nv:at + 6 + 9 * nv]
        Jc1 = vals[at + 6 + 9 * nv:].reshape(3, nv)
        cref, Jcref = pin.centerOfMass(model, data, q), pin.jacobianCenterOfMass(model, data, q)
        err("com", c, cref)
        err("com Jacobian", Jc, Jcref)
        err("com_kinematics", c1, cref)
        err("com_kinematics", Jc1, Jcref)
        err("centroidal map", A, pin.computeCentroidalMap(model, data, q))
    print(f"{base}: {len(frames)} output frames ({', '.join(names)}) against Pinocchio: "
          + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    return worst


def time_kinematics(work, m, model, base, timer, runs, record, free=False):
    """Times the last output frame's placement and Jacobian, the centre of mass with its
    Jacobian and the centroidal map against Pinocchio's, alternating, the best of `runs`."""
    src = open(os.path.join(work, "c", m + ".c")).read()
    body = re.search(r"_frame_names\(int i\)\n\{\n    switch \(i\) \{\n(.*?)    default", src, re.S)
    last = re.findall(r'return "([^"]*)";', body.group(1))[-1]
    pin_name = [model.frames[f].name for f in range(model.nframes)
                if re.sub(r"\W", "_", model.frames[f].name, flags=re.ASCII) == last][0]
    drv = os.path.join(work, "kinematics_timing.c")
    open(drv, "w").write(KINEMATICS_TIMING % sizes(m, free))
    exe = os.path.join(work, "kinematics_timing")
    subprocess.run(["gcc", "-std=c99", *FLAGS, "-I", os.path.join(work, "c"), drv,
                    os.path.join(work, "c", m + ".c"), "-lm", "-o", exe], check=True)
    model_txt = os.path.join(work, "model.txt")
    model.saveToText(model_txt)
    ours, theirs = [float("inf")] * 3, [float("inf")] * 3
    for _ in range(runs):
        out = subprocess.run([exe], capture_output=True, text=True, check=True).stdout.split()
        ours = [min(a, float(b)) for a, b in zip(ours, out[:3])]
        out = subprocess.run([timer, model_txt, pin_name], capture_output=True, text=True,
                             check=True).stdout.split()
        theirs = [min(a, float(b)) for a, b in zip(theirs, out[:3])]
    record.update(kinematics=(ours, theirs))
    cells = [f"{o:.0f} / {t:.0f} ns = {o / t:.2f}" for o, t in zip(ours, theirs)]
    print(f"| {base} | {model.nv} | {last} | " + " | ".join(cells) + " |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("urdf", nargs="+")
    ap.add_argument("--states", type=int, default=200)
    ap.add_argument("--unicycle", default="target/debug/unicycle")
    ap.add_argument("--tol", type=float, default=1e-10)
    ap.add_argument("--tol-kinematics", type=float, default=1e-12,
                    help="the task-space functions' own bound (placements, Jacobians, centre of "
                         "mass, centroidal map)")
    ap.add_argument("--time", action="store_true")
    ap.add_argument("--runs", type=int, default=1, help="with --time: runs per timer, alternating (best of)")
    ap.add_argument("--time-kinematics", action="store_true",
                    help="also time the task-space functions of the last output frame against "
                         "Pinocchio's computeFrameJacobian, jacobianCenterOfMass and "
                         "computeCentroidalMap (benches/kinematics_timing.cpp)")
    ap.add_argument("--base", choices=["fixed", "free"], default="fixed",
                    help="free: a floating base, derived with --base free and compared with "
                         "Pinocchio's free-flyer model in its own layout (q with a quaternion)")
    ap.add_argument("--strip-mimic", action="store_true",
                    help="compare a robot with mimic joints as if each were its own joint "
                         "(where Pinocchio cannot build the mimic model)")
    ap.add_argument("--only", action="store_true",
                    help="generate forward and inverse dynamics only (M and C + G for the "
                         "comparison from the latter): a large robot's C compiles in seconds")
    args = ap.parse_args()
    timer = pinocchio_timer() if args.time else None
    args.kinematics_timer = pinocchio_timer("kinematics_timing.cpp") if args.time_kinematics else None
    bad = False
    for urdf in args.urdf:
        bad |= check(urdf, args, timer)
    sys.exit(1 if bad else 0)


# Floating-point contraction (fused multiply-add) explicit: g++ contracts by default, gcc in
# ISO C mode (-std=c99) does not, so the same -O3 would compile the two sides differently.
FLAGS = ["-O3", "-march=native", "-ffp-contract=fast", "-DNDEBUG"]

KINEMATICS_TIMING = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "%(m)s.h"
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
enum { S = 64, REPS = 2000, N = %(M)s_DOF, NQ = %(NQ)s, F = %(M)s_NFRAMES - 1 };
int main(void) {
    static double q[S][NQ], R[9], o[3], J[6 * N], c[3], Jc[3 * N], A[6 * N];
    double p[%(M)s_NPARAMS], sink = 0, best[3] = {1e30, 1e30, 1e30};
    %(m)s_model m;
    %(m)s_default_params(p);
    if (%(m)s_init(&m, p)) return 2;
    srand(3);
    for (int s = 0; s < S; ++s) {
        for (int i = 0; i < NQ; ++i) q[s][i] = 2.0 * rand() / RAND_MAX - 1.0;
        %(NORMALIZE)s
    }
    /* Every state is one the per-frame functions take (a unit quaternion). */
    for (int s = 0; s < S; ++s) if (%(m)s_frame_kinematics(&m, q[s], F, R, o, J)) return 3;
    for (int round = 0; round < 7; ++round) {
        double t0 = now();
        for (int r = 0; r < REPS; ++r) {
            sink += %(m)s_frame_kinematics(&m, q[r %% S], F, R, o, J);
            sink += J[0] + o[0];
        }
        double t1 = now();
        for (int r = 0; r < REPS; ++r) {
            %(m)s_com_kinematics(&m, q[r %% S], c, Jc);
            sink += c[0] + Jc[0];
        }
        double t2 = now();
        for (int r = 0; r < REPS; ++r) { %(m)s_centroidal_momentum_matrix(&m, q[r %% S], A); sink += A[0]; }
        double t3 = now();
        double d[3] = {t1 - t0, t2 - t1, t3 - t2};
        for (int k = 0; k < 3; ++k) if (d[k] / REPS < best[k]) best[k] = d[k] / REPS;
    }
    printf("%%.1f %%.1f %%.1f %%g\n", 1e9 * best[0], 1e9 * best[1], 1e9 * best[2], sink);
    return 0;
}
"""

TIMING = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "%(m)s.h"
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
enum { S = 64, REPS = 2000, N = %(M)s_DOF, NQ = %(NQ)s, I = %(M)s_INPUTS };
int main(void) {
    static double q[S][NQ], u[S][N], tau[S][I + 1], a[N], f[N];
    double p[%(M)s_NPARAMS], sink = 0, best_fd = 1e30, best_id = 1e30;
    %(m)s_model m;
    %(m)s_default_params(p);
    if (%(m)s_init(&m, p)) return 2;
    srand(3);
    for (int s = 0; s < S; ++s) {
        for (int i = 0; i < NQ; ++i) q[s][i] = 2.0 * rand() / RAND_MAX - 1.0;
        for (int i = 0; i < N; ++i) {
            u[s][i] = 2.0 * rand() / RAND_MAX - 1.0;
            if (i < I) tau[s][i] = 2.0 * rand() / RAND_MAX - 1.0;
        }
        %(NORMALIZE)s
    }
    for (int round = 0; round < 7; ++round) {
        double t0 = now();
        for (int r = 0; r < REPS; ++r) { %(m)s_forward_dynamics(&m, q[r %% S], u[r %% S], tau[r %% S], a); sink += a[0]; }
        double t1 = now();
        for (int r = 0; r < REPS; ++r) { %(m)s_inverse_dynamics(&m, q[r %% S], u[r %% S], tau[r %% S], f); sink += f[0]; }
        double t2 = now();
        if ((t1 - t0) / REPS < best_fd) best_fd = (t1 - t0) / REPS;
        if ((t2 - t1) / REPS < best_id) best_id = (t2 - t1) / REPS;
    }
    printf("%%.1f %%.1f %%g\n", 1e9 * best_fd, 1e9 * best_id, sink);
    return 0;
}
"""


def pinocchio_timer(source="pinocchio_timing.cpp"):
    """Compiles benches/pinocchio_timing.cpp (or another timer) once (header-only Pinocchio,
    a few minutes)."""
    import sysconfig
    prefix = os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix")
    exe = os.path.join(tempfile.mkdtemp(prefix="pinocchio-timing-"), "timing")
    src = os.path.join(os.path.dirname(os.path.abspath(__file__)), source)
    defines = ["-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
               "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12"]
    subprocess.run(["g++", "-std=c++17", *FLAGS, *defines, "-I", os.path.join(prefix, "include"),
                    "-I", os.path.join(prefix, "include", "eigen3"), src,
                    "-L", os.path.join(prefix, "lib"), "-lboost_serialization",
                    "-Wl,-rpath," + os.path.join(prefix, "lib"), "-o", exe], check=True)
    return exe


def run_measured(cmd):
    """Runs `cmd`; returns its exit code, its stderr and its peak resident memory in KB (GNU
    time's `%M`: the process' own; None without /usr/bin/time — a forked Python child's
    rusage would count the interpreter's pages too)."""
    timer = "/usr/bin/time" if os.path.exists("/usr/bin/time") else None
    full = [timer, "-f", "%M"] + cmd if timer else cmd
    p = subprocess.run(full, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err = p.stderr
    peak = None
    if timer and p.returncode == 0:
        lines = err.strip().splitlines()
        peak, err = int(lines[-1]), "\n".join(lines[:-1])
    return p.returncode, err, peak


def pin_configuration(model, joints, th, free):
    """Pinocchio's q of our q `th`: a continuous joint's angle as (cos, sin); with a free
    joint its seven entries as they are (the same layout)."""
    q = np.zeros(model.nq)
    off = 7 if free else 0
    q[:off] = th[:off]
    for k, (n, jm) in enumerate(joints):
        if jm.nq == 2:  # continuous: cos, sin
            q[jm.idx_q], q[jm.idx_q + 1] = np.cos(th[off + k]), np.sin(th[off + k])
        else:
            q[jm.idx_q] = th[off + k]
    return q


def check(path, args, timer, record=None):
    """Compares one robot; returns whether it failed. Fills `record` (a dict) with the derive
    time and memory, the worst errors and, timed, ns per call of ours and Pinocchio's."""
    record = {} if record is None else record
    bad_kinematics = False
    work = tempfile.mkdtemp(prefix="urdf-pinocchio-")
    mimic = "<mimic" in open(path).read()
    base = os.path.basename(path)
    urdf = path
    if mimic and getattr(args, "strip_mimic", False):
        # Pinocchio 4.1 cannot build some mimic models (TALOS full: "the parent joint of the
        # mimic joint is not in the kinematic tree"): both sides then take every joint as its
        # own (the mimic handling is compared on robots Pinocchio builds).
        text = re.sub(r"<mimic\b[^>]*/>", "", open(path).read())
        urdf = os.path.join(work, base)
        open(urdf, "w").write(text)
        mimic = False
    start = time.perf_counter()
    free = getattr(args, "base", "fixed") == "free"
    floating = ["--base", "free"] if free else []
    rc, err, peak_kb = run_measured([args.unicycle, "derive", urdf, *floating, "--emit", "c",
                                     "--out", work])
    derive_s = time.perf_counter() - start
    if rc != 0:
        print(f"{base}: unicycle derive failed:\n{err}")
        return True
    record.update(derive_s=derive_s, derive_mb=peak_kb / 1024 if peak_kb else float("nan"))
    only = getattr(args, "only", None)
    if only:
        # The same model with forward and inverse dynamics only: its C compiles in seconds
        # where the whole API (the mass matrix's O(N^3) Jacobians) takes gcc half an hour.
        work = tempfile.mkdtemp(prefix="urdf-pinocchio-only-")
        rc, err, _ = run_measured([args.unicycle, "derive", urdf, *floating, "--emit", "c", "--only",
                                   "forward_dynamics,inverse_dynamics", "--out", work])
        if rc != 0:
            print(f"{base}: unicycle derive --only failed:\n{err}")
            return True
    header = [f for f in os.listdir(os.path.join(work, "c")) if f.endswith(".h") and "_f32" not in f][0]
    m = header[:-2]
    drv = os.path.join(work, "driver.c")
    open(drv, "w").write(DRIVER % sizes(m, free))
    exe = os.path.join(work, "driver")
    subprocess.run(["gcc", "-O2", "-std=c99", *(["-DFROM_INVERSE_DYNAMICS"] if only else []),
                    "-I", os.path.join(work, "c"), drv,
                    os.path.join(work, "c", m + ".c"), "-lm", "-o", exe], check=True)
    h = open(os.path.join(work, "c", header)).read()
    ours = re.search(r"Coordinates: ([^.]*)\.", h).group(1).split(", ")

    if free:
        model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer(), mimic=mimic)
    else:
        model = pin.buildModelFromUrdf(urdf, mimic=True) if mimic else pin.buildModelFromUrdf(urdf)
    data = model.createData()
    # Our coordinates are the movable joints in Pinocchio's order; mimic joints have no
    # coordinate of their own (nv 0). A free joint's seven come first (`base_x` ... `base_qw`,
    # Pinocchio's root_joint), in the same layout.
    first = 2 if free else 1
    joints = [(model.names[j], model.joints[j]) for j in range(first, model.njoints)
              if model.joints[j].nv > 0]
    if free:
        ours = ours[7:]
    # The same coordinates in the same order (the tool follows Pinocchio's), named as the
    # tool spells names (a character other than a letter, digit or `_` becomes `_`).
    if ours != [re.sub(r"\W", "_", n, flags=re.ASCII) for n, _ in joints]:
        print(f"{base}: coordinate order differs: ours {ours}, Pinocchio {[n for n, _ in joints]}")
        return True
    rng = np.random.default_rng(7)
    lines, cases = [], []
    nv = model.nv
    # Our q: with a free joint a position and a random unit quaternion, then the angles.
    nth = nv + 1 if free else nv
    for _ in range(args.states):
        th = rng.uniform(-np.pi, np.pi, nth)
        if free:
            quat = rng.normal(size=4)
            th[3:7] = quat / np.linalg.norm(quat)
        v = rng.uniform(-2.0, 2.0, nv)
        tau = rng.uniform(-5.0, 5.0, nv)
        acc = rng.uniform(-5.0, 5.0, nv)
        # A free joint has no input: its six generalized forces are zero.
        inputs = tau[6:] if free else tau
        if free:
            tau[:6] = 0.0
        cases.append((th, v, tau, acc))
        lines.append(" ".join(f"{x:.17g}" for x in np.concatenate([th, v, inputs, acc])))
    res = subprocess.run([exe], input="\n".join(lines) + "\n", capture_output=True, text=True, check=True)
    worst = {"M": 0.0, "C+G": 0.0, "forward dynamics": 0.0, "inverse dynamics": 0.0}
    for (th, v, tau, acc), line in zip(cases, res.stdout.strip().split("\n")):
        vals = line.split()
        mm = np.array([float(x) for x in vals[: nv * nv]]).reshape(nv, nv)
        bias = np.array([float(x) for x in vals[nv * nv: nv * nv + nv]])
        rc = int(vals[nv * nv + nv])
        fd = np.array([float(x) for x in vals[nv * nv + nv + 1: nv * nv + 2 * nv + 1]])
        inv = np.array([float(x) for x in vals[nv * nv + 2 * nv + 1: nv * nv + 3 * nv + 1]])
        mom = np.array([float(x) for x in vals[nv * nv + 3 * nv + 1:]])
        q = pin_configuration(model, joints, th, free)
        mp = pin.crba(model, data, q)
        mp = np.triu(mp) + np.triu(mp, 1).T
        damping = model.damping * v
        b = pin.rnea(model, data, q, v, np.zeros(nv)) + damping
        if mimic:
            a = np.linalg.solve(mp, tau - b)
        else:
            a = pin.aba(model, data, q, v, tau - damping)
        assert rc == 0, f"forward dynamics returned {rc}"
        worst["M"] = max(worst["M"], np.abs(mm - mp).max() / max(1e-300, np.abs(mp).max()))
        worst["C+G"] = max(worst["C+G"], np.abs(bias - b).max() / max(1e-300, np.abs(b).max()))
        worst["forward dynamics"] = max(worst["forward dynamics"], np.abs(fd - a).max() / max(1e-300, np.abs(a).max()))
        # M u̇ + C + G with the damping in C, as the generated inverse dynamics has it.
        want = pin.rnea(model, data, q, v, acc) + damping
        worst["inverse dynamics"] = max(worst["inverse dynamics"], np.abs(inv - want).max() / max(1e-300, np.abs(want).max()))
        if not only:
            # The generalized momentum M v (crba's M).
            pm = mp @ v
            worst["momentum"] = max(worst.get("momentum", 0.0), np.abs(mom - pm).max() / max(1e-300, np.abs(pm).max()))
    if not only and not mimic:
        worst.update(check_derivatives(work, m, model, data, cases, joints, free))
    if not only:
        states = []
        for th, v, _, _ in cases:
            states.append((th, pin_configuration(model, joints, th, free), v))
        kinematics = check_kinematics(work, m, model, data, states, base, free)
        worst.update(kinematics)
        tol_k = getattr(args, "tol_kinematics", 1e-12)
        if max(kinematics.values()) > tol_k:
            print(f"{base}: task-space kinematics beyond {tol_k:g}")
            bad_kinematics = True
        ktimer = getattr(args, "kinematics_timer", None)
        if ktimer and not mimic:
            time_kinematics(work, m, model, base, ktimer, getattr(args, "runs", 1), record, free)
    record.update(nv=nv, worst=max(worst.values()))
    print(f"{base}: {nv} joints, {args.states} random states against Pinocchio {pin.__version__}: "
          + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    if timer and mimic:
        print(f"{base}: timing skipped (a mimic model is compared, not timed)")
    elif timer:
        tdrv = os.path.join(work, "timing.c")
        open(tdrv, "w").write(TIMING % sizes(m, free))
        texe = os.path.join(work, "timing")
        subprocess.run(["gcc", "-std=c99", *FLAGS, "-I", os.path.join(work, "c"), tdrv,
                        os.path.join(work, "c", m + ".c"), "-lm", "-o", texe], check=True)
        model_txt = os.path.join(work, "model.txt")
        model.saveToText(model_txt)
        # Each timer `runs` times, alternating, the best of each: a burst of load on a shared
        # machine then spoils one run of both, not the ratio.
        fd = inv = aba = rnea = float("inf")
        for _ in range(getattr(args, "runs", 1)):
            out = subprocess.run([texe], capture_output=True, text=True, check=True).stdout.split()
            fd, inv = min(fd, float(out[0])), min(inv, float(out[1]))
            out = subprocess.run([timer, model_txt], capture_output=True, text=True,
                                 check=True).stdout.split()
            aba, rnea = min(aba, float(out[0])), min(rnea, float(out[1]))
        record.update(fd=fd, inv=inv, aba=aba, rnea=rnea)
        print(f"| {base} | {nv} | {derive_s:.2f} s | {fd:.0f} / {aba:.0f} ns = {fd / aba:.2f} "
              f"| {inv:.0f} / {rnea:.0f} ns = {inv / rnea:.2f} | {max(worst.values()):.0e} |")
    return max(worst.values()) > args.tol or bad_kinematics


if __name__ == "__main__":
    main()
