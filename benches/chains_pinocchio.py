#!/usr/bin/env python3
"""Fixed-base N-link chains against Pinocchio, side by side in one run (issue 21's benchmark).

For N = 2, 4, 8, 16, 32 and two kinds of chain — planar (every joint about Y) and spatial (the
axes cycling X, Y, Z) — with distinct masses and inertias and 3-D centre-of-mass and joint
offsets, it writes the chain as a URDF, derives it (`unicycle derive CHAIN.urdf --emit c`:
both methods, their check and code generation; wall time and peak memory), compares the
generated C with Pinocchio's crba, rnea and aba at random states, and times the generated
forward and inverse dynamics against `pinocchio::aba` and `pinocchio::rnea` compiled from the
pip package's headers with the same compiler and flags (urdf_pinocchio.py does each robot).
The generated Rust of the same two functions (`--emit rust --only ...`, built by cargo in
release with `-C target-cpu=native`) is compared with Pinocchio and timed the same way.

Writes docs/chains_pinocchio.csv and docs/chains_pinocchio.svg (ns per call against N, log-log)
and prints a Markdown table. Run from the project root after `cargo build --release -p
unicycle`, in a Python with `pin` installed (`pip install pin`; Pinocchio is a benchmark
dependency only):

    python3 benches/chains_pinocchio.py [--max-links 32] [--kinds planar,spatial]
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import urdf_pinocchio  # noqa: E402  (the per-robot comparison and timers)


def chain_urdf(n, kind):
    """An N-link chain on a fixed base: link k has mass 1 + 0.13 k, a distinct diagonal inertia,
    its centre of mass off all three axes, and the next joint 0.3 m along and off its axis."""
    axes = ["1 0 0", "0 1 0", "0 0 1"]
    out = ['<?xml version="1.0"?>', f'<robot name="chain_{kind}_{n}">', '  <link name="base"/>']
    for k in range(1, n + 1):
        parent = "base" if k == 1 else f"link{k - 1}"
        axis = "0 1 0" if kind == "planar" else axes[(k - 1) % 3]
        origin = "0 0 0" if k == 1 else f"{0.02 * (k % 3):.2f} {0.01 * (k % 2):.2f} 0.3"
        ixx, iyy, izz = 0.01 + 0.001 * k, 0.012 + 0.0013 * k, 0.008 + 0.0007 * k
        out += [
            f'  <link name="link{k}">',
            "    <inertial>",
            f'      <origin xyz="{0.01 * (1 + k % 2):.2f} {-0.015 * (1 + k % 3):.3f} 0.15"/>',
            f'      <mass value="{1 + 0.13 * k:.2f}"/>',
            f'      <inertia ixx="{ixx:.4f}" ixy="0" ixz="0" iyy="{iyy:.4f}" iyz="0" izz="{izz:.4f}"/>',
            "    </inertial>",
            "  </link>",
            f'  <joint name="j{k:02d}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link{k}"/>',
            f'    <origin xyz="{origin}"/>',
            f'    <axis xyz="{axis}"/>',
            '    <limit lower="-3" upper="3" effort="100" velocity="10"/>',
            "  </joint>",
        ]
    out.append("</robot>")
    return "\n".join(out) + "\n"


SERIES = [("fd", "ours (C): forward dynamics", "#1f77b4", ""),
          ("rust_fd", "ours (Rust): forward", "#1f77b4", "2,2"),
          ("aba", "Pinocchio aba", "#1f77b4", "6,4"),
          ("inv", "ours (C): inverse dynamics", "#d62728", ""),
          ("rust_inv", "ours (Rust): inverse", "#d62728", "2,2"),
          ("rnea", "Pinocchio rnea", "#d62728", "6,4")]

RUST_MAIN = r"""
// The generated module's `crate::` paths, from the runtime crate.
pub use unicycle_dynamics::{check_inputs, constrained, lazy_pivot, trig, Error, Real};
#[path = "%(module)s"]
#[allow(dead_code)]
mod model;
use std::io::BufRead;
use std::time::Instant;
const N: usize = model::DOF;
fn main() {
    let m = model::Model::new(model::Params::default()).unwrap();
    // Cross-check: per stdin line `q u tau udot`, the forward and inverse dynamics.
    for line in std::io::stdin().lock().lines() {
        let v: Vec<f64> = line.unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
        let part = |k: usize| -> [f64; N] { std::array::from_fn(|i| v[k * N + i]) };
        let (q, u, tau, udot) = (part(0), part(1), part(2), part(3));
        let a = m.forward_dynamics(&q, &u, &tau).unwrap();
        let f = m.inverse_dynamics(&q, &u, &udot);
        let text: Vec<String> = a.iter().chain(f.iter()).map(|x| format!("{x:e}")).collect();
        println!("{}", text.join(" "));
    }
    // Timing: as the C's, 64 states, best of 7 rounds of 2000 calls.
    const S: usize = 64;
    let mut seed = 3u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let states: Vec<[[f64; N]; 3]> =
        (0..S).map(|_| std::array::from_fn(|_| std::array::from_fn(|_| rnd()))).collect();
    let (mut best_fd, mut best_id, mut sink) = (f64::MAX, f64::MAX, 0.0);
    const REPS: usize = 2000;
    for _ in 0..7 {
        let t0 = Instant::now();
        for r in 0..REPS {
            let [q, u, tau] = &states[r % S];
            sink += std::hint::black_box(m.forward_dynamics(q, u, tau)).map_or(0.0, |a| a[0]);
        }
        let t1 = Instant::now();
        for r in 0..REPS {
            let [q, u, udot] = &states[r % S];
            sink += std::hint::black_box(m.inverse_dynamics(q, u, udot))[0];
        }
        let t2 = Instant::now();
        best_fd = best_fd.min((t1 - t0).as_secs_f64() / REPS as f64);
        best_id = best_id.min((t2 - t1).as_secs_f64() / REPS as f64);
    }
    eprintln!("{:.1} {:.1} {}", 1e9 * best_fd, 1e9 * best_id, sink);
}
"""


def rust_check(path, args, target, rec):
    """Derives the chain's Rust (`--emit rust --only forward_dynamics,inverse_dynamics`),
    builds it in release with `-C target-cpu=native` (the C's `-march=native`), compares it with
    Pinocchio's aba and rnea at random states and times it as the C is; fills `rec` with
    rust_fd, rust_inv (ns), rust_worst and rust_build_s. Returns whether it failed."""
    work = tempfile.mkdtemp(prefix="chain-rust-")
    subprocess.run([args.unicycle, "derive", path, "--emit", "rust", "--only",
                    "forward_dynamics,inverse_dynamics", "--out", work], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rs = os.path.join(work, "rust", os.path.basename(path)[:-5] + ".rs")
    os.makedirs(os.path.join(work, "src"))
    with open(os.path.join(work, "Cargo.toml"), "w") as f:
        f.write('[package]\nname = "chain-timing"\nversion = "0.0.0"\nedition = "2021"\n'
                f'[dependencies]\nunicycle-dynamics = {{ path = "{os.path.join(ROOT, "generated")}" }}\n'
                "[workspace]\n")
    with open(os.path.join(work, "src", "main.rs"), "w") as f:
        f.write(RUST_MAIN.replace("%(module)s", rs))
    env = dict(os.environ, CARGO_TARGET_DIR=target, RUSTFLAGS="-C target-cpu=native")
    start = time.perf_counter()
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=work, env=env, check=True)
    rec["rust_build_s"] = time.perf_counter() - start
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    rng = np.random.default_rng(11)
    cases = [tuple(rng.uniform(lo, hi, model.nv) for lo, hi in [(-3, 3), (-2, 2), (-5, 5), (-5, 5)])
             for _ in range(args.states)]
    lines = "\n".join(" ".join(f"{x:.17g}" for x in np.concatenate(c)) for c in cases) + "\n"
    exe = os.path.join(target, "release", "chain-timing")
    p = subprocess.run([exe], input=lines, capture_output=True, text=True, check=True)
    worst = 0.0
    for (q, v, tau, acc), out in zip(cases, p.stdout.strip().split("\n")):
        vals = np.array([float(x) for x in out.split()])
        a = pin.aba(model, data, q, v, tau)
        f = pin.rnea(model, data, q, v, acc)
        worst = max(worst, np.abs(vals[:model.nv] - a).max() / np.abs(a).max(),
                    np.abs(vals[model.nv:] - f).max() / np.abs(f).max())
    fd, inv = (float(x) for x in p.stderr.split()[:2])
    for _ in range(args.runs - 1):
        out = subprocess.run([exe], input="", capture_output=True, text=True, check=True).stderr.split()
        fd, inv = min(fd, float(out[0])), min(inv, float(out[1]))
    rec.update(rust_fd=fd, rust_inv=inv, rust_worst=worst)
    print(f"{os.path.basename(path)}: Rust {fd:.0f} / {inv:.0f} ns, worst error against Pinocchio "
          f"{worst:.1e}, built in {rec['rust_build_s']:.0f} s", flush=True)
    return worst > args.tol


def svg(rows, kinds, path, series=SERIES):
    """ns per call against N, log-log, one panel per kind of chain; `series`: (row key, label,
    colour, dash) per line."""
    w, h, pad = 420, 320, 55
    ns = sorted({r["n"] for r in rows})
    vals = [r[k] for r in rows for k, *_ in series]
    lo, hi = math.log10(min(vals)) - 0.1, math.log10(max(vals)) + 0.1
    nlo, nhi = math.log2(ns[0]), math.log2(ns[-1])
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w * len(kinds)}" height="{h + 40}" '
             'font-family="sans-serif" font-size="11">']
    for p, kind in enumerate(kinds):
        x0 = p * w

        def px(n):
            return x0 + pad + (math.log2(n) - nlo) / max(1e-9, nhi - nlo) * (w - pad - 15)

        def py(v):
            return 15 + (hi - math.log10(v)) / (hi - lo) * (h - pad)

        parts.append(f'<text x="{x0 + w / 2}" y="12" text-anchor="middle">{kind} chains</text>')
        parts.append(f'<rect x="{x0 + pad}" y="15" width="{w - pad - 15}" height="{h - pad}" '
                     'fill="none" stroke="#999"/>')
        for n in ns:
            parts.append(f'<text x="{px(n):.1f}" y="{h - pad + 30}" text-anchor="middle">{n}</text>')
        for e in range(math.ceil(lo), math.floor(hi) + 1):
            parts.append(f'<text x="{x0 + pad - 5}" y="{py(10 ** e) + 4:.1f}" text-anchor="end">'
                         f'{10 ** e:g} ns</text>')
            parts.append(f'<line x1="{x0 + pad}" x2="{x0 + w - 15}" y1="{py(10 ** e):.1f}" '
                         f'y2="{py(10 ** e):.1f}" stroke="#eee"/>')
        parts.append(f'<text x="{x0 + w / 2}" y="{h - pad + 45}" text-anchor="middle">links N</text>')
        for key, label, color, dash in series:
            pts = [(px(r["n"]), py(r[key])) for r in rows if r["kind"] == kind]
            line = " ".join(f"{x:.1f},{y:.1f}" for x, y in pts)
            parts.append(f'<polyline points="{line}" fill="none" stroke="{color}" stroke-width="1.6" '
                         f'stroke-dasharray="{dash}"/>')
        parts.append(f'<rect x="{x0 + pad + 4}" y="18" width="170" height="{14 * len(series) + 4}" '
                     'fill="white" fill-opacity="0.85" stroke="#ccc"/>')
        for i, (key, label, color, dash) in enumerate(series):
            y = 32 + 14 * i
            parts.append(f'<line x1="{x0 + pad + 8}" x2="{x0 + pad + 30}" y1="{y - 4}" y2="{y - 4}" '
                         f'stroke="{color}" stroke-width="1.6" stroke-dasharray="{dash}"/>')
            parts.append(f'<text x="{x0 + pad + 35}" y="{y}">{label}</text>')
    parts.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(parts) + "\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-links", type=int, default=32)
    ap.add_argument("--kinds", default="planar,spatial")
    ap.add_argument("--unicycle", default=os.path.join(ROOT, "target", "release", "unicycle"))
    ap.add_argument("--states", type=int, default=50)
    ap.add_argument("--tol", type=float, default=1e-10)
    ap.add_argument("--runs", type=int, default=3, help="timing runs per timer (best of)")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    args = ap.parse_args()
    args.time = True
    # Derive time and memory of the whole API; compared and timed: forward and inverse
    # dynamics only (M and C + G for the comparison from the latter).
    args.only = True
    kinds = args.kinds.split(",")
    timer = urdf_pinocchio.pinocchio_timer()
    work = tempfile.mkdtemp(prefix="chains-")
    target = os.path.join(work, "target")  # one build of the runtime crate for all chains
    rows, bad = [], False
    for kind in kinds:
        n = 2
        while n <= args.max_links:
            path = os.path.join(work, f"chain_{kind}_{n}.urdf")
            with open(path, "w") as f:
                f.write(chain_urdf(n, kind))
            rec = {}
            bad |= urdf_pinocchio.check(path, args, timer, rec)
            bad |= rust_check(path, args, target, rec)
            if "fd" not in rec:
                sys.exit(f"{path}: no timing")
            rows.append(dict(kind=kind, n=n, **rec))
            n *= 2
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "chains_pinocchio.csv"), "w", newline="") as f:
        keys = ["kind", "n", "fd", "aba", "inv", "rnea", "worst", "derive_s", "derive_mb",
                "rust_fd", "rust_inv", "rust_worst", "rust_build_s"]
        wr = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        wr.writeheader()
        wr.writerows(rows)
    svg(rows, kinds, os.path.join(args.out, "chains_pinocchio.svg"))
    print("| chain | N | forward: C, Rust / aba | inverse: C, Rust / rnea | worst error | derive |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['kind']} | {r['n']} | {r['fd']:.0f}, {r['rust_fd']:.0f} / {r['aba']:.0f} ns = "
              f"{r['fd'] / r['aba']:.2f}, {r['rust_fd'] / r['aba']:.2f} "
              f"| {r['inv']:.0f}, {r['rust_inv']:.0f} / {r['rnea']:.0f} ns = "
              f"{r['inv'] / r['rnea']:.2f}, {r['rust_inv'] / r['rnea']:.2f} "
              f"| {max(r['worst'], r['rust_worst']):.0e} | {r['derive_s']:.2f} s, {r['derive_mb']:.0f} MB |")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
