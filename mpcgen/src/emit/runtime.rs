//! The fixed helpers every solver carries, kept as plain Rust files in `runtime/` (as cxx keeps
//! its builtins): they read as ordinary code, and the tests here and in [`super::kkt`] compile,
//! lint and check them like any other.

use proc_macro2::TokenStream;

use crate::error::{Error, Location};

/// `sqrt`, `clamp`, `abs` and `support_of`.
pub(super) fn scalar(file: &str) -> Result<TokenStream, Error> {
    parse(include_str!("runtime/scalar.rs"), "scalar.rs", file)
}

/// The triangular sweeps with a packed factor, and the dot products.
pub(super) fn sweeps(file: &str) -> Result<TokenStream, Error> {
    let mut t = parse(include_str!("runtime/sweeps.rs"), "sweeps.rs", file)?;
    t.extend(parse(include_str!("runtime/dot.rs"), "dot.rs", file)?);
    Ok(t)
}

/// The products with the eigenbasis and the KKT solve through it, and the dot products.
pub(super) fn basis(file: &str) -> Result<TokenStream, Error> {
    let mut t = parse(include_str!("runtime/basis.rs"), "basis.rs", file)?;
    t.extend(parse(include_str!("runtime/dot.rs"), "dot.rs", file)?);
    Ok(t)
}

/// The exact finish's guess and small solve.
pub(super) fn exact(file: &str) -> Result<TokenStream, Error> {
    parse(include_str!("runtime/exact.rs"), "exact.rs", file)
}

fn parse(source: &str, name: &str, file: &str) -> Result<TokenStream, Error> {
    source.parse().map_err(|e| {
        Location::whole_file(file)
            .error(format!(
                "internal error: mpcgen's runtime file {name} does not parse ({e}); please report"
            ))
            .into()
    })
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
    fn runtime_files_parse_as_items() {
        for tokens in [
            super::scalar("t.toml"),
            super::sweeps("t.toml"),
            super::exact("t.toml"),
        ] {
            syn::parse2::<syn::File>(tokens.unwrap()).unwrap();
        }
    }
}
