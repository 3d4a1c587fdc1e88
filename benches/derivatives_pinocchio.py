#!/usr/bin/env python3
"""The generated derivatives of the dynamics against Pinocchio's, in one run (issue 37's
benchmark): `forward_dynamics_derivatives` against `computeABADerivatives` and
`inverse_dynamics_derivatives` against `computeRNEADerivatives`, on URDF robots and on the
fixed-base chains of benches/chains_pinocchio.py (planar and spatial, N links).

Each model is derived with `unicycle derive M.urdf --emit c,rust --only
forward_dynamics_derivatives,inverse_dynamics_derivatives`, checked against Pinocchio at random
states (benches/urdf_pinocchio.py's comparison: the URDF's joint damping added to Pinocchio's),
compiled with gcc -O3 -march=native and timed against Pinocchio's C++ (header-only from the pip
package, the same flags; benches/derivatives_timing.cpp), each side `--runs` times alternating,
the best of each. Prints a Markdown table: operations, ns per call, the ratio to Pinocchio, C
lines, gcc seconds and the worst relative error; `--csv FILE` writes the rows, `--svg FILE` plots
the chains' times against N. Usage:

    derivatives_pinocchio.py [URDF[:free]...] [--chains 2,4,8,16,32] [--kinds planar,spatial]
                             [--runs 3] [--unicycle target/release/unicycle] [--csv FILE]
                             [--svg FILE]
"""
import argparse
import csv
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import chains_pinocchio  # noqa: E402  (the chains)
import urdf_pinocchio  # noqa: E402  (the comparison, the drivers' substitutions, the timer build)

TIMING = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "%(m)s.h"
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
enum { S = 64, N = %(M)s_DOF, NQ = %(NQ)s, I = %(M)s_INPUTS };
static double q[S][NQ], u[S][N], tau[S][I + 1], dq[N * N], du[N * N], dt[N * (I + 1)];
int main(int argc, char **argv) {
    double p[%(M)s_NPARAMS], sink = 0, best_fd = 1e30, best_id = 1e30;
    int reps = argc > 1 ? atoi(argv[1]) : 500;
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
        for (int r = 0; r < reps; ++r) {
            if (%(m)s_forward_dynamics_derivatives(&m, q[r %% S], u[r %% S], tau[r %% S], dq, du, dt)) return 4;
            sink += dq[0] + du[0] + dt[0];
        }
        double t1 = now();
        for (int r = 0; r < reps; ++r) {
            %(m)s_inverse_dynamics_derivatives(&m, q[r %% S], u[r %% S], tau[r %% S], dq, du);
            sink += dq[0] + du[0];
        }
        double t2 = now();
        if ((t1 - t0) / reps < best_fd) best_fd = (t1 - t0) / reps;
        if ((t2 - t1) / reps < best_id) best_id = (t2 - t1) / reps;
    }
    printf("%%.1f %%.1f %%g\n", 1e9 * best_fd, 1e9 * best_id, sink);
    return 0;
}
"""

ROWS = "forward_dynamics_derivatives,inverse_dynamics_derivatives"


def operations(header, row, rust=""):
    """The operation count the header's comment gives for a row ("...: N operations"), else
    the Rust module's list of counts (a row printed without a choice to note)."""
    want = row.replace("_derivatives", "")
    for comment in re.findall(r"/\*(.*?)\*/", header, re.S):
        if comment.strip().startswith(f"The derivatives of {want} at"):
            m = re.search(r"(\d+) operations", comment)
            if m:
                return int(m.group(1))
    m = re.search(rf"`{row}`: (\d+) operations", rust)
    return int(m.group(1)) if m else None


