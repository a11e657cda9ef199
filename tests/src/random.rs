//! The project's one seeded generator, and what it draws: random MPC problems as TOML text and
//! the quadcopter benchmark's initial states. Plain `std` Rust with no dependency, so that the
//! tests, their build script, mpcgen's unit tests, the examples and the benchmarks all use this
//! file (the last three through `#[path]`).

/// A small linear congruential generator: reproducible across platforms, no dependency.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Uniform in lo..=hi.
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + ((self.next_f64() * (hi - lo + 1) as f64) as usize).min(hi - lo)
    }
}

/// A quadcopter benchmark state: roll, pitch and yaw in ±0.2 rad, x and y in ±1 m, z in
/// ±0.5 m, all rates zero. All are feasible (the angles are inside ±pi/6 and z above -1).
pub fn quadcopter_state(rng: &mut Lcg) -> [f64; 12] {
    let mut x = [0.0; 12];
    for xi in x.iter_mut().take(3) {
        *xi = rng.uniform(-0.2, 0.2);
    }
    x[3] = rng.uniform(-1.0, 1.0);
    x[4] = rng.uniform(-1.0, 1.0);
    x[5] = rng.uniform(-0.5, 0.5);
    x
}

/// A state of a chain of masses far from rest: the `nx / 2` positions within `positions`, the
/// velocities within 1.
pub fn chain_state(rng: &mut Lcg, nx: usize, positions: f64) -> Vec<f64> {
    (0..nx)
        .map(|i| {
            let r = if i < nx / 2 { positions } else { 1.0 };
            rng.uniform(-r, r)
        })
        .collect()
}

/// A quadrotor state far from hover: up to 2 m off, tilted up to 0.3 (Rodrigues parameters),
/// moving up to 1 m/s and 2 rad/s.
pub fn hover_state(rng: &mut Lcg) -> [f64; 12] {
    core::array::from_fn(|i| {
        let r = [2.0, 0.3, 1.0, 2.0][i / 3];
        rng.uniform(-r, r)
    })
}

/// The quadcopter benchmark's starts: x0 = 0, then `random` states drawn with seed 2024.
pub fn quadcopter_starts(random: usize) -> Vec<[f64; 12]> {
    let mut rng = Lcg(2024);
    std::iter::once([0.0; 12])
        .chain((0..random).map(|_| quadcopter_state(&mut rng)))
        .collect()
}

fn list(xs: &[f64]) -> String {
    let items: Vec<String> = xs
        .iter()
        .map(|x| {
            if x.is_infinite() {
                (if *x > 0.0 { "inf" } else { "-inf" }).to_owned()
            } else {
                format!("{x:?}")
            }
        })
        .collect();
    format!("[{}]", items.join(", "))
}

fn rows(m: &[Vec<f64>]) -> String {
    let rows: Vec<String> = m.iter().map(|r| list(r)).collect();
    format!("[{}]", rows.join(", "))
}

/// `M M' + shift I` for a random `M`: symmetric positive semidefinite (definite if shift > 0).
fn gram(rng: &mut Lcg, n: usize, shift: f64) -> Vec<Vec<f64>> {
    let m: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect())
        .collect();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    (0..n).map(|k| m[i][k] * m[j][k]).sum::<f64>()
                        + if i == j { shift } else { 0.0 }
                })
                .collect()
        })
        .collect()
}

/// A random problem: nx in 1..=8, nu in 1..=4, N in 1..=15 (at most 60 variables); A with
/// diagonal entries in [0.5, 1.15] plus small couplings, so that about half are open-loop
/// unstable; B in [-1, 1]; Q diagonal (some zeros) or full PSD; R diagonal or full PD; P = Q or
/// the Riccati solution; each state and input bounded (on a random side or both) or not, with
/// every bound keeping 0 strictly inside so that x0 = 0 with U = 0 is feasible; random
/// references; for about 30% the LQR prestabilisation (`feedback = "lqr"`).
pub fn problem(rng: &mut Lcg) -> String {
    draw(rng).text
}

/// A problem of [`problem`], with the bounds it drew (for the extensions drawn on top).
struct Drawn {
    text: String,
    x_min: Vec<f64>,
    x_max: Vec<f64>,
    nu: usize,
}

