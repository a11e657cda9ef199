//! What the examples share: the tests' seeded generator and the quadcopter benchmark's
//! closed-loop starts.

#[path = "../../../tests/src/random.rs"]
#[allow(
    dead_code,
    reason = "the examples use the generator and the starts only"
)]
mod random;

#[allow(unused_imports, reason = "not every example draws its own numbers")]
pub use random::Lcg;

/// x0 = 0 and 20 seeded random states: roll, pitch, yaw in ±0.2, x and y in ±1, z in ±0.5,
/// rates 0.
#[allow(dead_code, reason = "not every example flies these starts")]
pub fn starts() -> Vec<[f64; 12]> {
    random::quadcopter_starts(20)
}
