//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

#[allow(unused_imports)] // not every test binary draws random values
pub use slipguard_test_support::Rng;

/// A path under `tests/data`.
pub fn data(name: &str) -> PathBuf {
    slipguard_test_support::data_file(name)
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
    assert_eq!(slipguard::guard::first_limit_violation(chain, t), None);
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

/// The object frame's poses (`W_T_B`) along `t` on the Panda, holding `object`.
pub fn object_poses(
    t: &slipguard::trajectory::JointTrajectory,
    object: &slipguard::dynamics::GraspedObject,
) -> Vec<slipguard::spatial::Pose> {
    let chain = slipguard::robot::panda::chain();
    let mut p = slipguard::predict::Predictor::new(&chain, object);
    p.predict_joint_trajectory(t)
        .unwrap()
        .samples
        .iter()
        .map(|s| s.state.pose)
        .collect()
}
