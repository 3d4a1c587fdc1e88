//! Evidence for docs/ERRATA.md: printed equations of the thesis that the derivation
//! contradicts, each compared exactly (normal forms) and, where it matters, by power balance.
#![allow(clippy::needless_range_loop)] // entries are compared by row and column

mod common;

use unicycle_derive::{derive, normal_forms, Poly, Values};

fn forms(model: &unicycle_derive::Model, texts: &[&str]) -> Vec<Poly> {
    let asts: Vec<_> = texts.iter().map(|t| model.expression(t).unwrap()).collect();
    normal_forms(model, &asts).unwrap()
}

#[test]
fn a25_a26_print_wrong_signs() {
    let model = common::load("wheel");
    let d = derive(&model).unwrap();
    let printed = forms(
        &model,
        &[
            "R*psi_ddot*cos(phi) + R*psi_dot*phi_dot*sin(phi)",
            "-R*psi_ddot*sin(phi) - R*psi_dot*phi_dot*cos(phi)",
        ],
    );
    let corrected = forms(
        &model,
        &[
            "R*psi_ddot*cos(phi) - R*psi_dot*phi_dot*sin(phi)",
            "R*psi_ddot*sin(phi) + R*psi_dot*phi_dot*cos(phi)",
        ],
    );
    assert_eq!(d.contact_accels, corrected, "derived x_ddot, y_ddot");
    assert_ne!(d.contact_accels[0], printed[0], "(A-25) as printed");
    assert_ne!(d.contact_accels[1], printed[1], "(A-26) as printed");
}

/// The printed (2-49), with the dot of theta_dot in C_1 restored (lost in extraction).
const PRINTED_2_49: [&str; 3] = [
    "(2*m*R^2 + Iw2 + Iw1 - Iw3)*cos(theta)*phi_dot*theta_dot",
    "-(sin(theta)*(m*R^2 - Iw1 + Iw2)*phi_dot + psi_dot*(m*R^2 + Iw2))*cos(theta)*phi_dot",
    "2*cos(theta)*((m*R^2 - Iw1 + Iw2)*sin(theta)*phi_dot + Iw2*psi_dot/2)*theta_dot",
];

#[test]
fn printed_2_49_holds_only_for_iw1_equal_iw3() {
    let model = common::load("wheel");
    let d = derive(&model).unwrap();
    let printed = forms(&model, &PRINTED_2_49);
    let q = [0.0, 0.4, 0.3, 0.0, 0.0];
    let u = [2.0, 0.7, -1.1];
    let iw = model.params.iter().position(|p| p.name == "Iw3").unwrap();
    for (iw3, expect_equal) in [(0.03, true), (0.045, false)] {
        let mut p = model.default_values();
        p[iw] = iw3;
        let v = Values {
            params: &p,
            coords: &q,
            rates: &u,
            accels: &[],
            inputs: &[],
            extras: &[],
        };
        for i in 0..3 {
            let (a, b) = (printed[i].eval(&v), d.lagrange.coriolis[i].eval(&v));
            assert_eq!(
                (a - b).abs() < 1e-12,
                expect_equal,
                "C[{i}] Iw3={iw3}: printed {a}, derived {b}"
            );
        }
    }
    // Power balance with the printed C: d(T+V)/dt - u·Q is off by u·(C_printed - C_derived).
    let mut p = model.default_values();
    p[iw] = 0.045;
    let v = Values {
        params: &p,
        coords: &q,
        rates: &u,
        accels: &[],
        inputs: &[],
        extras: &[],
    };
    let gap: f64 = (0..3)
        .map(|i| u[i] * (printed[i].eval(&v) - d.lagrange.coriolis[i].eval(&v)))
        .sum();
    assert!(gap.abs() > 1e-3, "printed C would balance power: {gap}");
}
