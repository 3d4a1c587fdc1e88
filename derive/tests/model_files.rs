//! Model files as other people and their scripts write them: numbers in scientific notation,
//! long decimals and big integers; expressions of 100 kB written out by a program; files
//! without a title and bodies without inertia. Each must derive, and mean what it says:
//! equal to the same model written plainly, or to its closed form.

mod common;

use std::path::Path;

use unicycle_derive::{derive, family, structured, Model, Values, Var};

fn parse(name: &str, text: &str) -> Model {
    Model::parse(Path::new(name), text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn double_pendulum() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../cli/tests/data/double_pendulum.toml"),
    )
    .unwrap()
}

/// The same file with the two masses written as `first` and `second`.
fn masses(first: &str, second: &str) -> String {
    let text = double_pendulum()
        .replacen("mass = \"m1\"", &format!("mass = \"{first}\""), 1)
        .replacen("mass = \"m2\"", &format!("mass = \"{second}\""), 1);
    assert!(text.contains(first) && text.contains(second));
    text
}

#[test]
fn numbers_in_scientific_notation_long_decimals_and_big_integers_are_exact() {
    for (scripted, plain) in [
        (("m1*1e5", "m2*2.5e-3"), ("m1*100000", "m2*0.0025")),
        (("m1*1E+5", "m2*25E-4"), ("m1*100000", "m2*0.0025")),
        (
            ("m1*0.0000000000000001", "m2*1.2345678901234567e-05"),
            (
                "m1/10000000000000000",
                "m2*12345678901234567/1000000000000000000000",
            ),
        ),
        (
            ("9223372036854775807*2*m1", "m2*6.02214076e23"),
            ("18446744073709551614*m1", "m2*602214076000000000000000"),
        ),
    ] {
        let a = derive(&parse("scripted.toml", &masses(scripted.0, scripted.1))).unwrap();
        let b = derive(&parse("plain.toml", &masses(plain.0, plain.1))).unwrap();
        assert!(!a.lagrange.mass[0][0].is_zero());
        assert_eq!(a.lagrange.mass, b.lagrange.mass, "{scripted:?}");
        assert_eq!(a.lagrange.gravity, b.lagrange.gravity, "{scripted:?}");
        assert_eq!(a.newton_euler.mass, b.newton_euler.mass, "{scripted:?}");
        assert_eq!(a.energy, b.energy, "{scripted:?}");
    }
    // Past 128 bits, the number is refused at its place, with what to do instead.
    let e = Model::parse(Path::new("tiny.toml"), &masses("m1*1e-40", "m2"))
        .unwrap_err()
        .to_string();
    let line = masses("m1*1e-40", "m2")
        .lines()
        .position(|l| l.contains("1e-40"))
        .unwrap()
        + 1;
    assert!(e.starts_with(&format!("tiny.toml:{line}:")), "{e}");
    assert!(e.contains("'1e-40'") && e.contains("parameter"), "{e}");
}

