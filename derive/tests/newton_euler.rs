//! Newton–Euler against Lagrange and against what the thesis prints for Newton–Euler:
//! the Euler equations (2-31)..(2-34), the contact reactions (A-13), and the side-by-side
//! snapshots of both methods.

mod common;

use unicycle_derive::newton_euler::{EqKey, Variant};
use unicycle_derive::{derive, newton_euler, normal_forms, Model, Poly, Values};

fn forms(model: &Model, texts: &[&str]) -> Vec<Poly> {
    let asts: Vec<_> = texts.iter().map(|t| model.expression(t).unwrap()).collect();
    normal_forms(model, &asts).unwrap()
}

#[test]
fn both_methods_print_the_same_equations() {
    for name in common::MODELS {
        let d = derive(&common::load(name)).unwrap();
        let lagrange = d.lagrange.canonical();
        let newton_euler = d.newton_euler.canonical();
        insta::assert_snapshot!(format!("{name}_lagrange"), lagrange);
        insta::assert_snapshot!(format!("{name}_newton_euler"), newton_euler);
        assert_eq!(lagrange, newton_euler, "{name}");
    }
}

/// (A-13), the contact reactions of the rolling wheel. The text lost the factor m R of F_Y
/// (extraction damage); it is restored here.
#[test]
fn contact_reactions_are_the_printed_a13() {
    let model = common::load("wheel");
    let d = derive(&model).unwrap();
    let printed = forms(
        &model,
        &[
            "m*R*(((-phi_dot^2 - theta_dot^2)*sin(theta) + theta_ddot*cos(theta) - phi_dot*psi_dot)*sin(phi) + 2*cos(phi)*(phi_dot*theta_dot*cos(theta) + phi_ddot*sin(theta)/2 + psi_ddot/2))",
            "-m*R*(((-phi_dot^2 - theta_dot^2)*sin(theta) + theta_ddot*cos(theta) - phi_dot*psi_dot)*cos(phi) - 2*sin(phi)*(phi_dot*theta_dot*cos(theta) + phi_ddot*sin(theta)/2 + psi_ddot/2))",
            "m*g - m*R*theta_dot^2*cos(theta) - m*R*theta_ddot*sin(theta)",
        ],
    );
    assert_eq!(model.joints[0].forces, ["F_X", "F_Y", "N"]);
    assert_eq!(d.reactions[0].to_vec(), printed);
}

fn key(body: usize, axis: usize, rotor: bool) -> EqKey {
    EqKey { body, axis, rotor }
}

/// The wheel's printed Euler equations. (2-31) is the rotor's axial equation exactly; (2-32)
/// and (2-33) print I_w1 where the derivation has I_w3 (equal for a symmetric wheel), and so
/// does the transformed (2-34).
#[test]
fn printed_wheel_euler_equations() {
    let model = common::load("wheel");
    let gyro = newton_euler(&model, Variant::Gyrostat).unwrap();
    let printed = forms(
        &model,
        &[
            "(R^2*m + Iw2)*sin(theta)*phi_ddot + (R^2*m + Iw2)*psi_ddot + 2*(R^2*m + Iw2/2)*cos(theta)*phi_dot*theta_dot - tau2",
            "(R^2*m + Iw1)*theta_ddot - (R^2*m - Iw1 + Iw2)*cos(theta)*sin(theta)*phi_dot^2 - (R^2*m + Iw2)*phi_dot*psi_dot*cos(theta) - m*g*R*sin(theta)",
            "Iw1*cos(theta)*phi_ddot + (Iw2*psi_dot - 2*(Iw1 - Iw2/2)*sin(theta)*phi_dot)*theta_dot",
            "((Iw1 - Iw2 - m*R^2)*cos(theta)^2 + m*R^2 + Iw2)*phi_ddot + sin(theta)*(Iw2 + m*R^2)*psi_ddot + 2*cos(theta)*theta_dot*((m*R^2 - Iw1 + Iw2)*sin(theta)*phi_dot + Iw2*psi_dot/2) - tau2*sin(theta)",
        ],
    );
    // (2-31): exact.
    assert_eq!(gyro.euler[&key(0, 1, true)], printed[0]);
    // The others: equal when Iw3 = Iw1, not otherwise.
    let derived = [
        gyro.euler[&key(0, 0, false)].clone(),
        newton_euler(&model, Variant::AsPrinted).unwrap().euler[&key(0, 2, false)].clone(),
    ];
    let row_phi = gyro.equations.row(2).unwrap();
    let iw3 = model.params.iter().position(|p| p.name == "Iw3").unwrap();
    let q = [0.0, 0.4, 0.3, 0.1, -0.2];
    let (u, a, tau) = ([2.0, 0.7, -1.1], [0.3, -0.8, 1.7], [0.9]);
    for (value, equal) in [(0.03, true), (0.045, false)] {
        let mut p = model.default_values();
        p[iw3] = value;
        let v = Values {
            params: &p,
            coords: &q,
            rates: &u,
            accels: &a,
            inputs: &tau,
            extras: &[],
        };
        for (what, (pr, de)) in [
            ("2-32", (&printed[1], &derived[0])),
            ("2-33", (&printed[2], &derived[1])),
            ("2-34", (&printed[3], &row_phi)),
        ] {
            let (x, y) = (pr.eval(&v), de.eval(&v));
            assert_eq!(
                (x - y).abs() < 1e-12,
                equal,
                "({what}) Iw3 = {value}: printed {x}, derived {y}"
            );
        }
    }
}

