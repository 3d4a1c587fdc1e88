//! Derivation time per model (issue goal: the unicycle's Lagrange equations in ≤ 50 ms).
//! Run: `cargo bench -p unicycle-derive --bench derive`.

use unicycle_derive::{derive, Model};

fn main() {
    divan::main();
}

fn load(name: &str) -> Model {
    let path = format!("{}/../models/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Model::load(path.as_ref()).expect("bundled model")
}

#[divan::bench(args = ["wheel", "wheel_frame", "unicycle"], sample_count = 20)]
fn lagrange(bencher: divan::Bencher, name: &str) {
    let model = load(name);
    bencher.bench(|| derive(divan::black_box(&model)).expect("derives"));
}
