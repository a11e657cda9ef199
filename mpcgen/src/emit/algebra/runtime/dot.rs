// The dot products of the KKT solves and the exact finish, copied verbatim after `sweeps.rs`
// or `basis.rs`. Plain Rust over the generated module's `Real` and `NV`, tested with them.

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

/// `out = M x` for a dense `NV x NV` table held by rows: one dot product per row, two rows per
/// pass over `x`. No dependency runs from one row to the next, so the products vectorise.
#[inline(always)]
fn rows_dot(m: &[[Real; NV]; NV], x: &[Real], out: &mut [Real]) {
    let (pairs, last) = m.as_chunks::<2>();
    let (outs, out_last) = out.as_chunks_mut::<2>();
    for ([r0, r1], [o0, o1]) in pairs.iter().zip(outs) {
        (*o0, *o1) = dot2(r0, r1, x);
    }
    for (r, o) in last.iter().zip(out_last) {
        *o = dot(r, x);
    }
}