/// The thesis' own Newton–Euler (the total Euler equation as the spin row, no housing moments)
/// misses Lagrange by exactly the gyroscopic term about the spin axis, which the gyrostat's
/// housing carries: (I_w1 − I_w3) θ̇ φ̇ cos θ in the wheel's ψ row — the term the printed
/// (2-49) C_1 has.
#[test]
fn the_thesis_spin_row_differs_by_the_housing_moment() {
    let model = common::load("wheel");
    let d = derive(&model).unwrap();
    let printed = newton_euler(&model, Variant::AsPrinted).unwrap().equations;
    let gap = printed.coriolis[0].sub(&d.lagrange.coriolis[0]).unwrap();
    assert_eq!(
        gap,
        forms(&model, &["(Iw1 - Iw3)*theta_dot*phi_dot*cos(theta)"])[0]
    );
    for i in 1..3 {
        assert_eq!(printed.coriolis[i], d.lagrange.coriolis[i], "row {i}");
    }
    let uni = common::load("unicycle");
    let d = derive(&uni).unwrap();
    let printed = newton_euler(&uni, Variant::AsPrinted).unwrap().equations;
    let gap = printed.coriolis[4].sub(&d.lagrange.coriolis[4]).unwrap();
    let expect = forms(
        &uni,
        &["(Id3 - Id2)*(beta_dot + phi_dot*sin(theta))*(sin(beta)*theta_dot + cos(beta)*cos(theta)*phi_dot)"],
    );
    assert_eq!(gap, expect[0], "eta row");
}

/// The transformations found from the partial angular velocities are the thesis' list; a model
/// without the list derives the same equations.
#[test]
fn transformations_need_not_be_written() {
    for name in common::MODELS {
        let path = common::model_path(name);
        let text = std::fs::read_to_string(&path).unwrap();
        let cut = text.find("[transformations]").unwrap();
        let end = text[cut..].find("\n\n").map_or(text.len(), |e| cut + e);
        let stripped = format!("{}{}", &text[..cut], &text[end..]);
        let bare = Model::parse(&path, &stripped).unwrap();
        assert!(bare.transformations.is_none());
        let a = derive(&bare).unwrap();
        let b = derive(&common::load(name)).unwrap();
        assert_eq!(
            a.newton_euler.canonical(),
            b.newton_euler.canonical(),
            "{name}"
        );
    }
}

fn fails_with(name: &str, from: &str, to: &str, expect: &str) {
    let path = common::model_path(name);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(from), "{from}");
    let model = Model::parse(&path, &text.replacen(from, to, 1)).unwrap();
    let err = derive(&model).expect_err(expect).to_string();
    assert!(err.contains(expect), "{err}");
}

#[test]
fn a_wrong_thesis_transformation_is_caught() {
    fails_with(
        "unicycle",
        r#"["4-36", "sin(beta)"]"#,
        r#"["4-36", "cos(beta)"]"#,
        "transformation row 'theta' (thesis 4-40, giving 4-41): equation (4-36) has coefficient cos(beta) in the model file",
    );
}

#[test]
fn reaction_moments_must_drop_out() {
    // A reaction moment about the axle's free axis does work: it cannot cancel. (Without the
    // joint's `axis`, which would reject these directions when the file is loaded.)
    fails_with(
        "wheel_frame",
        "axis = \"Y\"\nmoments = [[\"1\", \"0\", \"0\"], [\"0\", \"0\", \"1\"]]",
        r#"moments = [["1", "0", "0"], ["0", "1", "0"]]"#,
        "row 'beta': the reaction moment M_axle_2 does not drop out",
    );
}

#[test]
fn a_disagreement_names_row_and_term() {
    // The rod hinged at its own centre instead of the wheel centre: Newton–Euler then describes
    // another machine than the frames do. The loader refuses such a joint where it is written;
    // the model is changed after loading here, to see the methods' check name row and term.
    let mut model = common::load("wheel_frame");
    let lcf = model.frames.iter().position(|f| f.name == "LCF").unwrap();
    let axle = model.joints.iter().position(|j| j.name == "axle").unwrap();
    model.joints[axle].at = lcf;
    let err = derive(&model)
        .expect_err("the methods disagree")
        .to_string();
    assert!(
        err.contains("Newton-Euler and Lagrange disagree: row beta, M[beta,psi]"),
        "{err}"
    );
    // And the loader's own message for it.
    let path = common::model_path("wheel_frame");
    let text = std::fs::read_to_string(&path).unwrap().replacen(
        "child = \"rod\"\nat = \"WCF\"",
        "child = \"rod\"\nat = \"LCF\"",
        1,
    );
    let e = Model::parse(&path, &text).unwrap_err().to_string();
    assert!(e.contains("joint 'axle': its point"), "{e}");
}
