//! Seeded random problems for the unit tests of the numerical stages.

use crate::validate::Problem;

#[path = "../../tests/src/random.rs"]
#[allow(dead_code, reason = "the unit tests need only the generator")]
mod random;

pub use random::Lcg;

fn rows(rng: &mut Lcg, r: usize, c: usize, scale: f64) -> String {
    let rows: Vec<String> = (0..r)
        .map(|_| {
            let row: Vec<String> = (0..c)
                .map(|_| format!("{:?}", rng.uniform(-scale, scale)))
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

/// A random problem with 1..=5 states, 1..=3 inputs, horizon 1..=8, a full PSD Q, a diagonal
/// R, some finite state bounds, (for odd trials) a DARE terminal weight and (for trials 2 and 3
/// mod 4) the LQR prestabilisation.
pub fn random_problem(rng: &mut Lcg, trial: usize) -> Problem {
    let nx = 1 + rng.int(0, 4);
    let nu = 1 + rng.int(0, 2);
    let horizon = 1 + rng.int(0, 7);
    let a = rows(rng, nx, nx, 0.6);
    let b = rows(rng, nx, nu, 1.0);
    // Q = M M' is PSD by construction.
    let m: Vec<Vec<f64>> = (0..nx)
        .map(|_| (0..nx).map(|_| rng.uniform(-1.0, 1.0)).collect())
        .collect();
    let q: Vec<String> = (0..nx)
        .map(|i| {
            let row: Vec<String> = (0..nx)
                .map(|j| format!("{:?}", (0..nx).map(|k| m[i][k] * m[j][k]).sum::<f64>()))
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    let r: Vec<String> = (0..nu)
        .map(|_| format!("{:?}", rng.uniform(0.1, 2.0)))
        .collect();
    let x_max: Vec<String> = (0..nx)
        .map(|_| {
            if rng.next_f64() < 0.5 {
                "inf".into()
            } else {
                format!("{:?}", rng.uniform(0.5, 2.0))
            }
        })
        .collect();
    let p = if trial % 2 == 1 { "P = \"dare\"\n" } else { "" };
    let feedback = if trial % 4 >= 2 { "lqr" } else { "none" };
    let toml = format!(
        "horizon = {horizon}\n[model]\nA = {a}\nB = {b}\n[cost]\nQ = [{}]\nR = [{}]\n{p}\
         [constraints]\nx_max = [{}]\nu_min = [{}]\nu_max = [{}]\n[solver]\nfeedback = \"{feedback}\"\n",
        q.join(", "),
        r.join(", "),
        x_max.join(", "),
        vec!["-1.0"; nu].join(", "),
        vec!["1.0"; nu].join(", "),
    );
    crate::prepare::prepare(&toml, "random.toml")
        .unwrap_or_else(|e| panic!("{e}\n{toml}"))
        .problem
}