/// A double pendulum of two point masses (no `inertia`), in a file without `title`, against
/// its closed form: `M = [m1 a1² + m2 (l1² + a2² + 2 l1 a2 cos b2), m2 (a2² + l1 a2 cos b2);
/// ·, m2 a2²]`, `G = g [(m1 a1 + m2 l1) sin b1 + m2 a2 sin(b1 + b2), m2 a2 sin(b1 + b2)]`.
#[test]
fn a_file_without_title_and_point_masses_derive() {
    let text: String = double_pendulum()
        .lines()
        .filter(|l| !l.starts_with("title") && !l.starts_with("inertia"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(!text
        .lines()
        .any(|l| l.starts_with("title") || l.starts_with("inertia")));
    let model = parse("point_masses.toml", &text);
    assert_eq!(model.title, "double_pendulum");
    let d = derive(&model).unwrap();
    let value = |n: &str| model.params.iter().find(|p| p.name == n).unwrap().value;
    let (g, m1, m2, l1, a1, a2) = (
        value("g"),
        value("m1"),
        value("m2"),
        value("l1"),
        value("a1"),
        value("a2"),
    );
    let params: Vec<f64> = model.params.iter().map(|p| p.value).collect();
    for (b1, b2) in [(0.3, -0.7), (1.1, 2.0), (-2.5, 0.4)] {
        let v = Values {
            params: &params,
            coords: &[b1, b2],
            rates: &[0.0, 0.0],
            accels: &[0.0, 0.0],
            inputs: &[0.0, 0.0],
            extras: &[],
        };
        let c2 = f64::cos(b2);
        let want_m = [
            [
                m1 * a1 * a1 + m2 * (l1 * l1 + a2 * a2 + 2.0 * l1 * a2 * c2),
                m2 * (a2 * a2 + l1 * a2 * c2),
            ],
            [m2 * (a2 * a2 + l1 * a2 * c2), m2 * a2 * a2],
        ];
        let s12 = f64::sin(b1 + b2);
        let want_g = [
            g * ((m1 * a1 + m2 * l1) * f64::sin(b1) + m2 * a2 * s12),
            g * m2 * a2 * s12,
        ];
        for i in 0..2 {
            for (j, want) in want_m[i].iter().enumerate() {
                let got = d.lagrange.mass[i][j].eval(&v);
                assert!((got - want).abs() < 1e-12, "M[{i},{j}] {got} {want}");
            }
            let got = d.lagrange.gravity[i].eval(&v);
            assert!(
                (got - want_g[i]).abs() < 1e-12,
                "G[{i}] {got} {}",
                want_g[i]
            );
        }
    }
}

/// `cos` (`first`) or `sin` of `beta + beta2 + … + beta_k`, multiplied out by the angle sum
/// formulas, as signed products of sines and cosines (what a CAS script writes).
fn expanded_trig(k: usize, cosine: bool) -> Vec<(bool, Vec<String>)> {
    let name = |i: usize| {
        if i == 1 {
            "beta".to_string()
        } else {
            format!("beta{i}")
        }
    };
    // cos(S + b) = cos S cos b − sin S sin b;  sin(S + b) = sin S cos b + cos S sin b.
    let mut cos: Vec<(bool, Vec<String>)> = vec![(true, vec![format!("cos({})", name(1))])];
    let mut sin: Vec<(bool, Vec<String>)> = vec![(true, vec![format!("sin({})", name(1))])];
    for i in 2..=k {
        let (c, s) = (format!("cos({})", name(i)), format!("sin({})", name(i)));
        let with =
            |terms: &[(bool, Vec<String>)], f: &str, flip: bool| -> Vec<(bool, Vec<String>)> {
                terms
                    .iter()
                    .map(|(sign, fs)| {
                        let mut fs = fs.clone();
                        fs.push(f.to_string());
                        (*sign != flip, fs)
                    })
                    .collect()
            };
        let next_cos = [with(&cos, &c, false), with(&sin, &s, true)].concat();
        let next_sin = [with(&sin, &c, false), with(&cos, &s, false)].concat();
        (cos, sin) = (next_cos, next_sin);
    }
    if cosine {
        cos
    } else {
        sin
    }
}

/// `Σ ± (products) * rest` as text.
fn spelled(terms: &[(bool, Vec<String>)], rest: &str, negate: bool) -> String {
    let mut out = String::new();
    for (sign, fs) in terms {
        let plus = *sign != negate;
        if out.is_empty() {
            if !plus {
                out.push('-');
            }
        } else {
            out.push_str(if plus { " + " } else { " - " });
        }
        out.push_str(&fs.join("*"));
        out.push('*');
        out.push_str(rest);
    }
    out
}

/// The wheel with an `n`-link chain, each link's angular velocity written out expanded (its
/// body frame: `R_Y(S)ᵀ (θ̇, φ̇ sin θ, φ̇ cos θ) + (0, Ṡ, 0)`, `S = β1 + … + βk`).
fn machine_written_chain(n: usize) -> String {
    let text = family::wheel_chain(n);
    let mut out = String::new();
    let mut link = 0;
    for line in text.lines() {
        out.push_str(line);
        out.push('\n');
        if line.starts_with("name = \"link") {
            link += 1;
            let (c, s) = (expanded_trig(link, true), expanded_trig(link, false));
            let x = format!(
                "{} {}",
                spelled(&c, "theta_dot", false),
                spelled(&s, "cos(theta)*phi_dot", true).replacen('-', "- ", 1)
            );
            let z = format!(
                "{} + {}",
                spelled(&s, "theta_dot", false),
                spelled(&c, "cos(theta)*phi_dot", false)
            );
            let rates: Vec<String> = (1..=link)
                .map(|i| {
                    if i == 1 {
                        "beta_dot".into()
                    } else {
                        format!("beta{i}_dot")
                    }
                })
                .collect();
            let y = format!("phi_dot*sin(theta) + {}", rates.join(" + "));
            out.push_str(&format!("angular_velocity = [\"{x}\", \"{y}\", \"{z}\"]\n"));
        }
    }
    out
}

#[test]
fn a_machine_written_ten_link_chain_derives_and_equals_the_compact_one() {
    let text = machine_written_chain(10);
    let longest = text.lines().map(str::len).max().unwrap();
    assert!((50_000..400_000).contains(&longest), "{longest} bytes");
    // The written angular velocities are checked against the frames': one term's sign
    // flipped in 100 kB is caught.
    let last = text.rfind("angular_velocity").unwrap();
    let flip = last + text[last..].find(" + ").unwrap();
    let wrong = format!("{} - {}", &text[..flip], &text[flip + 3..]);
    let e = structured::derive(&parse("wrong.toml", &wrong))
        .map(|_| ())
        .unwrap_err();
    assert!(e.to_string().contains("angular_velocity"), "{e}");
    let written = parse("chain10_expanded.toml", &text);
    let compact = parse("chain10.toml", &family::wheel_chain(10));
    let a = structured::derive(&written).unwrap_or_else(|e| panic!("{e}"));
    let b = structured::derive(&compact).unwrap_or_else(|e| panic!("{e}"));
    let n = compact.n();
    assert_eq!(written.n(), n);
    let roots = |s: &structured::Structured| {
        let r = &s.newton_euler;
        let mut out: Vec<u32> = r.mass.iter().flatten().copied().collect();
        out.extend(&r.coriolis);
        out.extend(&r.gravity);
        out.extend(&r.forces);
        out.push(s.energy);
        out
    };
    let params: Vec<f64> = compact.params.iter().map(|p| p.value).collect();
    let coords = compact.coords.len();
    for k in 0..3 {
        let at = |i: usize, salt: f64| ((i as f64 + 1.0) * (0.37 + salt) + k as f64).sin() * 1.3;
        let leaf = |v: Var| match v {
            Var::Param(i) => params[i],
            Var::SinP(i) => params[i].sin(),
            Var::CosP(i) => params[i].cos(),
            Var::InvP(i) => 1.0 / params[i],
            Var::Sin(i) => at(i, 0.0).sin(),
            Var::Cos(i) => at(i, 0.0).cos(),
            Var::Coord(i) => at(i, 0.0),
            Var::Rate(i) => at(i + coords, 0.11),
            Var::Accel(i) => at(i + 2 * coords, 0.23),
            Var::Input(i) => at(i, 0.31),
            _ => f64::NAN,
        };
        let x = a.graph.eval_f64(&roots(&a), leaf);
        let y = b.graph.eval_f64(&roots(&b), leaf);
        assert_eq!(x.len(), n * n + 3 * n + 1);
        for (i, (p, q)) in x.iter().zip(&y).enumerate() {
            assert!(
                (p - q).abs() <= 1e-10 * (1.0 + q.abs()),
                "entry {i}: {p} against {q}"
            );
        }
    }
}

/// What a script's TOML writer makes of numbers: `mass = 0.7`, `gravity = [0, 0, -9.81]`,
/// `l1 = 0.6` for a parameter without a doc — and joints without reaction names. The same
/// equations as the file written with strings and tables.
#[test]
fn numbers_as_toml_numbers_and_parameters_as_values_mean_the_same() {
    let text = double_pendulum();
    let scripted = text
        .replace(
            "gravity = [\"0\", \"0\", \"-g\"]",
            "gravity = [0, 0, -9.81]",
        )
        .replace("mass = \"m2\"", "mass = 0.7")
        .replace(
            "l1 = { value = 0.6, doc = \"link 1 length [m]\", positive = true }",
            "l1 = 0.6",
        )
        .replace(
            "a2 = { value = 0.25, doc = \"hinge to link 2's centre [m]\" }",
            "a2 = 0.25",
        )
        .replace(
            "inertia = [\"I2\", \"I2\", \"I2\"]",
            "inertia = [0.02, 2e-2, 0.02]",
        )
        .replace("forces = [\"E_X\", \"E_Y\", \"E_Z\"]\n", "");
    let plain = text
        .replace(
            "gravity = [\"0\", \"0\", \"-g\"]",
            "gravity = [\"0\", \"0\", \"-981/100\"]",
        )
        .replace("mass = \"m2\"", "mass = \"7/10\"")
        .replace(
            "inertia = [\"I2\", \"I2\", \"I2\"]",
            "inertia = [\"0.02\", \"0.02\", \"0.02\"]",
        )
        .replace(
            "forces = [\"E_X\", \"E_Y\", \"E_Z\"]",
            "forces = [\"elbow_FX\", \"elbow_FY\", \"elbow_FZ\"]",
        );
    assert!(scripted.contains("mass = 0.7") && !scripted.contains("E_X"));
    let a = derive(&parse("scripted.toml", &scripted)).unwrap();
    let b = derive(&parse("plain.toml", &plain)).unwrap();
    let names = |m: &Model| m.params.iter().map(|p| p.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a.model), names(&b.model));
    assert_eq!(
        a.model.joints[1].forces,
        ["elbow_FX", "elbow_FY", "elbow_FZ"]
    );
    assert_eq!(a.lagrange.mass, b.lagrange.mass);
    assert_eq!(a.lagrange.coriolis, b.lagrange.coriolis);
    assert_eq!(a.lagrange.gravity, b.lagrange.gravity);
    assert_eq!(a.reactions, b.reactions);
    // A number in a string position still reads as a number; a typo in a parameter table is
    // still named.
    let e = Model::parse(
        Path::new("typo.toml"),
        &text.replace("value = 0.6", "vaule = 0.6"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("unknown field `vaule`"), "{e}");
}

/// Several `[[loads]]` on one body — torques, and forces each at its own point — are the body's
/// own torque and force: the same equations as one force through the centre of mass with the
/// couples of the points written out (`(p − c) × F`).
#[test]
fn several_loads_on_one_body_are_their_sum() {
    let text = double_pendulum();
    let loaded = format!(
        "{text}\n[[loads]]\nbody = \"link2\"\nforce = [\"tau1\", \"0\", \"0\"]\nforce_at = [\"0\", \"0\", \"a2\"]\n\n\
         [[loads]]\nbody = \"link2\"\ntorque = [\"0\", \"tau1\", \"0\"]\nforce = [\"0\", \"0\", \"-tau2\"]\nforce_at = [\"a1\", \"0\", \"0\"]\n"
    );
    // r1 = (0, 0, a2), F1 = (tau1, 0, 0): r1 × F1 = (0, a2 tau1, 0); r2 = (a1, 0, 0),
    // F2 = (0, 0, -tau2): r2 × F2 = (0, a1 tau2, 0).
    let written = text.replacen(
        "torque = [\"0\", \"tau2\", \"0\"]",
        "torque = [\"0\", \"tau2 + tau1 + a2*tau1 + a1*tau2\", \"0\"]\nforce = [\"tau1\", \"0\", \"-tau2\"]",
        1,
    );
    assert_ne!(written, text);
    let a = derive(&parse("loaded.toml", &loaded)).unwrap();
    let b = derive(&parse("written.toml", &written)).unwrap();
    assert!(!a.lagrange.forces[1].is_zero());
    assert_eq!(a.lagrange.forces, b.lagrange.forces);
    assert_eq!(a.newton_euler.forces, b.newton_euler.forces);
    assert_eq!(a.lagrange.mass, b.lagrange.mass);
    let e = Model::parse(
        Path::new("x.toml"),
        &format!("{text}\n[[loads]]\nbody = \"rim\"\n"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("load on 'rim', which is no body"), "{e}");
}
