// The triangular solves with one packed factor, copied verbatim into every solver whose
// variables are too many for straight-line code. Plain Rust over the generated module's `Real`,
// `NV`, `NU`, `HORIZON` and `PACKED`, so that mpcgen's own tests compile, lint and check it
// (`emit::kkt::tests`). Line comments do not reach the generated code; doc comments do.

/// Solves `L L' x = b` in place with one packed factor: `L` column by column, lower triangle
/// only, each column starting with the reciprocal of its diagonal entry, so that both sweeps
/// walk contiguous memory.
///
/// The forward sweep `L y = b` takes the columns in pairs, so each entry of `b` below them is
/// loaded and stored once per two columns, with the arithmetic in the order of one column at a
/// time. The backward sweep `L' x = y` runs from the last column, two per pass: both dot
/// products run over the same entries of `x` below the pair, so each is loaded once per two
/// columns and the two sums are independent. Every access is checked (`get`, `split_at_checked`)
/// and a failed check returns, so the function has no panic path.
fn solve_kkt(l: &[Real; PACKED], b: &mut [[Real; NU]; HORIZON]) {
    let b = b.as_flattened_mut();
    let mut rest: &[Real] = l;
    let mut j = 0;
    while j + 1 < NV {
        let Some((c0, tail)) = rest.split_at_checked(NV - j) else {
            return;
        };
        let Some((c1, tail)) = tail.split_at_checked(NV - j - 1) else {
            return;
        };
        rest = tail;
        let Some(Pair {
            d0,
            l10,
            below0,
            d1,
            below1,
        }) = split_pair(c0, c1)
        else {
            return;
        };
        let Some([b0, b1, after @ ..]) = b.get_mut(j..) else {
            return;
        };
        let y0 = *b0 * d0;
        let y1 = (*b1 - l10 * y0) * d1;
        *b0 = y0;
        *b1 = y1;
        for ((bi, a), c) in after.iter_mut().zip(below0).zip(below1) {
            *bi = (*bi - *a * y0) - *c * y1;
        }
        j += 2;
    }
    if let (Some(bj), Some(d)) = (b.get_mut(j), rest.first()) {
        *bj *= *d;
    }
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
        let Some(Pair {
            d0,
            l10,
            below0,
            d1,
            below1,
        }) = split_pair(c0, c1)
        else {
            return;
        };
        let Some([b0, b1, after @ ..]) = b.get_mut(j..) else {
            return;
        };
        let (s0, s1) = dot2(below0, below1, after);
        let x1 = (*b1 - s1) * d1;
        *b0 = (*b0 - s0 - l10 * x1) * d0;
        *b1 = x1;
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

/// Columns `j` and `j + 1` of a packed factor, each starting with its reciprocal diagonal.
struct Pair<'a> {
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
}

/// The pair of columns `c0`, `c1`.
#[inline(always)]
fn split_pair<'a>(c0: &'a [Real], c1: &'a [Real]) -> Option<Pair<'a>> {
    let ((d0, below0), (d1, below1)) = (c0.split_first()?, c1.split_first()?);
    let (l10, below0) = below0.split_first()?;
    Some(Pair {
        d0: *d0,
        l10: *l10,
        below0,
        d1: *d1,
        below1,
    })
}

/// Dot product with four independent accumulators, so the compiler can vectorise it without
/// reassociating a single sum.
#[inline(always)]
fn dot(a: &[Real], b: &[Real]) -> Real {
    let (ac, ar) = a.as_chunks::<4>();
    let (bc, br) = b.as_chunks::<4>();
    let mut acc = [0.0; 4];
    for (x, y) in ac.iter().zip(bc) {
        for t in 0..4 {
            acc[t] += x[t] * y[t];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ar.iter().zip(br) {
        tail += x * y;
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// `(dot(a, v), dot(c, v))` in one pass over `v`, accumulated as [`dot`] does.
#[inline(always)]
fn dot2(a: &[Real], c: &[Real], v: &[Real]) -> (Real, Real) {
    let (ac, ar) = a.as_chunks::<4>();
    let (cc, cr) = c.as_chunks::<4>();
    let (vc, vr) = v.as_chunks::<4>();
    let mut sa = [0.0; 4];
    let mut sc = [0.0; 4];
    for ((x, z), y) in ac.iter().zip(cc).zip(vc) {
        for t in 0..4 {
            sa[t] += x[t] * y[t];
            sc[t] += z[t] * y[t];
        }
    }
    let (mut ta, mut tc) = (0.0, 0.0);
    for ((x, z), y) in ar.iter().zip(cr).zip(vr) {
        ta += x * y;
        tc += z * y;
    }
    (
        (sa[0] + sa[2]) + (sa[1] + sa[3]) + ta,
        (sc[0] + sc[2]) + (sc[1] + sc[3]) + tc,
    )
}