fn draw(rng: &mut Lcg) -> Drawn {
    let nx = rng.int(1, 8);
    let nu = rng.int(1, 4);
    let horizon = rng.int(1, 15.min(60 / nu));
    let a: Vec<Vec<f64>> = (0..nx)
        .map(|i| {
            (0..nx)
                .map(|j| {
                    if i == j {
                        rng.uniform(0.5, 1.15)
                    } else {
                        rng.uniform(-0.15, 0.15)
                    }
                })
                .collect()
        })
        .collect();
    let b: Vec<Vec<f64>> = (0..nx)
        .map(|_| (0..nu).map(|_| rng.uniform(-1.0, 1.0)).collect())
        .collect();
    let q = if rng.next_f64() < 0.5 {
        list(
            &(0..nx)
                .map(|_| {
                    if rng.next_f64() < 0.2 {
                        0.0
                    } else {
                        rng.uniform(0.1, 5.0)
                    }
                })
                .collect::<Vec<_>>(),
        )
    } else {
        rows(&gram(rng, nx, 0.0))
    };
    let r = if rng.next_f64() < 0.5 {
        list(&(0..nu).map(|_| rng.uniform(0.05, 2.0)).collect::<Vec<_>>())
    } else {
        rows(&gram(rng, nu, 0.1))
    };
    let p = if rng.next_f64() < 0.25 {
        "P = \"dare\"\n"
    } else {
        ""
    };
    let mut bound = |n: usize, p_finite: f64, scale: f64| {
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        for _ in 0..n {
            let finite = rng.next_f64() < p_finite;
            let side = rng.next_f64();
            lo.push(if finite && side < 0.7 {
                -rng.uniform(0.2, 1.0) * scale
            } else {
                f64::NEG_INFINITY
            });
            hi.push(if finite && side > 0.3 {
                rng.uniform(0.2, 1.0) * scale
            } else {
                f64::INFINITY
            });
        }
        (lo, hi)
    };
    let (x_min, x_max) = bound(nx, 0.5, 2.0);
    let (u_min, u_max) = bound(nu, 0.7, 1.0);
    let x_ref: Vec<f64> = (0..nx).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let u_ref: Vec<f64> = (0..nu).map(|_| rng.uniform(-0.3, 0.3)).collect();
    // Drawn last, so that adding it did not change the problems drawn before.
    let feedback = if rng.next_f64() < 0.3 { "lqr" } else { "none" };
    let text = format!(
        "horizon = {horizon}\n[model]\nA = {}\nB = {}\n[cost]\nQ = {q}\nR = {r}\n{p}x_ref = {}\nu_ref = {}\n\
         [constraints]\nx_min = {}\nx_max = {}\nu_min = {}\nu_max = {}\n[solver]\nfeedback = \"{feedback}\"\n",
        rows(&a),
        rows(&b),
        list(&x_ref),
        list(&u_ref),
        list(&x_min),
        list(&x_max),
        list(&u_min),
        list(&u_max),
    );
    Drawn {
        text,
        x_min,
        x_max,
        nu,
    }
}

/// A random problem of [`problem`] with the problem file's other features drawn on top: an
/// affine term (half the draws), a rate weight and rate bounds (each 40%), soft bounds on
/// about half the bounded states, output constraints (30%) and run-time data (30%). Each
/// bound keeps 0 inside, but the affine term can push the free response out of reach, so
/// some draws are infeasible.
pub fn extended_problem(rng: &mut Lcg) -> String {
    let Drawn {
        text: mut toml,
        x_min,
        x_max,
        nu,
    } = draw(rng);
    let nx = x_min.len();
    let mut model = String::new();
    if rng.next_f64() < 0.5 {
        let c: Vec<f64> = (0..nx).map(|_| rng.uniform(-0.05, 0.05)).collect();
        model += &format!("c = {}\n", list(&c));
    }
    let mut cost = String::new();
    if rng.next_f64() < 0.4 {
        let w: Vec<f64> = (0..nu).map(|_| rng.uniform(0.01, 1.0)).collect();
        cost += &format!("R_delta = {}\n", list(&w));
    }
    let mut constraints = String::new();
    if rng.next_f64() < 0.4 {
        let lo: Vec<f64> = (0..nu).map(|_| -rng.uniform(0.3, 2.0)).collect();
        let hi: Vec<f64> = (0..nu).map(|_| rng.uniform(0.3, 2.0)).collect();
        constraints += &format!("du_min = {}\ndu_max = {}\n", list(&lo), list(&hi));
    }
    let soft: Vec<(f64, f64)> = (0..nx)
        .map(|i| {
            let bounded = x_min[i].is_finite() || x_max[i].is_finite();
            if bounded && rng.next_f64() < 0.5 {
                let w1 = if rng.next_f64() < 0.3 {
                    0.0
                } else {
                    rng.uniform(0.1, 10.0)
                };
                let w2 = if w1 > 0.0 && rng.next_f64() < 0.3 {
                    0.0
                } else {
                    rng.uniform(0.1, 10.0)
                };
                (w1, w2)
            } else {
                (0.0, 0.0)
            }
        })
        .collect();
    if soft.iter().any(|&(a, b)| a > 0.0 || b > 0.0) {
        let (l1, l2): (Vec<f64>, Vec<f64>) = soft.into_iter().unzip();
        constraints += &format!("x_soft_l1 = {}\nx_soft_l2 = {}\n", list(&l1), list(&l2));
    }
    if rng.next_f64() < 0.3 {
        let ne = rng.int(1, 2);
        let e: Vec<Vec<f64>> = (0..ne)
            .map(|_| (0..nx).map(|_| rng.uniform(-1.0, 1.0)).collect())
            .collect();
        let lo: Vec<f64> = (0..ne).map(|_| -rng.uniform(1.0, 3.0)).collect();
        let hi: Vec<f64> = (0..ne).map(|_| rng.uniform(1.0, 3.0)).collect();
        constraints += &format!(
            "E = {}\ne_min = {}\ne_max = {}\n",
            rows(&e),
            list(&lo),
            list(&hi)
        );
    }
    let runtime = if rng.next_f64() < 0.3 {
        "[runtime]\ntrajectories = true\nbounds = true\npredicted_states = true\n"
    } else {
        ""
    };
    toml = toml.replacen("\n[cost]\n", &format!("\n{model}[cost]\n"), 1);
    toml = toml.replacen(
        "\n[constraints]\n",
        &format!("\n{cost}[constraints]\n{constraints}"),
        1,
    );
    toml + runtime
}