def one(path, free, args, timer, label):
    """Derives, checks and times one model; returns its table row (a dict)."""
    work = tempfile.mkdtemp(prefix="derivatives-pinocchio-")
    floating = ["--base", "free"] if free else []
    start = time.perf_counter()
    subprocess.run([args.unicycle, "derive", path, *floating, "--emit", "c,rust", "--only", ROWS,
                    "--out", work], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    derive_s = time.perf_counter() - start
    cdir = os.path.join(work, "c")
    header = [f for f in os.listdir(cdir) if f.endswith(".h") and "_f32" not in f][0]
    m = header[:-2]
    h = open(os.path.join(cdir, header)).read()
    rust = open(os.path.join(work, "rust", m + ".rs")).read()
    src = os.path.join(cdir, m + ".c")
    lines = sum(1 for _ in open(src))
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer()) if free else pin.buildModelFromUrdf(path)
    data = model.createData()
    first = 2 if free else 1
    joints = [(model.names[j], model.joints[j]) for j in range(first, model.njoints)
              if model.joints[j].nv > 0]
    rng = np.random.default_rng(7)
    cases = []
    nv = model.nv
    for _ in range(args.states):
        th = rng.uniform(-np.pi, np.pi, nv + (1 if free else 0))
        if free:
            quat = rng.normal(size=4)
            th[3:7] = quat / np.linalg.norm(quat)
        v = rng.uniform(-2.0, 2.0, nv)
        tau = rng.uniform(-5.0, 5.0, nv)
        if free:
            tau[:6] = 0.0
        cases.append((th, v, tau, rng.uniform(-5.0, 5.0, nv)))
    worst = urdf_pinocchio.check_derivatives(work, m, model, data, cases, joints, free)
    drv = os.path.join(work, "timing.c")
    open(drv, "w").write(TIMING % urdf_pinocchio.sizes(m, free))
    exe = os.path.join(work, "timing")
    start = time.perf_counter()
    subprocess.run(["gcc", "-std=c99", *urdf_pinocchio.FLAGS, "-I", cdir, drv, src, "-lm", "-o", exe],
                   check=True)
    gcc_s = time.perf_counter() - start
    model_txt = os.path.join(work, "model.txt")
    model.saveToText(model_txt)
    reps = str(max(20, 20000 // max(1, nv * nv)))
    fd = inv = aba = rnea = float("inf")
    for _ in range(args.runs):
        out = subprocess.run([exe, reps], capture_output=True, text=True, check=True).stdout.split()
        fd, inv = min(fd, float(out[0])), min(inv, float(out[1]))
        out = subprocess.run([timer, model_txt, reps], capture_output=True, text=True,
                             check=True).stdout.split()
        aba, rnea = min(aba, float(out[0])), min(rnea, float(out[1]))
    return {"model": label, "nv": nv, "derive_s": derive_s, "gcc_s": gcc_s, "c_lines": lines,
            "fd_ops": operations(h, "forward_dynamics_derivatives", rust),
            "id_ops": operations(h, "inverse_dynamics_derivatives", rust),
            "fd_ns": fd, "aba_derivatives_ns": aba, "id_ns": inv, "rnea_derivatives_ns": rnea,
            "worst": max(worst.values())}


# The plot's lines: ours solid, Pinocchio's dashed.
SERIES = [("fd_ns", "ours: forward derivatives", "#1f77b4", ""),
          ("aba_derivatives_ns", "computeABADerivatives", "#1f77b4", "6,4"),
          ("id_ns", "ours: inverse derivatives", "#d62728", ""),
          ("rnea_derivatives_ns", "computeRNEADerivatives", "#d62728", "6,4")]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("urdfs", nargs="*", help="URDF robots; ROBOT.urdf:free for a floating base")
    ap.add_argument("--chains", default="", help="chain sizes, e.g. 2,4,8,16,32")
    ap.add_argument("--kinds", default="planar,spatial")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--states", type=int, default=20)
    ap.add_argument("--unicycle", default="target/release/unicycle")
    ap.add_argument("--csv")
    ap.add_argument("--svg", help="plot the chains' times against N (log-log) into this file")
    args = ap.parse_args()
    targets = []
    for u in args.urdfs:
        path, _, base = u.partition(":")
        # Ours couples a mimic joint to its leader (one coordinate), Pinocchio's model from the
        # same file keeps both: say so before any work rather than fail in the comparison.
        if re.search(r"<mimic\b", open(path).read()):
            sys.exit(f"{path}: has <mimic> joints, which Pinocchio's model leaves uncoupled, so "
                     f"the two would not compare; remove the tags first "
                     f"(sed '/<mimic/d' {path} > nomimic.urdf)")
        targets.append((path, base == "free", os.path.basename(path) + (" (free)" if base == "free" else ""),
                        None))
    timer = urdf_pinocchio.pinocchio_timer("derivatives_timing.cpp")
    work = tempfile.mkdtemp(prefix="derivatives-chains-")
    for kind in [k for k in args.kinds.split(",") if k]:
        for n in [int(x) for x in args.chains.split(",") if x]:
            path = os.path.join(work, f"chain_{kind}_{n}.urdf")
            open(path, "w").write(chains_pinocchio.chain_urdf(n, kind))
            targets.append((path, False, f"{kind} chain {n}", (kind, n)))
    rows = []
    print("| model | joints | forward: operations | ns / Pinocchio's ns | inverse: operations "
          "| ns / Pinocchio's ns | C lines | gcc -O3 | worst error |")
    print("|---|---|---|---|---|---|---|---|---|")
    chains = []
    for path, free, label, chain in targets:
        r = one(path, free, args, timer, label)
        rows.append(r)
        if chain:
            chains.append(dict(r, kind=chain[0], n=chain[1]))
        print(f"| {label} | {r['nv']} | {r['fd_ops']} | {r['fd_ns']:.0f} / {r['aba_derivatives_ns']:.0f} = "
              f"{r['fd_ns'] / r['aba_derivatives_ns']:.2f} | {r['id_ops']} | {r['id_ns']:.0f} / "
              f"{r['rnea_derivatives_ns']:.0f} = {r['id_ns'] / r['rnea_derivatives_ns']:.2f} | "
              f"{r['c_lines']} | {r['gcc_s']:.1f} s | {r['worst']:.0e} |", flush=True)
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    if args.svg and chains:
        chains_pinocchio.svg(chains, sorted({r["kind"] for r in chains}), args.svg, SERIES)


if __name__ == "__main__":
    main()
