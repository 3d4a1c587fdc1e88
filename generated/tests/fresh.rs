//! With feature `regenerate`: the committed generated code — `src/models/<model>.rs`, `c/`, `matlab/`
//! — equals what build.rs just generated from `../models` (rust-analyzer's "generated file is
//! fresh" pattern), file for file, with no file missing or left over. On failure, update them
//! with `UNICYCLE_BLESS=1 cargo build -p unicycle-dynamics --features regenerate`.
#![cfg(feature = "regenerate")]

use std::collections::BTreeMap;
use std::path::Path;

/// Every file under `dir`, by path relative to it.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = entry.expect("directory entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p
                    .strip_prefix(dir)
                    .expect("under dir")
                    .display()
                    .to_string();
                out.insert(rel, std::fs::read(&p).expect("readable"));
            }
        }
    }
    out
}

#[test]
fn committed_sources_equal_regenerated() {
    let built = Path::new(env!("OUT_DIR"));
    let committed = Path::new(env!("CARGO_MANIFEST_DIR"));
    for lang in ["c", "matlab"] {
        let (b, c) = (tree(&built.join(lang)), tree(&committed.join(lang)));
        assert_eq!(
            b.keys().collect::<Vec<_>>(),
            c.keys().collect::<Vec<_>>(),
            "generated/{lang}: the set of files differs; rerun with UNICYCLE_BLESS=1"
        );
        for (path, bytes) in &b {
            assert!(
                Some(bytes) == c.get(path),
                "generated/{lang}/{path} is stale: run `UNICYCLE_BLESS=1 cargo build -p unicycle-dynamics --features regenerate`"
            );
        }
    }
    // The Rust modules: the committed ones that the crate compiles without the feature.
    let (b, c) = (
        tree(&built.join("src/models")),
        tree(&committed.join("src/models")),
    );
    assert!(!b.is_empty());
    for (path, bytes) in &b {
        assert!(
            Some(bytes) == c.get(path),
            "generated/src/models/{path} is stale: run `UNICYCLE_BLESS=1 cargo build -p unicycle-dynamics --features regenerate`"
        );
    }
}
