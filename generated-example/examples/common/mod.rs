//! What the examples share: a reproducible random generator and the closed-loop starts of
//! PERFORMANCE.md.

/// A small linear congruential generator (the same as the tests').
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// x0 = 0 and 20 seeded random states: roll, pitch, yaw in ±0.2, x and y in ±1, z in ±0.5,
/// rates 0.
#[allow(dead_code, reason = "not every example flies these starts")]
pub fn starts() -> Vec<[f64; 12]> {
    let mut rng = Lcg(2024);
    let mut all = vec![[0.0; 12]];
    for _ in 0..20 {
        let mut x = [0.0; 12];
        for xi in x.iter_mut().take(3) {
            *xi = rng.uniform(-0.2, 0.2);
        }
        x[3] = rng.uniform(-1.0, 1.0);
        x[4] = rng.uniform(-1.0, 1.0);
        x[5] = rng.uniform(-0.5, 0.5);
        all.push(x);
    }
    all
}
