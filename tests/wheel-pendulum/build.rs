//! Generates the model's dynamics into OUT_DIR, as a user's crate would (prost-build style).
//! Symbolica runs here only; the crate itself depends on `unicycle-dynamics` alone.

fn main() {
    if let Err(e) = unicycle_codegen::Config::new().compile("models/wheel_pendulum.toml") {
        println!("cargo:warning={e}");
        std::process::exit(1);
    }
}
