//! Two generated solvers exported to C: the quadcopter of the main example (`quad.toml`, C
//! names `quad_*`, declared in `quad.h`) and a double integrator with soft bounds, rates and
//! run-time data (`di.toml`, `di_*`, `di.h`). The problem files' `[c_api]` tables ask for the C
//! functions; `mpcgen emit FILE.toml --c-header FILE.h` wrote the headers. Nothing else is
//! needed: the crate is these two macro calls, built as a static library.
//!
//! On a target without an operating system (a Cortex-M's `thumbv7em-none-eabihf`) the library
//! is `no_std` and brings the panic handler such a target needs; the solvers cannot panic (the
//! no-panic proof of the tests covers the C functions), so it is never called.
#![cfg_attr(target_os = "none", no_std)]

/// The quadcopter (`quad.toml`, horizon 10).
pub mod quad {
    mpcgen_macros::mpc_solver!("quad.toml");
}

/// The double integrator of `di.toml`.
pub mod di {
    mpcgen_macros::mpc_solver!("di.toml");
}

#[cfg(target_os = "none")]
#[panic_handler]
fn halt(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
