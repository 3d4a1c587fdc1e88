//! A rolling base whose heading is a contact coordinate (a differential drive written by hand:
//! the chassis' `x`, `y` and heading `psi` have the rates its two wheels' spins give): the
//! structured derivation's equations against the closed form. The heading's rate sits inside
//! the contact points' accelerations (`d/dt (v cos psi)`); before, Lagrange's equations left it
//! there unknown, and the two methods disagreed on `C`.

use std::path::Path;

use unicycle_derive::{structured, Model, Var};

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The closed form in the forward speed `v` and yaw rate `ω` of the axle's centre:
/// `(m_c + 2 m_w + 2 I_w / r²) v̇ − m_c d ω² = (τ_L + τ_R) / r` and
/// `(I_c + m_c d² + 2 I_d + (m_w + I_w / r²) b² / 2) ω̇ + m_c d v ω = b (τ_R − τ_L) / (2 r)`,
/// as the rows of the wheels' speeds (`v = r (θ̇_L + θ̇_R) / 2`, `ω = r (θ̇_R − θ̇_L) / b`).
fn closed_form(u: [f64; 2]) -> ([[f64; 2]; 2], [f64; 2]) {
    let (r, b, d, mc, mw, ic, iw, id) = (0.1, 0.4, 0.05, 5.0, 0.5, 0.1, 0.002, 0.001);
    let (a, w) = (r / 2.0, r / b);
    let mass = mc + 2.0 * mw + 2.0 * iw / (r * r);
    let yaw = ic + mc * d * d + 2.0 * id + (mw + iw / (r * r)) * b * b / 2.0;
    let (v, om) = (a * (u[0] + u[1]), w * (u[1] - u[0]));
    // Rows j: ∂v/∂u_j · (forward) + ∂ω/∂u_j · (yaw); ∂v/∂u = (a, a), ∂ω/∂u = (−w, w).
    let dv = [a, a];
    let dw = [-w, w];
    let mut m = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            m[i][j] = dv[i] * mass * dv[j] + dw[i] * yaw * dw[j];
        }
    }
    let c = [0, 1].map(|i| dv[i] * (-mc * d * om * om) + dw[i] * (mc * d * v * om));
    (m, c)
}

#[test]
fn a_differential_drive_by_hand_has_its_closed_form() {
    for name in ["diff_drive_hand", "diff_drive_spin"] {
        let path = root().join(format!("cli/tests/data/{name}.toml"));
        let model = Model::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let s = structured::derive(&model).unwrap_or_else(|e| panic!("{name}: {e}"));
        let params = model.with_derived(&model.default_values()).unwrap();
        for (q, u) in [
            ([0.3, -1.2, 0.2, -0.5, 0.7], [0.8, -0.4]),
            ([2.0, 0.5, 1.0, 3.0, -2.5], [3.0, 1.0]),
        ] {
            let (want_m, want_c) = closed_form(u);
            for rows in [&s.newton_euler, &s.lagrange] {
                let mut roots: Vec<_> = rows.mass.iter().flatten().copied().collect();
                roots.extend(&rows.coriolis);
                let v = s.graph.eval_f64(&roots, |var| match var {
                    Var::Param(i) => params[i],
                    Var::InvP(i) => 1.0 / params[i],
                    Var::Sin(i) => f64::sin(q[i]),
                    Var::Cos(i) => f64::cos(q[i]),
                    Var::Coord(i) => q[i],
                    Var::Rate(i) => u.get(i).copied().unwrap_or(f64::NAN),
                    _ => 0.0,
                });
                for i in 0..2 {
                    for j in 0..2 {
                        assert!(
                            (v[2 * i + j] - want_m[i][j]).abs() < 1e-14,
                            "{name}: M[{i}][{j}] {} against {}",
                            v[2 * i + j],
                            want_m[i][j]
                        );
                    }
                    assert!(
                        (v[4 + i] - want_c[i]).abs() < 1e-14,
                        "{name}: C[{i}] {} against {}",
                        v[4 + i],
                        want_c[i]
                    );
                }
            }
        }
    }
}

/// The expanded form's Newton–Euler (the thesis' transformations) cannot take a turning
/// contact coordinate: it says so and names the structured form.
#[test]
fn the_expanded_form_refuses_a_turning_contact_coordinate() {
    let path = root().join("cli/tests/data/diff_drive_hand.toml");
    let model = Model::load(&path).unwrap();
    let e = unicycle_derive::derive(&model).unwrap_err().to_string();
    assert!(
        e.contains("'psi' turns a frame") && e.contains("structured"),
        "{e}"
    );
}
