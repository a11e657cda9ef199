// The triangular sweeps with one packed factor, copied verbatim into every solver whose
// variables are too many for straight-line code, and into every solver with the exact finish.
// Plain Rust over the generated module's `Real`, `NV` and `PACKED`, so that mpcgen's own tests
// compile, lint and check it (`emit::kkt::tests`). Line comments do not reach the generated
// code; doc comments do.

/// Where column `j` of a packed factor starts: columns `0..j` hold `j NV - j (j - 1) / 2`
/// entries.
#[inline(always)]
const fn packed_start(j: usize) -> usize {
    j * NV - j * j.saturating_sub(1) / 2
}

/// `L y = b` in place with one packed factor: `L` column by column, lower triangle only, each
/// column starting with the reciprocal of its diagonal entry, so that the sweeps walk
/// contiguous memory. The columns go in pairs, so each entry of `b` below them is loaded and
/// stored once per two columns, with the arithmetic in the order of one column at a time.
/// Every access is checked (`get`, `split_at_checked`) and a failed check returns, so the
/// sweeps have no panic path.
#[inline(always)]
fn forward_sweep(l: &[Real; PACKED], b: &mut [Real]) {
    forward_sweep_from(l, b, 0);
}

/// [`forward_sweep`] of a `b` that is zero before entry `start`: the columns before it
/// subtract only zeros, so the sweep starts at the pair of columns that holds `start`, with
/// the full sweep's pairs and result (the exact finish's column of an input row, a unit
/// vector, costs `(NV - start)^2 / 2`, not `NV^2 / 2`).
#[inline(always)]
fn forward_sweep_from(l: &[Real; PACKED], b: &mut [Real], start: usize) {
    let mut j = if start < NV { start - start % 2 } else { NV };
    let Some(mut rest) = l.get(packed_start(j)..) else {
        return;
    };
    while j + 1 < NV {
        let Some((c0, tail)) = rest.split_at_checked(NV - j) else {
            return;
        };
        let Some((c1, tail)) = tail.split_at_checked(NV - j - 1) else {
            return;
        };
        rest = tail;
        let Some(p) = split_pair(c0, c1, b, j) else {
            return;
        };
        let y0 = *p.b0 * p.d0;
        let y1 = (*p.b1 - p.l10 * y0) * p.d1;
        *p.b0 = y0;
        *p.b1 = y1;
        for ((bi, a), c) in p.after.iter_mut().zip(p.below0).zip(p.below1) {
            *bi = (*bi - *a * y0) - *c * y1;
        }
        j += 2;
    }
    if let (Some(bj), Some(d)) = (b.get_mut(j), rest.first()) {
        *bj *= *d;
    }
}

/// `L' x = y` in place with the factor of [`forward_sweep`], from the last column, two per
/// pass: both dot products run over the same entries of `x` below the pair, so each is loaded
/// once per two columns and the two sums are independent.
#[inline(always)]
fn backward_sweep(l: &[Real; PACKED], b: &mut [Real]) {
    let mut rest: &[Real] = l;
    let mut j = NV;
    while j >= 2 {
        j -= 2;
        // Columns j and j + 1 are the last 2 (NV - j) - 1 entries of `rest`.
        let Some(at) = rest.len().checked_sub(2 * (NV - j) - 1) else {
            return;
        };
        let Some((head, pair)) = rest.split_at_checked(at) else {
            return;
        };
        rest = head;
        let Some((c0, c1)) = pair.split_at_checked(NV - j) else {
            return;
        };
        let Some(p) = split_pair(c0, c1, b, j) else {
            return;
        };
        let (s0, s1) = dot2(p.below0, p.below1, p.after);
        let x1 = (*p.b1 - s1) * p.d1;
        *p.b0 = (*p.b0 - s0 - p.l10 * x1) * p.d0;
        *p.b1 = x1;
    }
    if j == 1 {
        // Column 0, the first entry of the factor, with the rest of x below it.
        let (Some((d0, below0)), Some((b0, after))) = (
            l.get(..NV).and_then(<[Real]>::split_first),
            b.split_first_mut(),
        ) else {
            return;
        };
        *b0 = (*b0 - dot(below0, after)) * *d0;
    }
}

/// Columns `j` and `j + 1` of a packed factor, each starting with its reciprocal diagonal, and
/// the entries of the right-hand side from row `j` on.
struct Pair<'a, 'b> {
    /// `1 / L_jj`.
    d0: Real,
    /// `L_(j+1)j`.
    l10: Real,
    /// Column `j` below row `j + 1`.
    below0: &'a [Real],
    /// `1 / L_(j+1)(j+1)`.
    d1: Real,
    /// Column `j + 1` below its diagonal.
    below1: &'a [Real],
    /// `b_j`.
    b0: &'b mut Real,
    /// `b_(j+1)`.
    b1: &'b mut Real,
    /// `b` below row `j + 1`.
    after: &'b mut [Real],
}

/// The pair of columns `c0`, `c1` with `b` from row `j` on.
#[inline(always)]
fn split_pair<'a, 'b>(
    c0: &'a [Real],
    c1: &'a [Real],
    b: &'b mut [Real],
    j: usize,
) -> Option<Pair<'a, 'b>> {
    let ((d0, below0), (d1, below1)) = (c0.split_first()?, c1.split_first()?);
    let (l10, below0) = below0.split_first()?;
    let [b0, b1, after @ ..] = b.get_mut(j..)? else {
        return None;
    };
    Some(Pair {
        d0: *d0,
        l10: *l10,
        below0,
        d1: *d1,
        below1,
        b0,
        b1,
        after,
    })
}
