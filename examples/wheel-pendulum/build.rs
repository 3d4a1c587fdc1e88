//! Generates the model's dynamics into OUT_DIR, as a user's crate would (prost-build style).
//! Symbolica runs here only; the crate itself depends on `unicycle-dynamics` alone.

fn main() {
    // The pendulum is small (expanded form); the six-link chain is derived in structured form;
    // the double pendulum stands on a fixed base (no contact coordinates).
    for model in [
        "models/wheel_pendulum.toml",
        "models/wheel_chain_6.toml",
        "models/double_pendulum.toml",
        "models/gyro_arm.toml",
        "models/gyro_arm_rotor.toml",
        // Robots described in URDF, through the same Config.
        "models/tilted_pendulum.urdf",
        "models/tilted_arm.urdf",
        "models/spatial_chain.urdf",
        "models/branched_arm.urdf",
        // A model file importing a URDF: the unicycle's links from it, base and wheel here.
        "models/unicycle_robot.toml",
    ] {
        if let Err(e) = unicycle_codegen::Config::new().compile(model) {
            println!("cargo:warning={e}");
            std::process::exit(1);
        }
    }
}
