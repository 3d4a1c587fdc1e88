#!/usr/bin/env python3
"""Scaling benchmark: the wheel with an N-link chain (`unicycle family --links N`), N = 1..8.

For each N: the whole `unicycle derive FILE --out DIR` process (both methods and their
agreement check; median of 5 runs, peak memory) and with `--emit rust,c` (code generation
too; median of 3), the operation counts
of the generated M + C + G + Q and of the fused M + rhs, the generated C's evaluation time of
M + C + G + Q against its forward dynamics, and SymPy's derivation of the same model
(`sympy_wheel_chain.py`, each run capped at 600 s; larger N are skipped after a timeout).

Writes docs/scaling.csv and docs/scaling.svg and prints a Markdown table. Run from the
project root after `cargo build --release -p unicycle`:

    python3 benches/scaling.py [--max-links 8] [--no-sympy]
"""
import argparse
import csv
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
CLI = os.path.join(ROOT, "target", "release", "unicycle")
HERE = os.path.dirname(os.path.abspath(__file__))


def run_timed(cmd):
    """Wall time and peak RSS (KB) of one process, via /usr/bin/time."""
    t0 = time.perf_counter()
    p = subprocess.run(["/usr/bin/time", "-f", "%M"] + cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stderr}")
    rss = int(p.stderr.strip().splitlines()[-1])
    return dt, rss, p.stderr


def op_counts(rust_file):
    text = open(rust_file).read()
    counts = dict(re.findall(r"`(\w+)`: (\d+) operations", text))
    parts = ["mass_matrix", "coriolis", "gravity", "generalized_forces"]
    return sum(int(counts[p]) for p in parts), int(counts["mass_and_rhs"])


def c_timing(out, name, tmp):
    exe = os.path.join(tmp, f"bench_{name}")
    cdir = os.path.join(out, "c")
    subprocess.run(
        ["gcc", "-std=c99", "-O2", f"-DMODEL={name}", f"-DUPPER={name.upper()}",
         f'-DHEADER="{name}.h"', f"-I{cdir}", os.path.join(HERE, "c_chain_timing.c"),
         os.path.join(cdir, f"{name}.c"), "-lm", "-o", exe],
        check=True,
    )
    return json.loads(subprocess.run([exe], capture_output=True, text=True, check=True).stdout)


def sympy_time(links):
    try:
        p = subprocess.run(
            [sys.executable, os.path.join(HERE, "sympy_wheel_chain.py"), str(links)],
            capture_output=True, text=True, timeout=600,
        )
    except subprocess.TimeoutExpired:
        return None
    if p.returncode != 0:
        sys.exit(p.stderr)
    return json.loads(p.stdout.strip().splitlines()[-1])["seconds"]


