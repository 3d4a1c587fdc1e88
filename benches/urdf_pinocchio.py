#!/usr/bin/env python3
"""A URDF robot's generated C against Pinocchio: M (crba), the bias C + G (rnea at zero
acceleration, plus the URDF's joint damping, which Pinocchio's algorithms leave out) and the
forward dynamics (aba), at random states. Usage:

    urdf_pinocchio.py ROBOT.urdf [--states 200] [--unicycle target/debug/unicycle] [--tol 1e-10]

Derives the robot with `unicycle derive ROBOT.urdf --emit c`, compiles the generated C with a
small driver (gcc -O2), and prints the worst relative errors; exits 1 above the tolerance.
Pinocchio is a benchmark and test dependency only: `pip install pin`. Mimic joints are
dropped from the file first (Pinocchio then takes them as joints of their own, and so does
this tool).
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

import numpy as np
import pinocchio as pin

DRIVER = r"""
#include <stdio.h>
#include "%(m)s.h"
int main(void) {
    double p[%(M)s_NPARAMS], q[%(M)s_DOF], u[%(M)s_DOF], tau[%(M)s_INPUTS + 1];
    double mm[%(M)s_DOF * %(M)s_DOF], c[%(M)s_DOF], g[%(M)s_DOF], a[%(M)s_DOF];
    %(m)s_model m;
    int i, rc;
    %(m)s_default_params(p);
    if (%(m)s_init(&m, p)) return 2;
    for (;;) {
        for (i = 0; i < %(M)s_DOF; ++i) if (scanf("%%lf", &q[i]) != 1) return 0;
        for (i = 0; i < %(M)s_DOF; ++i) if (scanf("%%lf", &u[i]) != 1) return 3;
        for (i = 0; i < %(M)s_INPUTS; ++i) if (scanf("%%lf", &tau[i]) != 1) return 3;
        %(m)s_mass_matrix(&m, q, mm);
        %(m)s_coriolis(&m, q, u, c);
        %(m)s_gravity(&m, q, g);
        rc = %(m)s_forward_dynamics(&m, q, u, tau, a);
        for (i = 0; i < %(M)s_DOF * %(M)s_DOF; ++i) printf("%%.17g ", mm[i]);
        for (i = 0; i < %(M)s_DOF; ++i) printf("%%.17g ", c[i] + g[i]);
        printf("%%d", rc);
        for (i = 0; i < %(M)s_DOF; ++i) printf(" %%.17g", a[i]);
        printf("\n");
    }
}
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("urdf")
    ap.add_argument("--states", type=int, default=200)
    ap.add_argument("--unicycle", default="target/debug/unicycle")
    ap.add_argument("--tol", type=float, default=1e-10)
    args = ap.parse_args()
    work = tempfile.mkdtemp(prefix="urdf-pinocchio-")
    text = open(args.urdf).read()
    stripped = re.sub(r"<mimic[^>]*/>", "", text)
    base = os.path.basename(args.urdf)
    urdf = os.path.join(work, base)
    open(urdf, "w").write(stripped)
    out = subprocess.run([args.unicycle, "derive", urdf, "--emit", "c", "--out", work],
                         capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"unicycle derive failed:\n{out.stderr}")
    header = [f for f in os.listdir(os.path.join(work, "c")) if f.endswith(".h") and "_f32" not in f][0]
    m = header[:-2]
    drv = os.path.join(work, "driver.c")
    open(drv, "w").write(DRIVER % {"m": m, "M": m.upper()})
    exe = os.path.join(work, "driver")
    subprocess.run(["gcc", "-O2", "-std=c99", "-I", os.path.join(work, "c"), drv,
                    os.path.join(work, "c", m + ".c"), "-lm", "-o", exe], check=True)
    h = open(os.path.join(work, "c", header)).read()
    ours = re.search(r"Coordinates: ([^.]*)\.", h).group(1).split(", ")

    model = pin.buildModelFromUrdf(urdf)
    data = model.createData()
    # Our coordinates: the movable joints, depth-first (Pinocchio's order); map by name.
    joints = [(model.names[j], model.joints[j]) for j in range(1, model.njoints)]
    # The same coordinates in the same order (the tool follows Pinocchio's).
    if ours != [n for n, _ in joints]:
        sys.exit(f"coordinate order differs: ours {ours}, Pinocchio {[n for n, _ in joints]}")
    rng = np.random.default_rng(7)
    lines, cases = [], []
    nv = model.nv
    for _ in range(args.states):
        th = rng.uniform(-np.pi, np.pi, nv)
        v = rng.uniform(-2.0, 2.0, nv)
        tau = rng.uniform(-5.0, 5.0, nv)
        cases.append((th, v, tau))
        lines.append(" ".join(f"{x:.17g}" for x in np.concatenate([th, v, tau])))
    res = subprocess.run([exe], input="\n".join(lines) + "\n", capture_output=True, text=True, check=True)
    worst = {"M": 0.0, "C+G": 0.0, "forward dynamics": 0.0}
    for (th, v, tau), line in zip(cases, res.stdout.strip().split("\n")):
        vals = line.split()
        mm = np.array([float(x) for x in vals[: nv * nv]]).reshape(nv, nv)
        bias = np.array([float(x) for x in vals[nv * nv: nv * nv + nv]])
        rc = int(vals[nv * nv + nv])
        acc = np.array([float(x) for x in vals[nv * nv + nv + 1:]])
        q = np.zeros(model.nq)
        for k, (n, jm) in enumerate(joints):
            if jm.nq == 2:  # continuous: cos, sin
                q[jm.idx_q], q[jm.idx_q + 1] = np.cos(th[k]), np.sin(th[k])
            else:
                q[jm.idx_q] = th[k]
        mp = pin.crba(model, data, q)
        mp = np.triu(mp) + np.triu(mp, 1).T
        damping = model.damping * v
        b = pin.rnea(model, data, q, v, np.zeros(nv)) + damping
        a = pin.aba(model, data, q, v, tau - damping)
        assert rc == 0, f"forward dynamics returned {rc}"
        worst["M"] = max(worst["M"], np.abs(mm - mp).max() / max(1e-300, np.abs(mp).max()))
        worst["C+G"] = max(worst["C+G"], np.abs(bias - b).max() / max(1e-300, np.abs(b).max()))
        worst["forward dynamics"] = max(worst["forward dynamics"], np.abs(acc - a).max() / max(1e-300, np.abs(a).max()))
    print(f"{base}: {nv} joints, {args.states} random states against Pinocchio {pin.__version__}: "
          + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    if max(worst.values()) > args.tol:
        sys.exit(1)


if __name__ == "__main__":
    main()
