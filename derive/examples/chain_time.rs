use std::path::Path;
fn main() {
    for n in 1..=8 {
        let text = unicycle_derive::family::wheel_chain(n);
        let t0 = std::time::Instant::now();
        let m = unicycle_derive::Model::parse(Path::new("chain.toml"), &text)
            .unwrap_or_else(|e| panic!("{e}"));
        let s = unicycle_derive::structured::derive(&m).unwrap_or_else(|e| panic!("{e}"));
        println!(
            "N={n} nodes={} t={:?} {}",
            s.graph.len(),
            t0.elapsed(),
            s.agreement.describe()
        );
    }
}
