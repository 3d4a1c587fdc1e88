//! Centres of mass off the frame origin and products of inertia, against the thesis'
//! principal-axes formulation of the same machine:
//! - the rod of wheel_frame with its frame at the axle and `com = [0, 0, l]` gives exactly the
//!   bundled equations (whose rod frame sits at the centre of mass);
//! - the rod described in a frame turned by a constant angle α about the axle (coordinate
//!   γ = β + α), its centre of mass and inertia matrix (now with a product Ixz) written in that
//!   frame, gives the same M, C, G, Q at every state, numerically.

mod common;

use std::path::Path;

use rand::{rngs::StdRng, Rng, SeedableRng};
use unicycle_derive::{derive, Derivation, Model, Values};

fn bundled() -> String {
    std::fs::read_to_string(common::model_path("wheel_frame")).unwrap()
}

/// wheel_frame.toml with the rod's declared rates and the transformation table left out (they
/// are derived), and `edit` applied.
fn variant(edit: impl Fn(String) -> String) -> Derivation {
    let mut text = String::new();
    let mut skipping = false;
    let mut in_rod = false;
    for line in bundled().lines() {
        if line.starts_with('[') {
            skipping = ["[transformations]", "[printed]"].contains(&line);
            in_rod = false;
        }
        if line == "name = \"rod\"" {
            in_rod = true;
        }
        let derived =
            line.starts_with("angular_velocity") || line.starts_with("frame_angular_velocity");
        if skipping || (in_rod && derived) {
            continue;
        }
        text.push_str(line);
        text.push('\n');
    }
    let text = edit(text);
    let model = Model::parse(Path::new("wheel_frame_variant.toml"), &text)
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    derive(&model).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn an_offset_centre_of_mass_equals_a_frame_at_the_centre() {
    let d = variant(|t| {
        t.replace(
            "transform = \"WCF * RotY(beta) * Trans(0, 0, l)\"",
            "transform = \"WCF * RotY(beta)\"",
        )
        .replace(
            "inertia = [\"Il1\", \"Il2\", \"Il3\"]",
            "inertia = [\"Il1\", \"Il2\", \"Il3\"]\ncom = [\"0\", \"0\", \"l\"]",
        )
    });
    let b = derive(&common::load("wheel_frame")).unwrap();
    assert_eq!(
        d.lagrange
            .canonical()
            .replace("wheel_frame_variant", "wheel_frame"),
        b.lagrange.canonical()
    );
    assert_eq!(d.energy, b.energy);
}

#[test]
fn products_of_inertia_in_a_turned_frame_give_the_same_dynamics() {
    // sin α = 3/5, cos α = 4/5: the turned inertia matrix and centre stay exact expressions
    // of the parameters, I_F = R_y(-α) diag(I1, I2, I3) R_y(-α)ᵀ, centre R_y(-α) (0, 0, l).
    let alpha = 3.0f64.atan2(4.0);
    let base = common::load("wheel_frame");
    let d = variant(|t| {
        t.replace("\"beta\"", "\"gamma\"")
            .replace("beta = \"-tau2\"", "gamma = \"-tau2\"")
            .replace(
                "transform = \"WCF * RotY(beta) * Trans(0, 0, l)\"",
                "transform = \"WCF * RotY(gamma)\"",
            )
            .replace(
                "inertia = [\"Il1\", \"Il2\", \"Il3\"]",
                "inertia = [\"16/25*Il1 + 9/25*Il3\", \"Il2\", \"9/25*Il1 + 16/25*Il3\"]\n\
                 products = [\"0\", \"12/25*(Il1 - Il3)\", \"0\"]\n\
                 com = [\"-3/5*l\", \"0\", \"4/5*l\"]",
            )
    });
    assert!(d.model.bodies[1].products.is_some());
    let b = derive(&base).unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    let mut worst = 0.0f64;
    for _ in 0..200 {
        // All parameters varied, so that the rod's three inertias are distinct.
        let params: Vec<f64> = base
            .default_values()
            .iter()
            .map(|v| v * rng.random_range(0.5..1.5))
            .collect();
        let q: Vec<f64> = (0..6).map(|_| rng.random_range(-1.2..1.2)).collect();
        let u: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
        let tau = [rng.random_range(-1.0..1.0)];
        let mut q_turned = q.clone();
        q_turned[3] += alpha;
        let at = |coords: &[f64]| Values {
            params: &params,
            coords: Vec::leak(coords.to_vec()),
            rates: Vec::leak(u.clone()),
            accels: &[],
            inputs: Vec::leak(tau.to_vec()),
            extras: &[],
        };
        let (va, vb) = (at(&q_turned), at(&q));
        let (ea, eb) = (&d.lagrange, &b.lagrange);
        let mut check = |a: f64, b: f64| {
            let err = (a - b).abs() / (1.0 + b.abs());
            worst = worst.max(err);
            assert!(err < 1e-12, "{a} vs {b}");
        };
        for i in 0..4 {
            for j in 0..4 {
                check(ea.mass[i][j].eval(&va), eb.mass[i][j].eval(&vb));
            }
            check(ea.coriolis[i].eval(&va), eb.coriolis[i].eval(&vb));
            check(ea.gravity[i].eval(&va), eb.gravity[i].eval(&vb));
            check(ea.forces[i].eval(&va), eb.forces[i].eval(&vb));
        }
    }
    eprintln!("turned frame with products of inertia: worst relative difference {worst:.1e}");
    // The product is really there: Il3 differs from Il1 at the defaults.
    let p = |n: &str| base.params.iter().find(|q| q.name == n).unwrap().value;
    assert!((12.0 / 25.0 * (p("Il1") - p("Il3"))).abs() > 1e-3);
}

#[test]
fn rotations_by_parameter_angles_cancel_where_the_geometry_says() {
    // The rod's frame turned by a constant angle alpha and back by nu about the same axle:
    // with nu = -alpha it is the bundled rod, whatever alpha. Both methods derive it with
    // sin(alpha), cos(alpha), sin(nu), cos(nu) as their own (constant) quantities.
    let d = variant(|t| {
        t.replace(
            "transform = \"WCF * RotY(beta) * Trans(0, 0, l)\"",
            "transform = \"WCF * RotY(alpha) * RotY(beta) * RotY(nu) * Trans(0, 0, l)\"",
        )
        .replace(
            "[parameters]\n",
            "[parameters]\nalpha = { value = 0.4, doc = \"a constant angle [rad]\" }\nnu = { value = -0.4, doc = \"another one [rad]\" }\n",
        )
    });
    let names = d.model.names();
    let text = d.lagrange.canonical();
    assert!(
        text.contains("sin(alpha)") && text.contains("cos(nu)"),
        "{text}"
    );
    let b = derive(&common::load("wheel_frame")).unwrap();
    let mut rng = StdRng::seed_from_u64(9);
    let base = b.model.default_values();
    let mut worst = 0.0f64;
    for _ in 0..100 {
        let alpha = rng.random_range(-3.0..3.0);
        let mut params = vec![alpha, -alpha];
        params.extend(&base);
        let q: Vec<f64> = (0..6).map(|_| rng.random_range(-1.2..1.2)).collect();
        let u: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
        let tau = [rng.random_range(-1.0..1.0)];
        let va = Values {
            params: &params,
            coords: &q,
            rates: &u,
            accels: &[],
            inputs: &tau,
            extras: &[],
        };
        let vb = Values {
            params: &base,
            ..va
        };
        for i in 0..4 {
            let pairs = [
                (&d.lagrange.coriolis[i], &b.lagrange.coriolis[i]),
                (&d.lagrange.gravity[i], &b.lagrange.gravity[i]),
                (&d.lagrange.mass[i][i], &b.lagrange.mass[i][i]),
                (
                    &d.lagrange.mass[i][(i + 1) % 4],
                    &b.lagrange.mass[i][(i + 1) % 4],
                ),
            ];
            for (x, y) in pairs {
                let (a, c) = (x.eval(&va), y.eval(&vb));
                let err = (a - c).abs() / (1.0 + c.abs());
                worst = worst.max(err);
                assert!(
                    err < 1e-12,
                    "{} vs {}",
                    x.display(&names),
                    y.display(&b.model.names())
                );
            }
        }
    }
    eprintln!("rotations by parameter angles: worst relative difference {worst:.1e}");
}

#[test]
fn division_by_a_parameter_is_the_reciprocal() {
    // The rod's centre of mass at 1/kappa above the axle: with kappa = 1/l, the bundled rod.
    let d = variant(|t| {
        t.replace("transform = \"WCF * RotY(beta) * Trans(0, 0, l)\"", "transform = \"WCF * RotY(beta)\"")
            .replace("inertia = [\"Il1\", \"Il2\", \"Il3\"]", "inertia = [\"Il1\", \"Il2\", \"Il3\"]\ncom = [\"0\", \"0\", \"2/(2*kappa)\"]")
            .replace("[parameters]\n", "[parameters]\nkappa = { value = 3.0, doc = \"1 / rod offset [1/m]\", positive = true }\n")
    });
    let text = d.lagrange.canonical();
    assert!(text.contains("(1/kappa)"), "{text}");
    let b = derive(&common::load("wheel_frame")).unwrap();
    let mut rng = StdRng::seed_from_u64(13);
    let mut worst = 0.0f64;
    for _ in 0..100 {
        let mut base = b.model.default_values();
        let l_at = b.model.params.iter().position(|p| p.name == "l").unwrap();
        base[l_at] = rng.random_range(0.1..1.0);
        let mut params = vec![1.0 / base[l_at]];
        params.extend(&base);
        let q: Vec<f64> = (0..6).map(|_| rng.random_range(-1.2..1.2)).collect();
        let u: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
        let va = Values {
            params: &params,
            coords: &q,
            rates: &u,
            accels: &[],
            inputs: &[0.3],
            extras: &[],
        };
        let vb = Values {
            params: &base,
            ..va
        };
        for i in 0..4 {
            for (x, y) in [
                (&d.lagrange.coriolis[i], &b.lagrange.coriolis[i]),
                (&d.lagrange.gravity[i], &b.lagrange.gravity[i]),
                (&d.lagrange.mass[i][i], &b.lagrange.mass[i][i]),
            ] {
                let (a, c) = (x.eval(&va), y.eval(&vb));
                let err = (a - c).abs() / (1.0 + c.abs());
                worst = worst.max(err);
                assert!(err < 1e-12, "{a} vs {c}");
            }
        }
    }
    eprintln!("division by a parameter: worst relative difference {worst:.1e}");
}

#[test]
fn a_square_root_of_parameters_is_a_constant_of_the_derivation() {
    // The rod's centre at sqrt(l2) above the axle: with l2 = l^2, the bundled rod.
    let d = variant(|t| {
        t.replace("transform = \"WCF * RotY(beta) * Trans(0, 0, l)\"", "transform = \"WCF * RotY(beta) * Trans(0, 0, sqrt(l2))\"")
            .replace("[parameters]\n", "[parameters]\nl2 = { value = 0.09, doc = \"square of the rod offset [m^2]\", positive = true }\n")
    });
    assert_eq!(d.model.derived.len(), 1);
    let text = d.lagrange.canonical();
    assert!(text.contains("sqrt(l2)"), "{text}");
    let b = derive(&common::load("wheel_frame")).unwrap();
    let mut rng = StdRng::seed_from_u64(17);
    let mut worst = 0.0f64;
    for _ in 0..100 {
        let mut base = b.model.default_values();
        let l_at = b.model.params.iter().position(|p| p.name == "l").unwrap();
        base[l_at] = rng.random_range(0.1..1.0);
        let mut given = vec![base[l_at] * base[l_at]];
        given.extend(&base);
        let params = d.model.with_derived(&given).unwrap();
        let q: Vec<f64> = (0..6).map(|_| rng.random_range(-1.2..1.2)).collect();
        let u: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
        let va = Values {
            params: &params,
            coords: &q,
            rates: &u,
            accels: &[],
            inputs: &[0.3],
            extras: &[],
        };
        let vb = Values {
            params: &base,
            ..va
        };
        for i in 0..4 {
            for (x, y) in [
                (&d.lagrange.coriolis[i], &b.lagrange.coriolis[i]),
                (&d.lagrange.gravity[i], &b.lagrange.gravity[i]),
                (&d.lagrange.mass[i][i], &b.lagrange.mass[i][i]),
            ] {
                let (a, c) = (x.eval(&va), y.eval(&vb));
                let err = (a - c).abs() / (1.0 + c.abs());
                worst = worst.max(err);
                assert!(err < 1e-12, "{a} vs {c}");
            }
        }
    }
    eprintln!("square root of parameters: worst relative difference {worst:.1e}");
    // A negative argument is refused when evaluating.
    let mut bad = vec![-1.0];
    bad.extend(b.model.default_values());
    assert!(d.model.with_derived(&bad).is_none());
}
