#!/usr/bin/env bash
# The Whipple bicycle side by side with SymPy (run from the project root):
# - the whole `unicycle derive models/whipple.toml` process (both methods, the exact and the
#   manifold checks, the outputs), median of 5, against SymPy's KanesMethod derivation of the
#   same bicycle (benches/sympy_whipple.py, the formulation of SymPy's test_kane3.py);
# - operation counts: our fused constrained terms (M, Q - C - G, A, b) against SymPy's cse of
#   its mass matrix and forcing (6 x 6 and 6: the dynamic equations of the independent speeds
#   stacked with the velocity constraints); neither counts the final linear solve;
# - the generated forward dynamics' time per call (divan).
set -euo pipefail
cargo build --release -q -p unicycle
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
times=()
for _ in 1 2 3 4 5; do
    s=$(date +%s.%N)
    ./target/release/unicycle derive models/whipple.toml --out "$tmp/out" > /dev/null 2>&1
    e=$(date +%s.%N)
    times+=("$(echo "$e - $s" | bc -l)")
done
ours=$(printf '%s\n' "${times[@]}" | sort -g | sed -n 3p)
./target/release/unicycle derive models/whipple.toml --out "$tmp/out" --emit rust > /dev/null 2>&1
ops=$(grep -o '`constrained_terms`: [0-9]* operations' "$tmp/out/rust/whipple.rs" | grep -o '[0-9]* operations' | cut -d' ' -f1)
sympy=$(python3 benches/sympy_whipple.py)
echo "unicycle derive whipple (whole process, median of 5): ${ours} s"
echo "SymPy KanesMethod: ${sympy}"
echo "generated forward dynamics: ${ops} operations in M, Q - C - G, A, b (plus the Cholesky solves)"
cargo bench -q -p unicycle-dynamics --bench dynamics -- whipple 2>/dev/null | grep -E "forward_dynamics|m_c_g_q"
