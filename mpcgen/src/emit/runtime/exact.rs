// The exact finish's active-set guess and small solve, copied verbatim into every solver that
// polishes (its sweeps are those of `sweeps.rs`). Plain Rust over the generated module's
// `Real`, `MAX_ACTIVE` and `sqrt`, so that mpcgen's own tests compile, lint and
// check it (`emit::polish::tests`).

/// Which bound the active-set guess puts a row at, from its `z` and `w = y / rho`: `-1` the
/// lower (`z - lo < -w`), `1` the upper (`hi - z < w`), `0` neither. An infinite bound is never
/// active, as `z - lo` or `hi - z` is then infinite.
fn side_of(z: Real, w: Real, lo: Real, hi: Real) -> i8 {
    if z - lo < -w {
        -1
    } else if hi - z < w {
        1
    } else {
        0
    }
}

/// Solves `S x = b` in place for the leading `k x k` block of `s` (its lower triangle), by
/// Cholesky in place. False, leaving `x` unusable, when a pivot falls to rounding level (16
/// machine epsilons of its diagonal entry): the active rows are then dependent, and their
/// multipliers not unique. Nearly dependent rows pass; the check of the answer judges them.
fn solve_gram(s: &mut [[Real; MAX_ACTIVE]; MAX_ACTIVE], b: &mut [Real; MAX_ACTIVE], k: usize) -> bool {
    let k = if k < MAX_ACTIVE { k } else { MAX_ACTIVE };
    for j in 0..k {
        let mut d = s[j][j];
        for p in 0..j {
            d -= s[j][p] * s[j][p];
        }
        if !(d > 16.0 * Real::EPSILON * s[j][j]) {
            return false;
        }
        let d = sqrt(d);
        s[j][j] = d;
        for i in j + 1..k {
            let mut v = s[i][j];
            for p in 0..j {
                v -= s[i][p] * s[j][p];
            }
            s[i][j] = v / d;
        }
    }
    for j in 0..k {
        let mut v = b[j];
        for p in 0..j {
            v -= s[j][p] * b[p];
        }
        b[j] = v / s[j][j];
    }
    for j in (0..k).rev() {
        let mut v = b[j];
        for p in j + 1..k {
            v -= s[p][j] * b[p];
        }
        b[j] = v / s[j][j];
    }
    true
}
