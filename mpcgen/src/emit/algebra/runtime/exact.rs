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

/// The largest magnitude among `x` (0 for none).
fn max_abs<'a>(x: impl IntoIterator<Item = &'a Real>) -> Real {
    let mut largest: Real = 0.0;
    for &v in x {
        largest = if abs(v) > largest { abs(v) } else { largest };
    }
    largest
}

/// `sum |a_i| |b_i|`, the size of the terms of `a'b`, for a rounding scale: four independent
/// sums, which vectorise (a single running sum waits on each addition).
fn abs_dot(a: &[Real], b: &[Real]) -> Real {
    let (ac, ar) = a.as_chunks::<4>();
    let (bc, br) = b.as_chunks::<4>();
    let mut size = [0.0; 4];
    for (x, y) in ac.iter().zip(bc) {
        for t in 0..4 {
            size[t] += abs(x[t]) * abs(y[t]);
        }
    }
    let mut tail = 0.0;
    for (x, y) in ar.iter().zip(br) {
        tail += abs(*x) * abs(*y);
    }
    (size[0] + size[2]) + (size[1] + size[3]) + tail
}

/// Factors rows `from..k` of `S` in place (its lower triangle, by Cholesky, row by row), the
/// rows before `from` already factored. `Err(j)` when pivot `j` falls to rounding level (16
/// machine epsilons of its diagonal entry): active row `j` is then a combination of the rows
/// before it, and its multiplier is not determined; rows before `j` are factored, and row `j`
/// holds the entries left of its pivot. Nearly dependent rows pass; the check of the answer
/// judges them. Each entry is computed as a column-by-column Cholesky would, so a factor
/// extended row by row is the factor computed anew, to the bit.
fn factor_rows(
    s: &mut [[Real; MAX_ACTIVE]; MAX_ACTIVE],
    from: usize,
    k: usize,
) -> Result<(), usize> {
    let k = if k < MAX_ACTIVE { k } else { MAX_ACTIVE };
    for i in from..k {
        for j in 0..i {
            let mut v = s[i][j];
            for p in 0..j {
                v -= s[i][p] * s[j][p];
            }
            s[i][j] = v / s[j][j];
        }
        let mut d = s[i][i];
        for p in 0..i {
            d -= s[i][p] * s[i][p];
        }
        if !(d > 16.0 * Real::EPSILON * s[i][i]) {
            return Err(i);
        }
        s[i][i] = sqrt(d);
    }
    Ok(())
}

/// Solves `S x = b` in place for the leading `k x k` block of `S`, with its Cholesky factor in
/// the lower triangle of `s` ([`factor_rows`]). Both sweeps read the factor by rows and keep
/// no running sum from one entry to the next: forward each entry is a [`dot`] with four
/// accumulators, backward each solved entry is taken out of the ones before it at once. A
/// single running sum would wait on every addition, `k^2` of them in a row.
fn substitute(s: &[[Real; MAX_ACTIVE]; MAX_ACTIVE], b: &mut [Real; MAX_ACTIVE], k: usize) {
    let k = if k < MAX_ACTIVE { k } else { MAX_ACTIVE };
    for j in 0..k {
        let (done, rest) = b.split_at_mut(j);
        if let Some(v) = rest.first_mut() {
            *v = (*v - dot(&s[j][..j], done)) / s[j][j];
        }
    }
    for j in (0..k).rev() {
        let (before, rest) = b.split_at_mut(j);
        let Some(v) = rest.first_mut() else {
            continue;
        };
        *v /= s[j][j];
        for (t, l) in before.iter_mut().zip(&s[j]) {
            *t -= *l * *v;
        }
    }
}

/// After [`factor_rows`] refused pivot `j`, the coefficients `alpha` of the dependence
/// `m_j = sum_(p < j) alpha_p m_p` of its column on the columns before it: the factor of the
/// leading `j x j` block is complete, and row `j` of it holds `L_j^-1 M_j' m_j`, so
/// `alpha = L_j^-T` of that. Entries from `j` on are zero.
fn dependence(s: &[[Real; MAX_ACTIVE]; MAX_ACTIVE], j: usize) -> [Real; MAX_ACTIVE] {
    let mut alpha = [0.0; MAX_ACTIVE];
    let Some(row) = s.get(j) else {
        return alpha;
    };
    let j = if j < MAX_ACTIVE { j } else { MAX_ACTIVE };
    for p in (0..j).rev() {
        let mut v = row[p];
        for q in p + 1..j {
            v -= s[q][p] * alpha[q];
        }
        alpha[p] = v / s[p][p];
    }
    alpha
}
