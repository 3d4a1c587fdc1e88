//! `docs/equations/<model>.md` must be what `unicycle derive --docs docs/equations` writes now
//! (set `UNICYCLE_BLESS=1` to rewrite them).

mod common;

use std::path::PathBuf;

#[test]
fn equations_documents_are_fresh() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut stale = Vec::new();
    // The thesis' models (expanded) and the bicycle (structured, over shared subexpressions).
    for name in common::MODELS.into_iter().chain(["whipple"]) {
        let d = unicycle_derive::derive_as(&common::load(name), None).unwrap();
        let want = d.document();
        let path = root.join(format!("docs/equations/{name}.md"));
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        if have != want {
            if std::env::var_os("UNICYCLE_BLESS").is_some() {
                unicycle_derive::output::write_atomic(&path, want.as_bytes()).unwrap();
            } else {
                stale.push(path.display().to_string());
            }
        }
    }
    assert!(
        stale.is_empty(),
        "stale: {stale:?}; run `cargo run -p unicycle -- derive --docs docs/equations` (or UNICYCLE_BLESS=1 cargo test)"
    );
}
