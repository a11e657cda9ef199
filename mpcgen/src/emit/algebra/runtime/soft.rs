// The z step of rows with a soft bound, copied verbatim into every solver that has one. Plain
// Rust over the generated module's `Real`, `NV`, `NS`, `HORIZON`, `SOFT_NE`, `SOFT_OUTPUT_BASE`,
// `SOFT_L1` and `SOFT_L2`, compiled and checked by mpcgen's own tests (`emit::runtime::tests`).

/// The z step of a row with bounds `[lo, hi]` whose violation costs `w1 |e| + w2 e^2`, given
/// `v = zr + y / rho` and `w2x2 = 2 w2`: the minimiser of that penalty plus
/// `rho / 2 (z - v)^2`. Inside the bounds it is `v`; outside, the bound plus what is left of
/// the excess once the exact penalty `w1` has pulled it back, shrunk by the quadratic one. An
/// infinite `w1` is a hard bound (the plain clamp). NaN passes through, as in `clamp`.
#[inline(always)]
fn soft_clamp(v: Real, lo: Real, hi: Real, w1: Real, w2x2: Real, rho: Real) -> Real {
    if v > hi {
        let excess = (rho * (v - hi) - w1) / (rho + w2x2);
        if excess > 0.0 { hi + excess } else { hi }
    } else if v < lo {
        let excess = (rho * (lo - v) - w1) / (rho + w2x2);
        if excess > 0.0 { lo - excess } else { lo }
    } else {
        v
    }
}

/// `(w1, 2 w2)` of constraint row `i`: the input and rate rows are hard (`w1` infinite), a
/// state row has its state's weights, an output row its row of `E`'s.
///
/// `checked_rem`: without state or output rows `NS` or `SOFT_NE` is 0, and the branch that
/// would divide by it is never taken.
#[inline(always)]
fn soft_weights(i: usize) -> (Real, Real) {
    let entry = if (NV..NV + HORIZON * NS).contains(&i) {
        (i - NV).checked_rem(NS)
    } else if (SOFT_OUTPUT_BASE..SOFT_OUTPUT_BASE + HORIZON * SOFT_NE).contains(&i) {
        (i - SOFT_OUTPUT_BASE).checked_rem(SOFT_NE).map(|r| NS + r)
    } else {
        None
    };
    match entry.and_then(|e| SOFT_L1.get(e).zip(SOFT_L2.get(e))) {
        Some((&w1, &w2x2)) => (w1, w2x2),
        None => (Real::INFINITY, 0.0),
    }
}
