//! With feature `regenerate`: the committed `src/<model>.rs` equal what build.rs just generated
//! from `../models` (rust-analyzer's "generated file is fresh" pattern). On failure, update them
//! with `UNICYCLE_BLESS=1 cargo build -p unicycle-dynamics --features regenerate`.
#![cfg(feature = "regenerate")]

macro_rules! fresh {
    ($name:literal) => {{
        let built = include_str!(concat!(env!("OUT_DIR"), "/", $name, ".rs"));
        let committed = include_str!(concat!("../src/", $name, ".rs"));
        assert!(
            built == committed,
            "generated/src/{}.rs is stale: run `UNICYCLE_BLESS=1 cargo build -p unicycle-dynamics --features regenerate`",
            $name
        );
    }};
}

#[test]
fn committed_sources_equal_regenerated() {
    fresh!("wheel");
    fresh!("wheel_frame");
    fresh!("unicycle");
}
