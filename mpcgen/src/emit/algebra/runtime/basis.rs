// The products with the eigenbasis of `kkt = "eigen"`, copied verbatim into every such solver
// (with `dot.rs`). Plain Rust over the generated module's `Real`, `NV` and `BASIS`, so that
// mpcgen's own tests compile, lint and check it (`emit::kkt::tests`). Line comments do not
// reach the generated code; doc comments do.

/// `x <- V' x`: the coordinates of `x` in the eigenbasis, one dot product per column of `V`
/// (a row of [`BASIS`]).
#[inline(always)]
fn to_basis(x: &mut [Real]) {
    let mut b = [0.0; NV];
    for (d, s) in b.iter_mut().zip(x.iter()) {
        *d = *s;
    }
    rows_dot(&BASIS, &b, x);
}

/// `x <- V x`: back from the eigenbasis, `V` column by column, two per pass so that each entry
/// of `x` is loaded and stored once per two columns.
#[inline(always)]
fn from_basis(x: &mut [Real]) {
    let mut t = [0.0; NV];
    for (d, s) in t.iter_mut().zip(x.iter_mut()) {
        *d = *s;
        *s = 0.0;
    }
    let (pairs, last) = BASIS.as_chunks::<2>();
    let (ts, t_last) = t.as_chunks::<2>();
    for ([v0, v1], [t0, t1]) in pairs.iter().zip(ts) {
        for ((xi, a), b) in x.iter_mut().zip(v0).zip(v1) {
            *xi += *a * *t0 + *b * *t1;
        }
    }
    for (v, ti) in last.iter().zip(t_last) {
        for (xi, a) in x.iter_mut().zip(v) {
            *xi += *a * *ti;
        }
    }
}

/// Solves `K_rho x = b` in place as `x = V (I + rho D)^-1 V' b`, with `shrink` the diagonal
/// `1 / (1 + rho d_i)`.
fn solve_kkt(shrink: &[Real; NV], b: &mut [[Real; NU]; HORIZON]) {
    let b = b.as_flattened_mut();
    to_basis(b);
    for (x, s) in b.iter_mut().zip(shrink) {
        *x *= *s;
    }
    from_basis(b);
}

/// `1 / (1 + rho d_i)` for the eigenvalues `d_i` of [`EIGENVALUES`].
const fn shrink_for(rho: Real) -> [Real; NV] {
    let mut s = [0.0; NV];
    let mut i = 0;
    while i < NV {
        s[i] = 1.0 / (1.0 + rho * EIGENVALUES[i]);
        i += 1;
    }
    s
}
