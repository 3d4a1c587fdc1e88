#!/usr/bin/env python3
"""Our generated forward and inverse dynamics against the generated peers, in one alternating
run, on the same serial chain:

- "Pinocchio-CasADi": Pinocchio's own `aba` and `rnea` evaluated on `casadi::SX`
  (`pinocchio/autodiff/casadi.hpp`) and printed by `casadi::CodeGenerator`
  (benches/peers/pinocchio_casadi.cpp, built once from the pip packages' headers);
- "urdf2casadi": its `get_forward_dynamics_aba` and `get_inverse_dynamics_rnea`, printed by
  CasADi's code generator;
(Pinocchio's library itself is timed by benches/urdf_pinocchio.py.)

urdf2casadi takes one chain from a root link to a tip, so each robot is cut to the chain from
its root to `--tip` (default: the end of its longest chain) and all three take that file.
Every function is checked against Pinocchio's `aba` and `rnea` at random states before it is
timed (ours with the URDF's joint dampers, which Pinocchio and the peers leave out: a few
operations more for ours). Per function: operations (ours: the generated header's count; CasADi's: its
instructions that compute), ns per call (gcc -O3 -march=native, best of --runs alternating
rounds, in each of three executables that link the same object files in other orders), the C
file's size and gcc's compile time.

Needs `pip install pin casadi urdf2casadi` in the Python that runs it.

    python benches/peers.py --unicycle target/release/unicycle [URDF[:TIP] ...] [--chains 8,16,32]
"""
import argparse
import os
import re
import subprocess
import sys
import sysconfig
import tempfile
import time
import xml.etree.ElementTree as ET

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
FLAGS = ["-O3", "-march=native"]


def chain_urdf(path, tip, out):
    """The URDF cut to the chain from its root link to `tip` (default: the end of the longest
    chain), written to `out`; returns (root, tip)."""
    tree = ET.parse(path)
    robot = tree.getroot()
    joints = [j for j in robot.findall("joint")]
    parent_of = {j.find("child").get("link"): j for j in joints}
    children = {j.find("parent").get("link") for j in joints}
    links = [l.get("name") for l in robot.findall("link")]
    root = next(l for l in links if l not in parent_of)

    def depth(link):
        d = 0
        while link in parent_of:
            link = parent_of[link].find("parent").get("link")
            d += 1
        return d

    if tip is None:
        leaves = [l for l in links if l not in children]
        tip = max(leaves, key=lambda l: (depth(l), -links.index(l)))
    keep_links, keep_joints = {tip}, set()
    link = tip
    while link in parent_of:
        j = parent_of[link]
        keep_joints.add(j.get("name"))
        link = j.find("parent").get("link")
        keep_links.add(link)
    for el in list(robot):
        if el.tag == "link" and el.get("name") not in keep_links:
            robot.remove(el)
        elif el.tag == "joint" and el.get("name") not in keep_joints:
            robot.remove(el)
        elif el.tag in ("transmission", "gazebo"):
            robot.remove(el)
    for j in robot.findall("joint"):
        for m in j.findall("mimic"):
            j.remove(m)
    tree.write(out)
    return root, tip


def pc_generator(work):
    """Builds benches/peers/pinocchio_casadi.cpp once (a minute or two)."""
    purelib = sysconfig.get_paths()["purelib"]
    prefix = os.path.join(purelib, "cmeel.prefix")
    casadi_dir = os.path.join(purelib, "casadi")
    exe = os.path.join(work, "pinocchio_casadi")
    defines = ["-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
               "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12"]
    subprocess.run(["g++", "-std=c++17", "-O1", *defines,
                    "-I", os.path.join(prefix, "include"),
                    "-I", os.path.join(prefix, "include", "eigen3"),
                    "-I", os.path.join(casadi_dir, "include"),
                    os.path.join(HERE, "peers", "pinocchio_casadi.cpp"), "-o", exe,
                    "-L", casadi_dir, "-lcasadi", "-L", os.path.join(prefix, "lib"),
                    "-lboost_serialization", "-Wl,-rpath," + casadi_dir,
                    "-Wl,-rpath," + os.path.join(prefix, "lib")], check=True)
    return exe


