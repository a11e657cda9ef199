// Scalar helpers every generated solver carries, copied verbatim. Plain Rust over the
// generated module's `Real`, compiled, linted and checked by mpcgen's own tests
// (`emit::runtime::tests`). Line comments do not reach the generated code; doc comments do.

/// Square root for `core`-only code (no `std`): an exponent-halving first guess and five
/// Newton steps, to full precision for the stopping thresholds. Zero for zero and negative
/// arguments; NaN stays NaN (a residual that is not a number is not reported as 0).
fn sqrt(x: Real) -> Real {
    if x.is_nan() {
        return x;
    }
    if !(x > 0.0) {
        return 0.0;
    }
    if x == Real::INFINITY {
        return x;
    }
    let mut y = Real::from_bits((x.to_bits() >> 1) + ((1.0 as Real).to_bits() >> 1));
    let mut i = 0;
    while i < 5 {
        y = 0.5 * (y + x / y);
        i += 1;
    }
    y
}

/// `v` clamped to `[lo, hi]` (NaN passes through: it fails both comparisons).
#[inline(always)]
fn clamp(v: Real, lo: Real, hi: Real) -> Real {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

/// `|x|` for `core`-only code.
#[inline(always)]
fn abs(x: Real) -> Real {
    if x < 0.0 { -x } else { x }
}

/// `max over v in [lo, hi] of d v`: `hi d` for a positive `d`, `lo d` for a negative one, and
/// 0 for 0 (so that an infinite bound with no weight adds nothing).
#[inline(always)]
fn support_of(d: Real, lo: Real, hi: Real) -> Real {
    if d > 0.0 {
        hi * d
    } else if d < 0.0 {
        lo * d
    } else {
        0.0
    }
}
