//! The runtime rejects bad parameters and inputs with errors, never NaN or a panic.

use unicycle_dynamics::unicycle::{Model, Params};
use unicycle_dynamics::Error;

#[test]
fn invalid_parameters_name_the_field() {
    let bad = |f: fn(&mut Params)| {
        let mut p = Params::default();
        f(&mut p);
        Model::new(p).unwrap_err()
    };
    assert_eq!(
        bad(|p| p.m = -1.0),
        Error::InvalidParameter {
            name: "m",
            reason: "must be positive"
        }
    );
    assert_eq!(
        bad(|p| p.r = 0.0),
        Error::InvalidParameter {
            name: "R",
            reason: "must be positive"
        }
    );
    assert_eq!(
        bad(|p| p.id3 = 0.0),
        Error::InvalidParameter {
            name: "Id3",
            reason: "must be positive"
        }
    );
    assert_eq!(
        bad(|p| p.g = f64::NAN),
        Error::InvalidParameter {
            name: "g",
            reason: "not finite"
        }
    );
    assert_eq!(
        bad(|p| p.l = f64::INFINITY),
        Error::InvalidParameter {
            name: "l",
            reason: "not finite"
        }
    );
    assert_eq!(
        bad(|p| p.m = -1.0).to_string(),
        "parameter m: must be positive"
    );
}

#[test]
fn non_finite_inputs_are_errors() {
    let model = Model::new(Params::default()).unwrap();
    let q = [0.0, 0.1, 0.0, 0.0, 0.0];
    let u = [0.0; 5];
    assert_eq!(
        model.forward_dynamics(&[0.0, f64::NAN, 0.0, 0.0, 0.0], &u, &[0.0, 0.0]),
        Err(Error::NonFinite {
            what: "q",
            index: 1
        })
    );
    assert_eq!(
        model.forward_dynamics(&q, &[0.0, 0.0, 0.0, 0.0, f64::INFINITY], &[0.0, 0.0]),
        Err(Error::NonFinite {
            what: "u",
            index: 4
        })
    );
    assert_eq!(
        model.forward_dynamics(&q, &u, &[f64::NAN, 0.0]),
        Err(Error::NonFinite {
            what: "tau",
            index: 0
        })
    );
    // Overflowing speeds make the right-hand side infinite: an error, not NaN.
    assert!(model
        .forward_dynamics(&q, &[1e300; 5], &[0.0, 0.0])
        .is_err());
}
