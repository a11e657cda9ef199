//! The fixed helpers every solver carries, kept as plain Rust files in `runtime/` (as cxx keeps
//! its builtins): they read as ordinary code, and the tests here and in [`super::kkt`] compile,
//! lint and check them like any other.

use proc_macro2::TokenStream;

/// `sqrt`, `clamp`, `abs` and `support_of`.
pub(in crate::emit) fn scalar() -> TokenStream {
    parse(include_str!("runtime/scalar.rs"))
}

/// The triangular sweeps with a packed factor, and the dot products.
pub(in crate::emit) fn sweeps() -> TokenStream {
    let mut t = parse(include_str!("runtime/sweeps.rs"));
    t.extend(parse(include_str!("runtime/dot.rs")));
    t
}

/// The products with the eigenbasis and the KKT solve through it, and the dot products.
pub(in crate::emit) fn basis() -> TokenStream {
    let mut t = parse(include_str!("runtime/basis.rs"));
    t.extend(parse(include_str!("runtime/dot.rs")));
    t
}

/// The z step of soft rows.
pub(in crate::emit) fn soft() -> TokenStream {
    parse(include_str!("runtime/soft.rs"))
}

/// The exact finish's guess and small solve.
pub(in crate::emit) fn exact() -> TokenStream {
    parse(include_str!("runtime/exact.rs"))
}

/// The exact finish's walk over the problem's kernels.
pub(in crate::emit) fn finish() -> TokenStream {
    parse(include_str!("runtime/finish.rs"))
}

/// The tokens of a runtime file. It cannot fail: the files are Rust that the tests below
/// compile, and Rust source always lexes.
fn parse(source: &str) -> TokenStream {
    source
        .parse()
        .expect("the runtime files are Rust, which the tests compile")
}

#[cfg(test)]
mod tests {
    mod f64_helpers {
        #![allow(dead_code, reason = "each test uses part of the helpers")]
        pub type Real = f64;
        include!("runtime/scalar.rs");
        pub fn root(x: Real) -> Real {
            sqrt(x)
        }
        pub fn clamped(v: Real, lo: Real, hi: Real) -> Real {
            clamp(v, lo, hi)
        }
        pub fn magnitude(x: Real) -> Real {
            abs(x)
        }
        pub fn box_support(d: Real, lo: Real, hi: Real) -> Real {
            support_of(d, lo, hi)
        }
    }
    mod soft_helpers {
        #![allow(dead_code, reason = "each test uses part of the helpers")]
        pub type Real = f64;
        const NV: usize = 2;
        const NS: usize = 2;
        const HORIZON: usize = 2;
        const NC: usize = NV + HORIZON * NS + HORIZON * SOFT_NE;
        const SOFT_NE: usize = 1;
        const SOFT_OUTPUT_BASE: usize = NV + HORIZON * NS;
        const SOFT_L1: [Real; NS + SOFT_NE] = [Real::INFINITY, 1.0, 3.0];
        const SOFT_L2: [Real; NS + SOFT_NE] = [0.0, 4.0, 0.5];
        include!("runtime/soft.rs");
        pub fn step(v: Real, lo: Real, hi: Real, w1: Real, w2x2: Real, rho: Real) -> Real {
            soft_clamp(v, lo, hi, w1, w2x2, rho)
        }
        pub fn weights(i: usize) -> (Real, Real) {
            soft_weights(i)
        }
    }
    mod f32_helpers {
        #![allow(dead_code, reason = "each test uses part of the helpers")]
        pub type Real = f32;
        include!("runtime/scalar.rs");
        pub fn root(x: Real) -> Real {
            sqrt(x)
        }
    }

    #[test]
    fn sqrt_is_correctly_rounded_on_a_range_of_magnitudes() {
        for e in -300..300 {
            for m in [1.0, 1.5, 2.0, 3.7, 9.99] {
                let x = m * 10f64.powi(e);
                let (got, want) = (f64_helpers::root(x), x.sqrt());
                assert!(
                    (got - want).abs() <= 2.0 * f64::EPSILON * want,
                    "{x}: {got} vs {want}"
                );
            }
        }
        for e in -30..30 {
            let x = 2.5 * 10f32.powi(e);
            let (got, want) = (f32_helpers::root(x), x.sqrt());
            assert!(
                (got - want).abs() <= 2.0 * f32::EPSILON * want,
                "{x}: {got} vs {want}"
            );
        }
        assert_eq!(f64_helpers::root(0.0), 0.0);
        assert_eq!(f64_helpers::root(-1.0), 0.0);
        assert_eq!(f64_helpers::root(f64::INFINITY), f64::INFINITY);
        assert!(f64_helpers::root(f64::NAN).is_nan());
    }

