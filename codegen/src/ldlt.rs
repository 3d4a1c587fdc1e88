//! An unrolled LDLᵀ solve specialised to the mass matrix's structural zeros.
//!
//! Pivots whose diagonal entry is a parameter-only constant and which are mutually uncoupled
//! come first: their pivot is that constant, so its reciprocal is hoisted into `Model::new`
//! (`self.k.inv<i>`) and costs no division per call. The other rows follow by density (sparse
//! rows first, the dense yaw row last), which keeps fill-in and the chain of dependent
//! divisions short — for the unicycle ψ, η hoisted, then θ and β independent, then φ: two
//! divisions deep. Structurally zero entries of L are never computed. No square roots:
//! `M = L D Lᵀ` with unit lower triangular L.

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// Pivot order: hoisted rows first, then rows with fewer structural non-zeros (ties: original
/// order).
fn order(nz: &[Vec<bool>], hoisted: &[usize]) -> Vec<usize> {
    let mut p: Vec<usize> = (0..nz.len()).collect();
    p.sort_by_key(|&i| {
        (
            !hoisted.contains(&i),
            nz[i].iter().filter(|&&b| b).count(),
            i,
        )
    });
    p
}

/// The rows whose pivots can be hoisted: constant diagonal (`constant[i]`), greedily chosen so
/// that no two are coupled (then no elimination step changes them).
pub fn hoistable(nz: &[Vec<bool>], constant: &[bool]) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    for i in 0..nz.len() {
        if constant[i] && nz[i][i] && out.iter().all(|&j| !nz[i][j]) {
            out.push(i);
        }
    }
    out
}

/// Statements that solve `m x = rhs` (arrays named `m`, `rhs` in scope) and return
/// `Ok(x)`, or `Err(Error::NotPositiveDefinite)` for a non-positive or non-finite pivot. The
/// `hoisted` rows take their reciprocal pivot from `self.k.inv<row>`.
pub fn solve(nz: &[Vec<bool>], hoisted: &[usize]) -> TokenStream {
    let n = nz.len();
    let p = order(nz, hoisted);
    let a = |i: usize, j: usize| nz[p[i]][p[j]];
    // Structural pattern of L (strictly lower), with fill-in.
    let mut l = vec![vec![false; n]; n];
    for j in 0..n {
        for i in (j + 1)..n {
            l[i][j] = a(i, j) || (0..j).any(|k| l[i][k] && l[j][k]);
        }
    }
    let m_at = |i: usize, j: usize| {
        let (r, c) = (p[i].max(p[j]), p[i].min(p[j]));
        let id = format_ident!("m{}_{}", r, c);
        quote!(#id)
    };
    let mut s = TokenStream::new();
    // Destructure the lower triangle of M and the right-hand side.
    let rows = (0..n).map(|r| {
        let cols = (0..n).map(|c| {
            if c <= r && nz[r][c] && !(r == c && hoisted.contains(&r)) {
                let id = format_ident!("m{}_{}", r, c);
                quote!(#id)
            } else {
                quote!(_)
            }
        });
        quote!([#(#cols),*])
    });
    s.extend(quote!(let [#(#rows),*] = m;));
    let bs = (0..n).map(|i| format_ident!("b{}", i));
    s.extend(quote!(let [#(#bs),*] = rhs;));
    for j in 0..n {
        let (d, inv) = (format_ident!("d{}", j), format_ident!("inv{}", j));
        if hoisted.contains(&p[j]) {
            let k = format_ident!("inv{}", p[j]);
            s.extend(quote!(let #inv = self.k.#k;));
        } else {
            let mut expr = m_at(j, j);
            for k in 0..j {
                if l[j][k] {
                    let (lk, wk) = (format_ident!("l{}_{}", j, k), format_ident!("w{}_{}", j, k));
                    expr = quote!(#expr - #lk * #wk);
                }
            }
            s.extend(quote! {
                let #d = #expr;
                if !(#d > 0.0 && #d.is_finite()) { return Err(Error::NotPositiveDefinite); }
                let #inv = 1.0 / #d;
            });
        }
        for i in (j + 1)..n {
            if !l[i][j] {
                continue;
            }
            let mut expr = if a(i, j) { m_at(i, j) } else { quote!(0.0) };
            for k in 0..j {
                if l[i][k] && l[j][k] {
                    let (lik, wjk) = (format_ident!("l{}_{}", i, k), format_ident!("w{}_{}", j, k));
                    expr = quote!(#expr - #lik * #wjk);
                }
            }
            let (lij, wij) = (format_ident!("l{}_{}", i, j), format_ident!("w{}_{}", i, j));
            // w = L·D, kept for the later columns.
            s.extend(quote! {
                let #wij = #expr;
                let #lij = #wij * #inv;
            });
        }
    }
    // L y = P b; z = D⁻¹ y; Lᵀ x = z.
    for i in 0..n {
        let y = format_ident!("y{}", i);
        let b = format_ident!("b{}", p[i]);
        let mut expr = quote!(#b);
        for k in 0..i {
            if l[i][k] {
                let (lk, yk) = (format_ident!("l{}_{}", i, k), format_ident!("y{}", k));
                expr = quote!(#expr - #lk * #yk);
            }
        }
        s.extend(quote!(let #y = #expr;));
    }
    for i in (0..n).rev() {
        let (x, y, inv) = (
            format_ident!("x{}", i),
            format_ident!("y{}", i),
            format_ident!("inv{}", i),
        );
        let mut expr = quote!(#y * #inv);
        for k in (i + 1)..n {
            if l[k][i] {
                let (lk, xk) = (format_ident!("l{}_{}", k, i), format_ident!("x{}", k));
                expr = quote!(#expr - #lk * #xk);
            }
        }
        s.extend(quote!(let #x = #expr;));
    }
    let mut inv_p = vec![0; n];
    for (i, &pi) in p.iter().enumerate() {
        inv_p[pi] = i;
    }
    let outs = (0..n).map(|r| format_ident!("x{}", inv_p[r]));
    s.extend(quote! {
        let x = [#(#outs),*];
        if x.iter().all(|v| v.is_finite()) { Ok(x) } else { Err(Error::NotPositiveDefinite) }
    });
    s
}
