//! The loader reads the data, not one layout of it: each bundled model re-written by a
//! standard TOML writer (the `toml` crate: `[parameters.g]` tables under an implicit
//! `[parameters]`, arrays of tables, different quoting and order of keys) gives the same
//! equations, byte for byte. And sections a model does not need may be left out.

use std::path::Path;

use unicycle_derive::{derive_as, Model};

#[test]
fn bundled_models_rewritten_by_a_toml_writer_give_the_same_equations() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    for name in ["wheel", "wheel_frame", "unicycle", "whipple"] {
        let file = dir.join(format!("{name}.toml"));
        let text = std::fs::read_to_string(&file).unwrap();
        let value: toml::Value = toml::from_str(&text).unwrap();
        let rewritten = toml::to_string(&value).unwrap();
        assert_ne!(rewritten, text);
        if name == "wheel" {
            // The layout that used to fail: a table per parameter, parent implicit.
            assert!(rewritten.contains("[parameters.g]") && !rewritten.contains("[parameters]\n"));
        }
        let a = Model::load(&file).unwrap();
        let b = Model::parse(&file, &rewritten).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (da, db) = (derive_as(&a, None).unwrap(), derive_as(&b, None).unwrap());
        assert_eq!(da.outputs(), db.outputs(), "{name}");
    }
}

#[test]
fn unneeded_sections_may_be_left_out() {
    // The wheel without `contact` coordinates and `constraints` fails for what it lacks (its
    // frames use x and y), not for a missing TOML field.
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/wheel.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let mut value: toml::Value = toml::from_str(&text).unwrap();
    let t = value.as_table_mut().unwrap();
    t.remove("constraints");
    t["coordinates"].as_table_mut().unwrap().remove("contact");
    let e = Model::parse(&file, &toml::to_string(&value).unwrap())
        .unwrap_err()
        .to_string();
    assert!(!e.contains("missing field"), "{e}");
}