/// An open-loop unstable problem: nx in 2..=4, nu in 1..=2, N in 20..=60 (at most 60
/// variables); `A` with one eigenvalue at a spectral radius drawn in [1.05, 1.3] and the others
/// in [0.3, 1.0] (an upper triangle turned by a reflection, so the eigenvalues are exactly
/// those); every input bounded, some states bounded, one or two random output rows bounded,
/// `P = Q` or the Riccati solution; half the draws with `kkt = "eigen"`; 70% leave
/// `solver.feedback` to mpcgen, which prestabilises them, 30% ask for `"lqr"`.
pub fn unstable_problem(rng: &mut Lcg) -> String {
    let nx = rng.int(2, 4);
    let nu = rng.int(1, 2);
    let horizon = rng.int(20, 60 / nu);
    // U upper triangular with the eigenvalues on its diagonal, A = H U H with the reflection
    // H = I - 2 v v' / v'v, its own inverse.
    let radius = rng.uniform(1.05, 1.3);
    let upper: Vec<Vec<f64>> = (0..nx)
        .map(|i| {
            (0..nx)
                .map(|j| match (i, j) {
                    (0, 0) => radius,
                    _ if i == j => {
                        rng.uniform(0.3, 1.0) * if rng.next_f64() < 0.3 { -1.0 } else { 1.0 }
                    }
                    _ if j > i => rng.uniform(-0.5, 0.5),
                    _ => 0.0,
                })
                .collect()
        })
        .collect();
    let v: Vec<f64> = (0..nx).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let vv: f64 = v.iter().map(|x| x * x).sum();
    let h: Vec<Vec<f64>> = (0..nx)
        .map(|i| {
            (0..nx)
                .map(|j| f64::from(u8::from(i == j)) - 2.0 * v[i] * v[j] / vv)
                .collect()
        })
        .collect();
    let product = |a: &[Vec<f64>], b: &[Vec<f64>]| -> Vec<Vec<f64>> {
        (0..nx)
            .map(|i| {
                (0..nx)
                    .map(|j| (0..nx).map(|k| a[i][k] * b[k][j]).sum())
                    .collect()
            })
            .collect()
    };
    let a = product(&product(&h, &upper), &h);
    let b: Vec<Vec<f64>> = (0..nx)
        .map(|_| (0..nu).map(|_| rng.uniform(-1.0, 1.0)).collect())
        .collect();
    let q: Vec<f64> = (0..nx).map(|_| rng.uniform(0.1, 5.0)).collect();
    let r: Vec<f64> = (0..nu).map(|_| rng.uniform(0.01, 1.0)).collect();
    let p = if rng.next_f64() < 0.5 {
        "P = \"dare\"\n"
    } else {
        ""
    };
    let u_max: Vec<f64> = (0..nu).map(|_| rng.uniform(0.5, 2.0)).collect();
    let u_min: Vec<f64> = u_max.iter().map(|u| -u * rng.uniform(0.5, 1.0)).collect();
    let (mut x_min, mut x_max) = (Vec::new(), Vec::new());
    for _ in 0..nx {
        let bounded = rng.next_f64() < 0.5;
        let scale = rng.uniform(0.5, 2.0);
        x_min.push(if bounded { -scale } else { f64::NEG_INFINITY });
        x_max.push(if bounded { scale } else { f64::INFINITY });
    }
    let ne = rng.int(1, 2);
    let e: Vec<Vec<f64>> = (0..ne)
        .map(|_| (0..nx).map(|_| rng.uniform(-1.0, 1.0)).collect())
        .collect();
    let e_max: Vec<f64> = (0..ne).map(|_| rng.uniform(0.5, 2.0)).collect();
    let e_min: Vec<f64> = e_max.iter().map(|e| -e).collect();
    let x_ref: Vec<f64> = (0..nx).map(|_| rng.uniform(-0.3, 0.3)).collect();
    let kkt = if rng.next_f64() < 0.5 {
        "eigen"
    } else {
        "ladder"
    };
    let feedback = if rng.next_f64() < 0.3 {
        "feedback = \"lqr\"\n"
    } else {
        ""
    };
    format!(
        "horizon = {horizon}\n[model]\nA = {}\nB = {}\n[cost]\nQ = {}\nR = {}\n{p}x_ref = {}\n\
         [constraints]\nx_min = {}\nx_max = {}\nu_min = {}\nu_max = {}\nE = {}\ne_min = {}\n\
         e_max = {}\n[solver]\nkkt = \"{kkt}\"\n{feedback}",
        rows(&a),
        rows(&b),
        list(&q),
        list(&r),
        list(&x_ref),
        list(&x_min),
        list(&x_max),
        list(&u_min),
        list(&u_max),
        rows(&e),
        list(&e_min),
        list(&e_max),
    )
}

