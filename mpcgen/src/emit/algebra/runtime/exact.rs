// The exact finish's active-set guess and small solve, copied verbatim into every solver that
// polishes (its sweeps are those of `sweeps.rs`). Plain Rust over the generated module's
// `Real` and `MAX_ACTIVE`, so that mpcgen's own tests compile, lint and check it
// (`emit::polish::tests`).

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

/// `t <- t + sum_a s_a x_a` over `terms` `(x_a, s_a)`, four terms per pass over `t`: each entry
/// takes its terms in their order, so the sum is the same to the bit as one pass per term,
/// with a quarter of the loads and stores of `t` (one pass per term, the AFTI-16's cold walks
/// at N = 20, whose answers sum 20-40 rows' directions, took 1.13 times the instructions).
#[inline(always)]
fn add_terms<'x>(t: &mut [Real], mut terms: impl Iterator<Item = (&'x [Real], Real)>) {
    loop {
        match (terms.next(), terms.next(), terms.next(), terms.next()) {
            (Some((x0, s0)), Some((x1, s1)), Some((x2, s2)), Some((x3, s3))) => {
                add_four(t, [x0, x1, x2, x3], [s0, s1, s2, s3]);
            }
            (Some((x0, s0)), Some((x1, s1)), Some((x2, s2)), None) => {
                for (v, ((a, b), c)) in t.iter_mut().zip(x0.iter().zip(x1).zip(x2)) {
                    *v = ((*v + *a * s0) + *b * s1) + *c * s2;
                }
                return;
            }
            (Some((x0, s0)), Some((x1, s1)), None, _) => {
                for (v, (a, b)) in t.iter_mut().zip(x0.iter().zip(x1)) {
                    *v = (*v + *a * s0) + *b * s1;
                }
                return;
            }
            (Some((x0, s0)), None, _, _) => {
                for (v, a) in t.iter_mut().zip(x0) {
                    *v += *a * s0;
                }
                return;
            }
            _ => return,
        }
    }
}

/// `t <- t + sum_a s_a x_a` for four terms in one pass, each entry's in their order
/// ([`add_terms`]).
#[inline(always)]
fn add_four(t: &mut [Real], [x0, x1, x2, x3]: [&[Real]; 4], [s0, s1, s2, s3]: [Real; 4]) {
    let four = x0.iter().zip(x1).zip(x2).zip(x3);
    for (v, (((a, b), c), d)) in t.iter_mut().zip(four) {
        *v = (((*v + *a * s0) + *b * s1) + *c * s2) + *d * s3;
    }
}

/// Factors rows `from..k` of `S` in place as `S = L D L'` (row by row: `L` unit lower
/// triangular below the diagonal, `D` on it), the rows before `from` already factored. No
/// square root: in `core` it is five Newton steps, each a division, and a pivot or a rotation
/// waited on one (a build with the hardware instruction took the AFTI-16's p95 solve to 0.9
/// of the time). `Err(j)` when pivot `d_j` falls to rounding level (16 machine epsilons of its
/// diagonal entry): active row `j` is then a combination of the rows before it, and its
/// multiplier is not determined; rows before `j` are factored, and row `j` holds its entries of
/// `L` left of the pivot. Nearly dependent rows pass; the check of the answer judges them. Each
/// entry is computed the same way however the factor is built, so a factor extended row by row
/// is the factor computed anew, to the bit.
fn factor_rows(
    s: &mut [[Real; MAX_ACTIVE]; MAX_ACTIVE],
    from: usize,
    k: usize,
) -> Result<(), usize> {
    let k = if k < MAX_ACTIVE { k } else { MAX_ACTIVE };
    // The pivots' reciprocals, side by side: an entry waits on the ones left of it, and a
    // division in each would stand on that path `i` times for row `i`. A pivot is the same
    // number however its row was factored, and so is its reciprocal.
    let mut inverse = [0.0; MAX_ACTIVE];
    for j in 0..from.min(k) {
        inverse[j] = 1.0 / s[j][j];
    }
    for i in from..k {
        // Row `i` of `L D`, from which its row of `L` and its pivot follow. Each entry is
        // taken out of the later ones as soon as it is known (down column `j` of `L`), in the
        // order a sum per entry would take them, to the bit: an entry then waits on one
        // multiply-add, where a sum per entry waited on all `j` of its own.
        let mut scaled = s[i];
        let mut d = s[i][i];
        for j in 0..i {
            let v = scaled[j];
            let l = v * inverse[j];
            s[i][j] = l;
            d -= v * l;
            for p in j + 1..i {
                scaled[p] -= v * s[p][j];
            }
        }
        if !(d > 16.0 * Real::EPSILON * s[i][i]) {
            return Err(i);
        }
        s[i][i] = d;
        inverse[i] = 1.0 / d;
    }
    Ok(())
}