def casadi_operations(f):
    import casadi
    skip = {casadi.OP_INPUT, casadi.OP_OUTPUT, casadi.OP_CONST, casadi.OP_PARAMETER}
    return sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) not in skip)


def compile_time(c_file, work):
    t0 = time.perf_counter()
    subprocess.run(["gcc", "-std=c99", *FLAGS, "-c", c_file, "-o",
                    os.path.join(work, os.path.basename(c_file) + ".o")], check=True)
    return time.perf_counter() - t0


DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "%(m)s.h"
typedef long long int casadi_int;
#define PEER(f) \
  int f(const double **arg, double **res, casadi_int *iw, double *w, int mem); \
  int f##_work(casadi_int *a, casadi_int *r, casadi_int *i, casadi_int *w);
PEER(pc_aba) PEER(pc_rnea) PEER(u2c_aba) PEER(u2c_rnea)
#define NV %(nv)d
#define STATES 64
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec * 1e9 + t.tv_nsec; }
static double Q[STATES][NV], V[STATES][NV], T[STATES][NV], OUT[NV], SINK;
static double w_buf[1 << 16]; static casadi_int iw_buf[1 << 12];
typedef int (*peer_fn)(const double **, double **, casadi_int *, double *, int);
static double time_peer(peer_fn f) {
  double best = 1e30;
  for (int round = 0; round < 7; round++) {
    double t0 = now();
    for (int k = 0; k < STATES; k++) {
      const double *arg[3] = {Q[k], V[k], T[k]}; double *res[1] = {OUT};
      f(arg, res, iw_buf, w_buf, 0); SINK += OUT[0];
    }
    double t = (now() - t0) / STATES; if (t < best) best = t;
  }
  return best;
}
int main(void) {
  double p[%(M)s_NPARAMS]; %(m)s_model m; %(m)s_default_params(p);
  if (%(m)s_init(&m, p) != 0) return 1;
  for (int k = 0; k < STATES; k++)
    for (int i = 0; i < NV; i++)
      if (scanf("%%lf %%lf %%lf", &Q[k][i], &V[k][i], &T[k][i]) != 3) return 2;
  /* Check: every function's value at the first state, printed for the script. */
  const double *arg[3] = {Q[0], V[0], T[0]}; double *res[1] = {OUT};
  %(m)s_forward_dynamics(&m, Q[0], V[0], T[0], OUT); for (int i = 0; i < NV; i++) printf("%%.17g ", OUT[i]); printf("\n");
  %(m)s_inverse_dynamics(&m, Q[0], V[0], T[0], OUT); for (int i = 0; i < NV; i++) printf("%%.17g ", OUT[i]); printf("\n");
  peer_fn fs[4] = {pc_aba, pc_rnea, u2c_aba, u2c_rnea};
  for (int f = 0; f < 4; f++) { fs[f](arg, res, iw_buf, w_buf, 0); for (int i = 0; i < NV; i++) printf("%%.17g ", OUT[i]); printf("\n"); }
  double best[6]; for (int f = 0; f < 6; f++) best[f] = 1e30;
  for (int run = 0; run < %(runs)d; run++) {
    double t[6];
    for (int f = 0; f < 2; f++) {
      double b = 1e30;
      for (int round = 0; round < 7; round++) {
        double t0 = now();
        for (int k = 0; k < STATES; k++) {
          if (f == 0) %(m)s_forward_dynamics(&m, Q[k], V[k], T[k], OUT);
          else %(m)s_inverse_dynamics(&m, Q[k], V[k], T[k], OUT);
          SINK += OUT[0];
        }
        double x = (now() - t0) / STATES; if (x < b) b = x;
      }
      t[f] = b;
    }
    for (int f = 0; f < 4; f++) t[2 + f] = time_peer(fs[f]);
    for (int f = 0; f < 6; f++) if (t[f] < best[f]) best[f] = t[f];
  }
  for (int f = 0; f < 6; f++) printf("%%.1f ", best[f]);
  printf("\n");
  return SINK == 12345.678 ? 3 : 0;
}
"""


def our_operations(header, what):
    text = open(header).read()
    m = re.search(what + r"[^*]*?(\d+) operations", text, re.S)
    return int(m.group(1)) if m else None


def run(path, tip, args, generator, work):
    import casadi
    import pinocchio as pin
    from urdf2casadi import urdfparser as u2c

    name = os.path.splitext(os.path.basename(path))[0]
    chain = os.path.join(work, "chain.urdf")
    root, tip = chain_urdf(path, tip, chain)
    # Ours.
    t0 = time.perf_counter()
    subprocess.run([args.unicycle, "derive", chain, "--emit", "c", "--only",
                    "forward_dynamics,inverse_dynamics", "--out", work], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    derive = time.perf_counter() - t0
    c_dir = os.path.join(work, "c")
    ours_c = next(os.path.join(c_dir, f) for f in sorted(os.listdir(c_dir))
                  if f.endswith(".c") and not f.endswith("_f32.c"))
    m = os.path.basename(ours_c)[:-2]
    header = os.path.join(c_dir, m + ".h")
    ours_ops = (our_operations(header, "accelerations u_dot from"),
                our_operations(header, "Inverse dynamics"))
    # Pinocchio-CasADi.
    model = pin.buildModelFromUrdf(chain)
    if model.nq != model.nv:
        print(f"{name}: a joint with nq != nv (continuous): not compared", file=sys.stderr)
        return None
    model_txt = os.path.join(work, "model.txt")
    model.saveToText(model_txt)
    out = subprocess.run([generator, model_txt, work], capture_output=True, text=True,
                         check=True).stdout.split()
    pc_ops = (int(out[out.index("aba") + 1]), int(out[out.index("rnea") + 1]))
    pc_c = os.path.join(work, "peer_pc.c")
    # urdf2casadi.
    parser = u2c.URDFparser()
    parser.from_file(chain)
    g = [0.0, 0.0, -9.81]
    fd = parser.get_forward_dynamics_aba(root, tip, gravity=g)
    idyn = parser.get_inverse_dynamics_rnea(root, tip, gravity=g)
    nv = model.nv
    q, v, x = (casadi.SX.sym(s, nv) for s in ("q", "v", "x"))
    u2c_aba = casadi.Function("u2c_aba", [q, v, x], [fd(q, v, x)])
    u2c_rnea = casadi.Function("u2c_rnea", [q, v, x], [idyn(q, v, x)])
    u2c_ops = (casadi_operations(u2c_aba), casadi_operations(u2c_rnea))
    cg = casadi.CodeGenerator("peer_u2c.c")
    cg.add(u2c_aba)
    cg.add(u2c_rnea)
    cg.generate(work + "/")
    u2c_c = os.path.join(work, "peer_u2c.c")
    # One driver times all six.
    drv = os.path.join(work, "drive.c")
    with open(drv, "w") as f:
        f.write(DRIVER % {"m": m, "M": m.upper(), "nv": nv, "runs": args.runs})
    # Each file compiled once, then linked in three orders: the same machine code at other
    # addresses. Measured here (AMD EPYC), one object file's straight-line function ran up to
    # 1.4x slower in one executable than in another; each function's time is its best over
    # the three, so that no one placement decides a ratio.
    objs = []
    for c in (drv, ours_c, pc_c, u2c_c):
        o = os.path.join(work, os.path.basename(c) + ".link.o")
        subprocess.run(["gcc", "-std=gnu99", *FLAGS, "-I", c_dir, "-c", c, "-o", o], check=True)
        objs.append(o)
    exes = []
    for k, order in enumerate(([1, 2, 3], [2, 3, 1], [3, 1, 2])):
        exe = os.path.join(work, f"drive{k}")
        subprocess.run(["gcc", objs[0], *[objs[i] for i in order], "-lm", "-o", exe],
                       check=True)
        exes.append(exe)
    rng = np.random.default_rng(5)
    states = [(rng.uniform(-np.pi, np.pi, nv), rng.uniform(-2, 2, nv), rng.uniform(-5, 5, nv))
              for _ in range(64)]
    text = "\n".join(" ".join(f"{a:.17g} {b:.17g} {c:.17g}" for a, b, c in zip(*s))
                     for s in states)
    times = None
    for exe in exes:
        res = subprocess.run([exe], input=text + "\n", capture_output=True, text=True,
                             check=True)
        lines = res.stdout.strip().split("\n")
        vals = [np.array([float(t) for t in line.split()]) for line in lines[:6]]
        t = [float(x) for x in lines[6].split()]
        times = t if times is None else [min(a, b) for a, b in zip(times, t)]
    # Against Pinocchio at the first state: accelerations from tau, torques from accelerations.
    # Ours take the URDF's joint dampers (`<dynamics damping>`), which Pinocchio's aba and
    # rnea and both peers leave out: added to Pinocchio's for ours.
    data = model.createData()
    q0, v0, t0_ = states[0]
    d = model.damping * v0
    plain = [pin.aba(model, data, q0, v0, t0_), pin.rnea(model, data, q0, v0, t0_)]
    damped = [pin.aba(model, data, q0, v0, t0_ - d), pin.rnea(model, data, q0, v0, t0_) + d]
    want = damped + plain + plain
    errors = [np.max(np.abs(vals[k] - want[k])) / max(1.0, np.max(np.abs(want[k])))
              for k in range(6)]
    names = ["ours", "ours", "Pinocchio-CasADi", "Pinocchio-CasADi", "urdf2casadi",
             "urdf2casadi"]
    for k, e in enumerate(errors):
        if e > 1e-8:
            print(f"{name}: {names[k]} {'aba' if k % 2 == 0 else 'rnea'} differs from "
                  f"Pinocchio by {e:.1e}", file=sys.stderr)
    sizes = [os.path.getsize(c) for c in (ours_c, pc_c, u2c_c)]
    gcc = [compile_time(c, work) for c in (ours_c, pc_c, u2c_c)]
    return {
        "name": name, "nv": nv, "derive": derive, "ops": ours_ops + pc_ops + u2c_ops,
        "times": times, "sizes": sizes, "gcc": gcc,
        "error": max(errors),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("urdf", nargs="*", help="robots, each optionally with its chain's last link: panda.urdf:panda_hand")
    ap.add_argument("--chains", default="", help="also spatial chains of these lengths (benches/chains_pinocchio.py's)")
    ap.add_argument("--unicycle", default="target/release/unicycle")
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    gen_dir = tempfile.mkdtemp(prefix="peers-gen-")
    generator = pc_generator(gen_dir)
    robots = []
    for arg in args.urdf:
        path, _, tip = arg.partition(":")
        robots.append((path, tip or None))
    if args.chains:
        sys.path.insert(0, HERE)
        from chains_pinocchio import chain_urdf as spatial_chain
        for n in (int(x) for x in args.chains.split(",")):
            path = os.path.join(tempfile.mkdtemp(prefix="peers-chain-"), f"chain_spatial_{n}.urdf")
            with open(path, "w") as f:
                f.write(spatial_chain(n, "spatial"))
            robots.append((path, None))
    rows = []
    for path, tip in robots:
        work = tempfile.mkdtemp(prefix="peers-")
        r = run(path, tip, args, generator, work)
        if r:
            rows.append(r)
    print("| robot | nv | function | operations: ours / Pinocchio-CasADi / urdf2casadi | ns: ours / Pinocchio-CasADi / urdf2casadi | ours / best peer |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        o, t = r["ops"], r["times"]
        for k, fname in enumerate(("forward", "inverse")):
            ops = f"{o[k]} / {o[2 + k]} / {o[4 + k]}"
            ns = f"{t[k]:.0f} / {t[2 + k]:.0f} / {t[4 + k]:.0f}"
            best = min(t[2 + k], t[4 + k])
            print(f"| {r['name']} | {r['nv']} | {fname} | {ops} | {ns} | {t[k] / best:.2f} |")
    print()
    print("| robot | C bytes: ours / Pinocchio-CasADi / urdf2casadi | gcc -O3 s: ours / Pinocchio-CasADi / urdf2casadi | worst error against Pinocchio |")
    print("|---|---|---|---|")
    for r in rows:
        s, g = r["sizes"], r["gcc"]
        print(f"| {r['name']} | {s[0]} / {s[1]} / {s[2]} | {g[0]:.2f} / {g[1]:.2f} / {g[2]:.2f} | {r['error']:.0e} |")


if __name__ == "__main__":
    main()