/// A problem from the two families on which the exact finish once answered wrongly, with the
/// weights, horizons, scalar type, back end, tolerances and feedback drawn:
///
/// - two decoupled integrators (`A = B = I`) whose first state is weighted `w` from 1 to 1e8
///   (log-uniform) and bounded above next to its reference, the second input's bounds tight:
///   a warm start keeps an input row at its bound after the optimum has left it, and the
///   multiplier it leaves behind is tiny next to the bound row's (~`w`);
/// - the scalar unstable plant `x+ = 1.5 x + u`, `|u| <= 1`, `|x| <= 5`, whose cond(H) grows
///   like `1.5^(2N)`: the horizons run past the finish's limit and past the refusal.
///
/// `even` picks the family. The feedback is unset (mpcgen may prestabilise) or `"none"`.
pub fn precision_problem(rng: &mut Lcg, even: bool) -> String {
    let scalar = if rng.next_f64() < 0.5 { "f32" } else { "f64" };
    let kkt = if rng.next_f64() < 0.5 {
        "eigen"
    } else {
        "ladder"
    };
    let feedback = if rng.next_f64() < 0.5 {
        "feedback = \"none\"\n"
    } else {
        ""
    };
    let eps = [1e-5, 1e-3, 1e-2][rng.int(0, 2)];
    let solver = format!(
        "[solver]\nscalar = \"{scalar}\"\nkkt = \"{kkt}\"\neps_abs = {eps:e}\neps_rel = {eps:e}\n{feedback}"
    );
    if even {
        let w = 10f64.powf(rng.uniform(0.0, 8.0));
        let horizon = rng.int(5, 40);
        format!(
            "horizon = {horizon}\n[model]\nA = [[1.0, 0.0], [0.0, 1.0]]\nB = [[1.0, 0.0], [0.0, 1.0]]\n\
             [cost]\nQ = [{w:e}, 1.0]\nR = [1.0, 1.0]\nx_ref = [2.0, 0.0]\n[constraints]\n\
             x_min = [-10.0, -inf]\nx_max = [1.0, inf]\nu_min = [-5.0, -1.0]\nu_max = [5.0, 1.0]\n{solver}"
        )
    } else {
        let horizon = rng.int(5, 45);
        format!(
            "horizon = {horizon}\n[model]\nA = [[1.5]]\nB = [[1.0]]\n[cost]\nQ = [1.0]\nR = [1.0]\n\
             [constraints]\nu_min = [-1.0]\nu_max = [1.0]\nx_min = [-5.0]\nx_max = [5.0]\n{solver}"
        )
    }
}
