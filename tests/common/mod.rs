//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// A small deterministic generator (SplitMix64) so tests need no extra crate and repeat
/// exactly.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    pub fn vec3(&mut self, s: f64) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(
            self.uniform(-s, s),
            self.uniform(-s, s),
            self.uniform(-s, s),
        )
    }
}

/// A path under `tests/data`.
pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// Largest absolute difference between two equally long slices.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "length mismatch");
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
pub mod online_play;

/// Asserts that `t` is inside every joint limit of `chain` and that every step between
/// consecutive samples is within what the limits allow in one step: |Δq| ≤ q̇_max·dt,
/// |Δq̇| ≤ q̈_max·dt, |Δq̈| ≤ jerk_max·dt, on every joint.
pub fn assert_within_limits_and_steps(
    chain: &slipguard::robot::Chain,
    t: &slipguard::trajectory::JointTrajectory,
) {
    assert_eq!(
        slipguard::guard::plan::first_limit_violation(chain, t),
        None
    );
    let l = chain.limits();
    let dt = t.dt();
    for i in 0..t.len().saturating_sub(1) {
        let (a, b) = (t.sample(i).unwrap(), t.sample(i + 1).unwrap());
        for j in 0..chain.dof() {
            assert!((b.q[j] - a.q[j]).abs() <= l.dq_max[j] * dt, "q{j} at {i}");
            assert!(
                (b.dq[j] - a.dq[j]).abs() <= l.ddq_max[j] * dt,
                "dq{j} at {i}"
            );
            assert!(
                (b.ddq[j] - a.ddq[j]).abs() <= l.dddq_max[j] * dt,
                "ddq{j} at {i}"
            );
        }
    }
}