def slope(xs, ys):
    """Least-squares slope of log y against log x: the fitted polynomial degree."""
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    mx, my = statistics.fmean(lx), statistics.fmean(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


def svg(rows, path):
    """Time (ours, SymPy) and operation count against N, log scale."""
    w, h, pad = 720, 360, 60

    def panel(x0, title, series, ymin, ymax, unit):
        out = [f'<text x="{x0 + 150}" y="20" font-size="14" text-anchor="middle">{title}</text>']
        pw, ph = 300, h - 2 * pad
        ly0, ly1 = math.log10(ymin), math.log10(ymax)

        def px(n):
            return x0 + pad + (n - 1) / 7 * (pw - pad)

        def py(v):
            return pad + ph - (math.log10(v) - ly0) / (ly1 - ly0) * ph

        out.append(f'<rect x="{x0 + pad}" y="{pad}" width="{pw - pad}" height="{ph}" fill="none" stroke="#888"/>')
        for e in range(math.floor(ly0), math.ceil(ly1) + 1):
            v = 10 ** e
            if ymin <= v <= ymax:
                out.append(f'<line x1="{x0 + pad}" x2="{x0 + pw}" y1="{py(v):.1f}" y2="{py(v):.1f}" stroke="#ddd"/>')
                out.append(f'<text x="{x0 + pad - 5}" y="{py(v) + 4:.1f}" font-size="11" text-anchor="end">{v:g}{unit}</text>')
        for n in range(1, 9):
            out.append(f'<text x="{px(n):.1f}" y="{pad + ph + 16}" font-size="11" text-anchor="middle">{n}</text>')
        out.append(f'<text x="{x0 + pad + (pw - pad) / 2}" y="{pad + ph + 34}" font-size="12" text-anchor="middle">links N</text>')
        for k, (label, color, pts) in enumerate(series):
            pts = [(n, v) for n, v in pts if v]
            if not pts:
                continue
            d = " ".join(f"{px(n):.1f},{py(v):.1f}" for n, v in pts)
            out.append(f'<polyline points="{d}" fill="none" stroke="{color}" stroke-width="2"/>')
            for n, v in pts:
                out.append(f'<circle cx="{px(n):.1f}" cy="{py(v):.1f}" r="3" fill="{color}"/>')
            out.append(f'<text x="{x0 + pad + 8}" y="{pad + 16 + 15 * k}" font-size="12" fill="{color}">{label}</text>')
        return out

    times = [r["derive_s"] for r in rows] + [r["sympy_s"] for r in rows if r["sympy_s"]]
    parts = ['<svg xmlns="http://www.w3.org/2000/svg" width="720" height="360" font-family="sans-serif">',
             '<rect width="100%" height="100%" fill="white"/>']
    parts += panel(0, "derivation time", [
        ("unicycle derive (whole process)", "#1f77b4", [(r["links"], r["derive_s"]) for r in rows]),
        ("SymPy (same model)", "#d62728", [(r["links"], r["sympy_s"]) for r in rows]),
    ], 10 ** math.floor(math.log10(min(times))), 10 ** math.ceil(math.log10(max(times))), " s")
    ops = [r["ops_mcgq"] for r in rows]
    parts += panel(360, "generated M + C + G + Q", [
        ("operations", "#2ca02c", [(r["links"], r["ops_mcgq"]) for r in rows]),
    ], 10 ** math.floor(math.log10(min(ops))), 10 ** math.ceil(math.log10(max(ops))), "")
    parts.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(parts) + "\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-links", type=int, default=8)
    ap.add_argument("--no-sympy", action="store_true")
    ap.add_argument("--reuse-sympy", action="store_true",
                    help="take SymPy's times from the existing docs/scaling.csv")
    args = ap.parse_args()
    rows = []
    sympy_gave_up = False
    previous = {}
    if args.reuse_sympy:
        with open(os.path.join(ROOT, "docs", "scaling.csv")) as f:
            previous = {int(r["links"]): (float(r["sympy_s"]) if r["sympy_s"] else None)
                        for r in csv.DictReader(f)}
    with tempfile.TemporaryDirectory() as tmp:
        for n in range(1, args.max_links + 1):
            model = os.path.join(tmp, f"wheel_chain_{n}.toml")
            subprocess.run([CLI, "family", "--links", str(n), "--out", model],
                           check=True, capture_output=True)
            out = os.path.join(tmp, f"out{n}")
            runs = [run_timed([CLI, "derive", model, "--out", out]) for _ in range(5)]
            derive_s = statistics.median(r[0] for r in runs)
            rss = max(r[1] for r in runs)
            emit = [run_timed([CLI, "derive", model, "--out", out, "--emit", "rust,c"])
                    for _ in range(3)]
            emit_s = statistics.median(r[0] for r in emit)
            form = "structured" if "randomized identity test" in runs[0][2] else "expanded"
            name = f"wheel_chain_{n}"
            ops, fused = op_counts(os.path.join(out, "rust", f"{name}.rs"))
            timing = c_timing(out, name, tmp)
            sym = None
            if args.reuse_sympy:
                sym = previous.get(n)
            elif not args.no_sympy and not sympy_gave_up:
                sym = sympy_time(n)
                sympy_gave_up = sym is None
            row = {
                "links": n, "dof": n + 3, "form": form, "derive_s": derive_s, "emit_s": emit_s,
                "rss_mb": rss / 1024,
                "ops_mcgq": ops, "ops_fused": fused, "c_mcgq_ns": timing["mcgq_ns"],
                "c_forward_ns": timing["forward_dynamics_ns"], "sympy_s": sym,
            }
            rows.append(row)
            print(json.dumps(row), file=sys.stderr, flush=True)
    os.makedirs(os.path.join(ROOT, "docs"), exist_ok=True)
    with open(os.path.join(ROOT, "docs", "scaling.csv"), "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)
    svg(rows, os.path.join(ROOT, "docs", "scaling.svg"))
    print("| N | DOF | form | derive | + codegen (Rust, C) | memory | M+C+G+Q ops | fused M+rhs ops | C: M+C+G+Q | C: forward dynamics | SymPy | SymPy / derive |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        s = r["sympy_s"]
        sym = f"{s:.1f} s" if s else ("not run" if args.no_sympy else "> 600 s")
        ratio = f"{s / r['derive_s']:.0f}×" if s else ""
        print(f"| {r['links']} | {r['dof']} | {r['form']} | {r['derive_s']:.3f} s | {r['emit_s']:.3f} s | {r['rss_mb']:.0f} MB | "
              f"{r['ops_mcgq']} | {r['ops_fused']} | {r['c_mcgq_ns']:.0f} ns | {r['c_forward_ns']:.0f} ns | {sym} | {ratio} |")
    fit = [r for r in rows if r["links"] >= 2]
    if len(fit) >= 2:
        print(f"\nfitted growth over N = 2..{rows[-1]['links']}: time ~ N^{slope([r['links'] for r in fit], [r['derive_s'] for r in fit]):.2f}, "
              f"M+C+G+Q ops ~ N^{slope([r['links'] for r in fit], [r['ops_mcgq'] for r in fit]):.2f}")


if __name__ == "__main__":
    main()