/// Solves `S x = b` in place for the leading `k x k` block of `S`, with its factor `L D L'` in
/// the lower triangle of `s` ([`factor_rows`]). Each solved entry is taken out of the entries
/// still to solve at once (forward down a column of `L`, backward along a row), so no sum runs
/// from one entry to the next; between the two, each entry is divided by its pivot, the `k`
/// divisions side by side. What one entry waits on before the next can start is one
/// multiply-add, where a division (and, forward, a dot product's reduction) stood on that path
/// `2 k` times: on the AFTI-16's warm solves, 20 rows, taking the divisions off that path (with
/// the Cholesky factor this replaced, by the pivots' reciprocals) made the median solve 0.92
/// times as long. Forward, four entries are taken out per pass over the rest (backward two), in
/// the order one pass each would take them, so the answer is the same to the bit with a
/// quarter (a half) of the loads and stores.
fn substitute(s: &[[Real; MAX_ACTIVE]; MAX_ACTIVE], b: &mut [Real; MAX_ACTIVE], k: usize) {
    let k = if k < MAX_ACTIVE { k } else { MAX_ACTIVE };
    let mut j = 0;
    while j + 3 < k {
        let v0 = b[j];
        let v1 = b[j + 1] - s[j + 1][j] * v0;
        let v2 = (b[j + 2] - s[j + 2][j] * v0) - s[j + 2][j + 1] * v1;
        let v3 = ((b[j + 3] - s[j + 3][j] * v0) - s[j + 3][j + 1] * v1) - s[j + 3][j + 2] * v2;
        (b[j + 1], b[j + 2], b[j + 3]) = (v1, v2, v3);
        for i in j + 4..k {
            let r = &s[i];
            b[i] = (((b[i] - r[j] * v0) - r[j + 1] * v1) - r[j + 2] * v2) - r[j + 3] * v3;
        }
        j += 4;
    }
    if j + 1 < k {
        let v0 = b[j];
        let v1 = b[j + 1] - s[j + 1][j] * v0;
        b[j + 1] = v1;
        for i in j + 2..k {
            b[i] = (b[i] - s[i][j] * v0) - s[i][j + 1] * v1;
        }
    }
    for j in 0..k {
        b[j] /= s[j][j];
    }
    // Rows `j - 1` and `j - 2` of `L` per pass; with `k` odd, row 0 is left, with nothing
    // before it.
    let mut j = k;
    while j >= 2 {
        let (Some((before, rest)), Some(l0), Some(l1)) =
            (b.split_at_mut_checked(j - 2), s.get(j - 1), s.get(j - 2))
        else {
            break;
        };
        let ([v1, v0, ..], Some(&l10)) = (rest, l0.get(j - 2)) else {
            break;
        };
        *v1 -= l10 * *v0;
        let (v0, v1) = (*v0, *v1);
        for ((t, l0), l1) in before.iter_mut().zip(l0).zip(l1) {
            *t = (*t - *l0 * v0) - *l1 * v1;
        }
        j -= 2;
    }
}

/// After [`factor_rows`] refused pivot `j`, the coefficients `alpha` of the dependence
/// `m_j = sum_(p < j) alpha_p m_p` of its column on the columns before it: the factor of the
/// leading `j x j` block is complete, and row `j` of it holds `l_j = D_j^-1 L_j^-1 M_j' m_j`,
/// so `alpha = (M_j' M_j)^-1 M_j' m_j = L_j^-T l_j`. Entries from `j` on are zero.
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
        alpha[p] = v;
    }
    alpha
}
