#!/usr/bin/env bash
# Times the generated C forward dynamics, double against float. Run from the project root.
set -euo pipefail
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
gcc -std=c99 -O2 -Igenerated/c benches/c_forward_dynamics.c generated/c/unicycle.c \
    generated/c/unicycle_f32.c -lm -o "$tmp/bench"
"$tmp/bench"
