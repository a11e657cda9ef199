//! The offline pipeline (`mpcgen::prepare`: validate, condense, ladder; what `mpcgen check`
//! runs) on large problems (`cargo bench -p mpcgen-bench --bench generate`): a chain of masses
//! with springs, positions bounded, two forces, at N = 200.

fn main() {
    divan::main();
}

/// `masses` unit masses in a row, joined by unit springs and fixed at both ends, discretised
/// by symplectic Euler at 0.1 s (marginally stable, so the open-loop condensing stays
/// positive definite at N = 200); states are the positions, then the velocities; the forces act
/// on the first mass and the one in the middle. Positions in [-1, 1], forces in [-1, 1].
fn chain(masses: usize, horizon: usize) -> String {
    let (dt, nx) = (0.1, 2 * masses);
    let spring = |i: usize, j: usize| match i.abs_diff(j) {
        0 => -2.0,
        1 => 1.0,
        _ => 0.0,
    };
    let mut a = vec![vec![0.0; nx]; nx];
    for i in 0..masses {
        for j in 0..masses {
            a[i][j] = f64::from(u8::from(i == j)) + dt * dt * spring(i, j);
            a[masses + i][j] = dt * spring(i, j);
        }
        a[i][masses + i] = dt;
        a[masses + i][masses + i] = 1.0;
    }
    let mut b = vec![vec![0.0; 2]; nx];
    for (input, mass) in [0, masses / 2].into_iter().enumerate() {
        b[mass][input] = dt * dt;
        b[masses + mass][input] = dt;
    }
    let rows = |m: &[Vec<f64>]| {
        let rows: Vec<String> = m.iter().map(|r| format!("{r:?}")).collect();
        format!("[{}]", rows.join(", "))
    };
    let list = |x: f64, n: usize| format!("[{}]", vec![format!("{x:?}"); n].join(", "));
    let half = |x: &str, y: &str| {
        let mut v = vec![x; masses];
        v.extend(vec![y; masses]);
        format!("[{}]", v.join(", "))
    };
    format!(
        "horizon = {horizon}\n[model]\nA = {}\nB = {}\n[cost]\nQ = {}\nR = [0.1, 0.1]\n\
         [constraints]\nu_min = [-1.0, -1.0]\nu_max = [1.0, 1.0]\nx_min = {}\nx_max = {}\n",
        rows(&a),
        rows(&b),
        list(1.0, nx),
        half("-1.0", "-inf"),
        half("1.0", "inf"),
    )
}

/// The case the hardening issue measured at 107 s in `check`: nx = 30, nu = 2, N = 200.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn prepare_nx30_nu2_n200(bencher: divan::Bencher) {
    let source = chain(15, 200);
    bencher.bench(|| mpcgen::prepare(divan::black_box(&source), "chain.toml").unwrap());
}

/// At the state limit with two inputs: nx = 400, nu = 2, N = 200.
#[divan::bench(sample_count = 2, sample_size = 1)]
fn prepare_nx400_nu2_n200(bencher: divan::Bencher) {
    let source = chain(200, 200);
    bencher.bench(|| mpcgen::prepare(divan::black_box(&source), "chain.toml").unwrap());
}
