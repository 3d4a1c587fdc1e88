#![no_std]

use unicycle_dynamics::unicycle::{Model, Params};

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

/// C entry point: writes the unicycle's accelerations; returns 0 on success.
#[no_mangle]
pub extern "C" fn unicycle_accel(q: &[f64; 5], u: &[f64; 5], tau: &[f64; 2], out: &mut [f64; 5]) -> i32 {
    let Ok(model) = Model::new(Params::default()) else { return 1 };
    match model.forward_dynamics(q, u, tau) {
        Ok(a) => {
            *out = a;
            0
        }
        Err(_) => 2,
    }
}