    #[test]
    fn clamp_keeps_values_inside_and_moves_the_others_to_the_bound() {
        assert_eq!(f64_helpers::clamped(0.5, -1.0, 1.0), 0.5);
        assert_eq!(f64_helpers::clamped(-3.0, -1.0, 1.0), -1.0);
        assert_eq!(f64_helpers::clamped(3.0, -1.0, f64::INFINITY), 3.0);
        assert_eq!(f64_helpers::clamped(3.0, -1.0, 1.0), 1.0);
    }

    #[test]
    fn abs_and_the_support_of_a_box() {
        use f64_helpers::{box_support, magnitude};
        assert_eq!(magnitude(-2.5), 2.5);
        assert_eq!(magnitude(3.0), 3.0);
        assert_eq!(box_support(2.0, -1.0, 3.0), 6.0);
        assert_eq!(box_support(-2.0, -1.0, 3.0), 2.0);
        // No weight, no contribution, even from an infinite bound.
        assert_eq!(box_support(0.0, f64::NEG_INFINITY, f64::INFINITY), 0.0);
        assert_eq!(box_support(1.0, 0.0, f64::INFINITY), f64::INFINITY);
    }

    #[test]
    fn the_soft_z_step_minimises_penalty_plus_proximal_term() {
        use soft_helpers::{step, weights};
        let (lo, hi, rho) = (-1.0, 1.0, 2.0);
        // Inside: unchanged. A hard row (w1 infinite) is the clamp.
        assert_eq!(step(0.5, lo, hi, 1.0, 4.0, rho), 0.5);
        assert_eq!(step(3.0, lo, hi, f64::INFINITY, 0.0, rho), 1.0);
        assert_eq!(step(-3.0, lo, hi, f64::INFINITY, 0.0, rho), -1.0);
        // Excess 2 past hi: rho * 2 = 4 > w1 = 1, so (4 - 1) / (2 + 4) = 0.5 of it stays.
        assert_eq!(step(3.0, lo, hi, 1.0, 4.0, rho), 1.5);
        assert_eq!(step(-3.0, lo, hi, 1.0, 4.0, rho), -1.5);
        // A small excess the exact penalty absorbs whole.
        assert_eq!(step(1.2, lo, hi, 1.0, 4.0, rho), 1.0);
        // Against a brute-force minimiser of w1 |e| + w2 e^2 + rho / 2 (z - v)^2.
        for v in [-4.0, -1.3, 0.0, 1.1, 2.5, 7.0] {
            let cost = |z: f64| {
                let e = (z - hi).max(lo - z).max(0.0);
                e + 2.0 * e * e + rho / 2.0 * (z - v) * (z - v)
            };
            let z = step(v, lo, hi, 1.0, 4.0, rho);
            for dz in [-1e-3, 1e-3] {
                assert!(cost(z) <= cost(z + dz), "v = {v}: z = {z}");
            }
        }
        assert!(step(f64::NAN, lo, hi, 1.0, 4.0, rho).is_nan());
        // Input rows are hard; state rows take their state's weights, stage after stage.
        assert_eq!(weights(1), (f64::INFINITY, 0.0));
        assert_eq!(weights(2), (f64::INFINITY, 0.0));
        assert_eq!(weights(5), (1.0, 4.0));
        // Then the output rows, one per stage here, with their row of E's weights; past
        // them every row is hard.
        assert_eq!(weights(6), (3.0, 0.5));
        assert_eq!(weights(7), (3.0, 0.5));
        assert_eq!(weights(8), (f64::INFINITY, 0.0));
    }

    #[test]
    fn runtime_files_parse_as_items() {
        for tokens in [
            super::scalar(),
            super::sweeps(),
            super::basis(),
            super::exact(),
            super::finish(),
            super::soft(),
        ] {
            syn::parse2::<syn::File>(tokens).unwrap();
        }
    }
}
