//! `docs/model-language.md` against the loader: every key the loader accepts, in every table,
//! is documented in that table's section, and every complete model file in it derives. The
//! accepted keys are not listed here by hand: the loader says them itself, in its error for
//! an unknown key (serde's "expected one of ..."), so a key added to the loader and not to the
//! reference fails this test.

use std::path::{Path, PathBuf};

use unicycle_derive::Model;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// The keys the loader accepts where `text` (which it must refuse for the key `zz_probe`)
/// puts that key.
fn accepted(path: &Path, text: &str) -> Vec<String> {
    let e = Model::parse(path, text)
        .map(|_| ())
        .expect_err("the probe key was accepted")
        .to_string();
    let (_, list) = e
        .split_once("unknown field `zz_probe`")
        .unwrap_or_else(|| panic!("not an unknown-key error: {e}"));
    list.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// `text` with `zz_probe = 1` put in the first table headed `header` (or, for an inline
/// table, `key = { zz_probe = 1, ...`).
fn probe(text: &str, header: &str) -> String {
    if let Some(inline) = header.strip_suffix(" = {") {
        let at = format!("{inline} = {{ ");
        assert!(text.contains(&at), "no inline table {inline}");
        return text.replacen(&at, &format!("{at}zz_probe = 1, "), 1);
    }
    if header.is_empty() {
        return format!("zz_probe = 1\n{text}");
    }
    let line = format!("\n{header}\n");
    assert!(text.contains(&line), "no table {header}");
    text.replacen(&line, &format!("{line}zz_probe = 1\n"), 1)
}

/// The reference's section for a table: from its heading to the next `## `.
fn section<'a>(doc: &'a str, heading: &str) -> &'a str {
    let start = doc
        .find(&format!("\n## {heading}\n"))
        .unwrap_or_else(|| panic!("docs/model-language.md has no section '## {heading}'"));
    let rest = &doc[start + 1..];
    let end = rest[3..].find("\n## ").map_or(rest.len(), |e| e + 3);
    &rest[..end]
}

#[test]
fn every_key_the_loader_accepts_is_documented() {
    let doc = read("docs/model-language.md");
    let wheel = read("models/wheel.toml");
    let unicycle = read("models/unicycle.toml");
    let whipple = read("models/whipple.toml");
    let arm = read("cli/tests/data/arm_bead.toml");
    let four_bar = read("cli/tests/data/four_bar.toml");
    let import = read("cli/tests/data/diff_drive/diff_drive.toml");
    let import_path = root().join("cli/tests/data/diff_drive/probe.toml");
    let plain = Path::new("probe.toml");
    let with_load = format!("{import}\n[[loads]]\nbody = \"left_wheel\"\n");
    // (section heading, model text, where the probe goes, the file's path)
    let tables: Vec<(&str, &str, &str, &Path)> = vec![
        ("Top level", &wheel, "", plain),
        ("`[parameters]`", &wheel, "g = {", plain),
        ("`[coordinates]`", &wheel, "[coordinates]", plain),
        ("`[[constraints]]`", &wheel, "[[constraints]]", plain),
        ("`[[frames]]`", &wheel, "[[frames]]", plain),
        ("`[[bodies]]`", &wheel, "[[bodies]]", plain),
        ("`spin`", &wheel, "spin = {", plain),
        ("`shape`", &wheel, "shape = {", plain),
        ("`[[joints]]`", &unicycle, "[[joints]]", plain),
        ("`[[wheels]]`", &whipple, "[[wheels]]", plain),
        ("`[[loops]]`", &four_bar, "[[loops]]", plain),
        ("`[transformations]`", &wheel, "psi = {", plain),
        ("`[printed]`", &wheel, "[printed]", plain),
        (
            "`[generalized_forces]`",
            &wheel,
            "[generalized_forces]",
            plain,
        ),
        ("Importing a URDF", &import, "", &import_path),
        ("`[[loads]]`", &with_load, "[[loads]]", &import_path),
    ];
    let _ = &arm;
    let mut missing = Vec::new();
    for (heading, text, at, path) in &tables {
        let probed = probe(text, at);
        let section = section(&doc, heading);
        let keys = if *heading == "`[generalized_forces]`" {
            // A map from coordinate names: no fixed keys, the probe is an unknown coordinate.
            assert!(Model::parse(path, &probed).is_err());
            continue;
        } else {
            accepted(path, &probed)
        };
        assert!(!keys.is_empty(), "{heading}: no keys read");
        for k in keys {
            if !section.contains(&format!("`{k}`")) {
                missing.push(format!("{heading}: `{k}`"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "keys the loader accepts but docs/model-language.md does not document:\n{}",
        missing.join("\n")
    );
}

/// Each ```toml block of the reference that is a whole model file (it starts with `name =`)
/// loads and derives; every other block is valid TOML.
#[test]
fn every_example_in_the_reference_derives() {
    let doc = read("docs/model-language.md");
    let mut models = 0;
    for (k, block) in doc.split("```toml\n").skip(1).enumerate() {
        let block = &block[..block.find("```").expect("unclosed block")];
        if let Err(e) = block.parse::<toml::Table>() {
            panic!("block {k} is not TOML: {e}\n{block}");
        }
        if !block.trim_start().starts_with("name =")
            && !block.lines().any(|l| l.starts_with("name ="))
        {
            continue;
        }
        if block.lines().next().is_some_and(|l| l.starts_with('[')) {
            continue;
        }
        let model = Model::parse(&root().join(format!("docs/example{k}.toml")), block)
            .unwrap_or_else(|e| panic!("block {k} does not load: {e}\n{block}"));
        unicycle_derive::derive_as(&model, None)
            .unwrap_or_else(|e| panic!("block {k} does not derive: {e}"));
        models += 1;
    }
    assert!(
        models >= 3,
        "only {models} complete models in the reference"
    );
}
